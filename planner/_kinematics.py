"""Forward kinematics of an S-R-S arm, vectorised over configurations.

Conventions (see :mod:`twinarm.planner._model`): standard DH, ``T_i = Rz(theta_i) Tz(d_i)
Tx(a_i) Rx(alpha_i)``, ``theta_i = q_i + theta_offset_i``; world = base pose * T_1 ... T_7.
The characteristic points of an arm are the base origin, the shoulder (frame 2), the elbow
(frame 4), the wrist (frame 6) and the hand end (frame 7).
"""

from __future__ import annotations

from types import ModuleType
from weakref import WeakKeyDictionary

import numpy as np

from ._layout import ARM_COUNT
from ._model import ArmModel, RobotModel
from .kernels import compiled, writable

BASE, SHOULDER, ELBOW, WRIST, HAND = range(5)
POINT_FRAMES = (0, 2, 4, 6, 7)
"""Frame index of each characteristic point (0 is the base)."""


def dh_matrices(theta: np.ndarray, a: np.ndarray, alpha: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Standard DH transforms ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``.

    Args:
        theta: shape (..., 7), rad (joint values plus offsets).
        a, alpha, d: the DH rows' fields, broadcastable to ``theta``'s shape.

    Returns:
        shape (..., 7, 4, 4).
    """
    ca, sa = np.cos(alpha), np.sin(alpha)
    T = np.zeros((*theta.shape, 4, 4))
    _set_joint_rows(T, theta, ca, sa, a)
    T[..., 2, 1] = sa
    T[..., 2, 2] = ca
    T[..., 2, 3] = d
    T[..., 3, 3] = 1.0
    return T


def _set_joint_rows(
    T: np.ndarray, theta: np.ndarray, ca: np.ndarray, sa: np.ndarray, a: np.ndarray
) -> None:
    """Write the first two rows of DH transforms T (..., 4, 4), the ones that depend on the
    joint angle theta (...,) rad; ca, sa: cos and sin of the rows' alpha, a: their lengths."""
    ct, st = np.cos(theta), np.sin(theta)
    T[..., 0, 0] = ct
    T[..., 0, 1] = -st * ca
    T[..., 0, 2] = st * sa
    T[..., 0, 3] = a * ct
    T[..., 1, 0] = st
    T[..., 1, 1] = ct * ca
    T[..., 1, 2] = -ct * sa
    T[..., 1, 3] = a * st


def base_transform(arm: ArmModel) -> np.ndarray:
    """Shape (4, 4): the base frame in the world frame."""
    T = np.eye(4)
    T[:3, :3] = arm.base_rotation
    T[:3, 3] = arm.base_xyz
    return T


_ARM_CONSTANTS: WeakKeyDictionary[ArmModel, tuple[np.ndarray, np.ndarray]] = WeakKeyDictionary()


def chain_constants(arm: ArmModel) -> tuple[np.ndarray, np.ndarray]:
    """The constants of an arm's compiled chain (:mod:`.kernels._chains`), computed once per arm
    (an arm is immutable): its DH rows as ``[a, d, theta_offset, cos(alpha), sin(alpha)]``,
    shape (7, 5), and its base frame's first three rows, shape (3, 4)."""
    found = _ARM_CONSTANTS.get(arm)
    if found is None:
        a, alpha, d, offset = arm.dh.T
        rows = np.stack([a, d, offset, np.cos(alpha), np.sin(alpha)], axis=1)
        found = (np.ascontiguousarray(rows), np.ascontiguousarray(base_transform(arm)[:3]))
        _ARM_CONSTANTS[arm] = found
    return found


_PAIR_CONSTANTS: WeakKeyDictionary[RobotModel, tuple[np.ndarray, np.ndarray]] = WeakKeyDictionary()


def pair_constants(model: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """Both arms' :func:`chain_constants`, stacked: shapes (2, 7, 5) and (2, 3, 4) (computed
    once per model)."""
    found = _PAIR_CONSTANTS.get(model)
    if found is None:
        both = [chain_constants(arm) for arm in model.arms]
        found = (np.stack([c[0] for c in both]), np.stack([c[1] for c in both]))
        _PAIR_CONSTANTS[model] = found
    return found


def _chains() -> ModuleType:
    """The compiled chains (:mod:`.kernels._chains`), imported at first use (importing the
    planner loads no compiler)."""
    return compiled("chains")


def frames(arm: ArmModel, q: np.ndarray) -> np.ndarray:
    """World transforms of frames 0 (base) to 7 (hand end) (compiled:
    :func:`.kernels._chains.arm_frames`).

    Args:
        q: shape (N, 7), rad.

    Returns:
        shape (N, 8, 4, 4).
    """
    q = writable(np.atleast_2d(q))
    rows, base = chain_constants(arm)
    out = np.empty((q.shape[0], 8, 4, 4))
    _chains().arm_frames(q, rows, base, out)
    return out


def points(arm: ArmModel, q: np.ndarray) -> np.ndarray:
    """Base, shoulder, elbow, wrist and hand-end points.

    Args:
        q: shape (N, 7), rad.

    Returns:
        shape (N, 5, 3), world frame, model units.
    """
    return frames(arm, q)[:, POINT_FRAMES][..., :3, 3]


_POINT_FRAMES = np.array(POINT_FRAMES, dtype=np.int64)


def pair_points(model: RobotModel, q: np.ndarray) -> np.ndarray:
    """Characteristic points of both arms in one batch: the chains of :func:`frames` (the same
    values, bit for bit), compiled (:func:`.kernels._chains.pair_points`).

    Args:
        q: shape (N, 14), rad, the model's joint order.

    Returns:
        shape (N, 2, 5, 3), world frame, model units.
    """
    rows, bases = pair_constants(model)
    out = np.empty((q.shape[0], ARM_COUNT, len(POINT_FRAMES), 3))
    _chains().pair_points(writable(q), rows, bases, _POINT_FRAMES, out)
    return out


SHELL_SAMPLES = 721
"""Values of the elbow joint (joint 4) sampled over its range by :func:`wrist_shell`."""
SHELL_MARGIN = 0.01
"""Elbow-joint margin (rad) inside its limits that :func:`wrist_shell`'s shell keeps."""


def wrist_shell(arm: ArmModel) -> tuple[float, float]:
    """Least and largest shoulder-wrist distance (model units) the elbow joint's limits allow,
    :data:`SHELL_MARGIN` inside them: on an S-R-S arm that distance depends on joint 4 alone."""
    lo, hi = arm.position_limits[3]
    q = np.zeros((SHELL_SAMPLES, 7))
    q[:, 3] = np.linspace(lo + SHELL_MARGIN, hi - SHELL_MARGIN, SHELL_SAMPLES)
    p = points(arm, q)
    distance = np.linalg.norm(p[:, WRIST] - p[:, SHOULDER], axis=1)
    return float(distance.min()), float(distance.max())


__all__ = [
    "POINT_FRAMES",
    "SHELL_MARGIN",
    "SHELL_SAMPLES",
    "base_transform",
    "chain_constants",
    "dh_matrices",
    "frames",
    "pair_constants",
    "pair_points",
    "points",
    "wrist_shell",
]
