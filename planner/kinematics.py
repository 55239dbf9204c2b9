"""Forward kinematics of an S-R-S arm, vectorised over configurations.

Conventions (see :mod:`twinarm.planner.model`): standard DH, ``T_i = Rz(theta_i) Tz(d_i)
Tx(a_i) Rx(alpha_i)``, ``theta_i = q_i + theta_offset_i``; world = base pose * T_1 ... T_7.
The characteristic points of an arm are the base origin, the shoulder (frame 2), the elbow
(frame 4), the wrist (frame 6) and the hand end (frame 7).
"""

from __future__ import annotations

from dataclasses import dataclass
from weakref import WeakKeyDictionary

import numpy as np

from .layout import ARM_COUNT, JOINTS_PER_ARM
from .model import ArmModel, RobotModel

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


def dh_transforms(arm: ArmModel, q: np.ndarray) -> np.ndarray:
    """Per-joint DH transforms.

    Args:
        q: shape (N, 7), rad.

    Returns:
        shape (N, 7, 4, 4): ``T_i`` of each joint.
    """
    a, alpha, d, offset = arm.dh.T
    return dh_matrices(q + offset, a, alpha, d)


def base_transform(arm: ArmModel) -> np.ndarray:
    """Shape (4, 4): the base frame in the world frame."""
    T = np.eye(4)
    T[:3, :3] = arm.base_rotation
    T[:3, 3] = arm.base_xyz
    return T


def frames(arm: ArmModel, q: np.ndarray) -> np.ndarray:
    """World transforms of frames 0 (base) to 7 (hand end).

    Args:
        q: shape (N, 7), rad.

    Returns:
        shape (N, 8, 4, 4).
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    T = dh_transforms(arm, q)
    out = np.empty((q.shape[0], 8, 4, 4))
    out[:, 0] = base_transform(arm)
    for i in range(7):
        out[:, i + 1] = out[:, i] @ T[:, i]
    return out


def points(arm: ArmModel, q: np.ndarray) -> np.ndarray:
    """Base, shoulder, elbow, wrist and hand-end points.

    Args:
        q: shape (N, 7), rad.

    Returns:
        shape (N, 5, 3), world frame, model units.
    """
    return frames(arm, q)[:, POINT_FRAMES][..., :3, 3]


@dataclass(frozen=True, eq=False)
class _Chains:
    """Per-model constants of :func:`pair_points`, computed once per model.

    Attributes:
        offsets, a, cos_alpha, sin_alpha: shape (2, 7), the DH fields (rad, model units).
        template: shape (2, 7, 4, 4): the DH transforms' entries that do not depend on theta.
        bases: shape (2, 4, 4): both base frames.
    """

    offsets: np.ndarray
    a: np.ndarray
    cos_alpha: np.ndarray
    sin_alpha: np.ndarray
    template: np.ndarray
    bases: np.ndarray


_CHAINS: WeakKeyDictionary[RobotModel, _Chains] = WeakKeyDictionary()


def _chains(model: RobotModel) -> _Chains:
    """The model's :class:`_Chains` (cached: a model is immutable)."""
    chains = _CHAINS.get(model)
    if chains is None:
        a, alpha, d, offsets = np.moveaxis(model.dh_rows, -1, 0)
        cos_alpha, sin_alpha = np.cos(alpha), np.sin(alpha)
        template = np.zeros((ARM_COUNT, JOINTS_PER_ARM, 4, 4))
        template[..., 2, 1] = sin_alpha
        template[..., 2, 2] = cos_alpha
        template[..., 2, 3] = d
        template[..., 3, 3] = 1.0
        chains = _Chains(
            offsets=offsets,
            a=a,
            cos_alpha=cos_alpha,
            sin_alpha=sin_alpha,
            template=template,
            bases=model.base_frames,
        )
        _CHAINS[model] = chains
    return chains


def pair_points(model: RobotModel, q: np.ndarray) -> np.ndarray:
    """Characteristic points of both arms in one batch.

    The same standard DH chain, in the same order of operations, as :func:`points` of each arm
    (bit-identical results) with the arms stacked, so that every numpy call serves both.

    Args:
        q: shape (N, 14), rad, the model's joint order.

    Returns:
        shape (N, 2, 5, 3), world frame, model units.
    """
    chains = _chains(model)
    count = q.shape[0]
    theta = q.reshape(count, ARM_COUNT, JOINTS_PER_ARM) + chains.offsets
    T = np.empty((count, ARM_COUNT, JOINTS_PER_ARM, 4, 4))
    T[...] = chains.template
    _set_joint_rows(T, theta, chains.cos_alpha, chains.sin_alpha, chains.a)
    out = np.empty((count, ARM_COUNT, len(POINT_FRAMES), 3))
    out[:, :, BASE] = chains.bases[:, :3, 3]
    frame = chains.bases
    for joint in range(JOINTS_PER_ARM):
        frame = frame @ T[:, :, joint]
        if joint + 1 in POINT_FRAMES:
            out[:, :, POINT_FRAMES.index(joint + 1)] = frame[..., :3, 3]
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
