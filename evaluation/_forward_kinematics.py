"""The checker's own forward kinematics of one arm (numpy only, nothing of the planner).

Conventions (design section 3): standard (distal) DH, ``T_i = Rz(theta_i) Tz(d_i) Tx(a_i)
Rx(alpha_i)`` with ``theta_i = q_i + theta_offset_i`` and rows ``[a, alpha, d, theta_offset]``;
the base pose is ``xyz`` plus fixed-axis roll-pitch-yaw as in URDF, ``R = Rz(yaw) Ry(pitch)
Rx(roll)``. Lengths in model units, angles in rad.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

JOINTS_PER_ARM = 7
"""The checker states the joint layout itself: it is independent of the planner by design."""
CHAIN_CACHE_SIZE = 64
"""Distinct arms (DH table and base pose) whose :func:`chain_constants` are kept."""


def _rot_x(angle: np.ndarray) -> np.ndarray:
    """Shape (...,) rad -> (..., 3, 3) rotation about x."""
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return np.stack(
        [np.stack([one, zero, zero], -1), np.stack([zero, c, -s], -1), np.stack([zero, s, c], -1)],
        -2,
    )


def _rot_y(angle: np.ndarray) -> np.ndarray:
    """Shape (...,) rad -> (..., 3, 3) rotation about y."""
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return np.stack(
        [np.stack([c, zero, s], -1), np.stack([zero, one, zero], -1), np.stack([-s, zero, c], -1)],
        -2,
    )


def _rot_z(angle: np.ndarray) -> np.ndarray:
    """Shape (...,) rad -> (..., 3, 3) rotation about z."""
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return np.stack(
        [np.stack([c, -s, zero], -1), np.stack([s, c, zero], -1), np.stack([zero, zero, one], -1)],
        -2,
    )


def rpy_matrix(rpy: Sequence[float]) -> np.ndarray:
    """Fixed-axis roll, pitch, yaw (rad, shape (3,)) -> (3, 3) ``Rz(yaw) Ry(pitch) Rx(roll)``.

    Built as a product of elementary rotations (not from a closed-form matrix).
    """
    roll, pitch, yaw = (np.asarray(float(v)) for v in rpy)
    return _rot_z(yaw) @ _rot_y(pitch) @ _rot_x(roll)


def base_transform(arm_doc: Mapping[str, Any]) -> np.ndarray:
    """Shape (4, 4): the arm's base frame in the world frame."""
    transform = np.eye(4)
    transform[:3, :3] = rpy_matrix(arm_doc["base"]["rpy"])
    transform[:3, 3] = np.asarray(arm_doc["base"]["xyz"], dtype=float)
    return transform


def dh_transform(a: float, alpha: float, d: float, theta: np.ndarray) -> np.ndarray:
    """Shape (N,) joint angles theta (rad) -> (N, 4, 4) ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``.

    Composed from the four elementary homogeneous transforms, not from the closed-form DH matrix.
    """
    return _joint_rotation(theta) @ _fixed_part(a, alpha, d)


def _joint_rotation(theta: np.ndarray) -> np.ndarray:
    """Shape (N,) rad -> (N, 4, 4): the homogeneous rotation Rz(theta), filled in directly."""
    theta = np.asarray(theta, dtype=float)
    c, s = np.cos(theta), np.sin(theta)
    rz = np.zeros((theta.shape[0], 4, 4))
    rz[:, 0, 0], rz[:, 0, 1], rz[:, 1, 0], rz[:, 1, 1] = c, -s, s, c
    rz[:, 2, 2] = rz[:, 3, 3] = 1.0
    return rz


def _fixed_part(a: float, alpha: float, d: float) -> np.ndarray:
    """Shape (4, 4): ``Tz(d) Tx(a) Rx(alpha)``, the part of a DH row that no joint moves."""
    tz = np.eye(4)
    tz[2, 3] = d
    tx = np.eye(4)
    tx[0, 3] = a
    rx = np.eye(4)
    rx[:3, :3] = _rot_x(np.asarray(alpha, dtype=float))
    return tz @ tx @ rx


def frames(arm_doc: Mapping[str, Any], q: np.ndarray) -> np.ndarray:
    """All frames of one arm in the world frame.

    Args:
        arm_doc: one entry of the model document's ``arms``.
        q: shape (N, 7) or (7,), joint positions, rad.

    Returns:
        Shape (N, 8, 4, 4): frame 0 (the base) to frame 7 (the hand end) as world transforms.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if q.shape[1:] != (JOINTS_PER_ARM,):
        raise ValueError(f"q must have shape (N, {JOINTS_PER_ARM}), got {q.shape}")
    return frames_of_chain(chain_constants(arm_doc), q)


def frames_of_chain(
    constants: tuple[np.ndarray, np.ndarray, np.ndarray], q: np.ndarray
) -> np.ndarray:
    """:func:`frames` from an arm's :func:`chain_constants` (computed once per arm)."""
    base, fixed, offsets = constants
    q = np.atleast_2d(np.asarray(q, dtype=float))
    n = q.shape[0]
    out = np.empty((n, JOINTS_PER_ARM + 1, 4, 4))
    out[:, 0] = base
    for i in range(JOINTS_PER_ARM):
        out[:, i + 1] = out[:, i] @ _joint_rotation(q[:, i] + offsets[i]) @ fixed[i]
    return out


def chain_constants(arm_doc: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The base transform (4, 4), each row's fixed part (7, 4, 4) and theta offsets (7,)
    (read-only arrays, computed once per distinct DH table and base pose)."""
    base = arm_doc["base"]
    return _chain_constants(
        tuple(tuple(float(v) for v in row) for row in arm_doc["dh"]),
        tuple(float(v) for v in base["xyz"]),
        tuple(float(v) for v in base["rpy"]),
    )


@functools.lru_cache(maxsize=CHAIN_CACHE_SIZE)
def _chain_constants(
    dh_rows: tuple[tuple[float, ...], ...], xyz: tuple[float, ...], rpy: tuple[float, ...]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    dh = np.asarray(dh_rows, dtype=float)
    fixed = np.stack([_fixed_part(a, alpha, d) for a, alpha, d, _ in dh])
    constants = (base_transform({"base": {"xyz": xyz, "rpy": rpy}}), fixed, dh[:, 3].copy())
    for array in constants:
        array.setflags(write=False)
    return constants


__all__ = [
    "CHAIN_CACHE_SIZE",
    "JOINTS_PER_ARM",
    "base_transform",
    "chain_constants",
    "dh_transform",
    "frames",
    "frames_of_chain",
    "rpy_matrix",
]
