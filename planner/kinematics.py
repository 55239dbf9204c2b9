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

    A frame's origin moves, joint by joint, by ``d`` along its z axis before the joint's turn
    and by ``a`` along the turned x axis: a "step" of each nonzero length, in chain order, after
    a first step to the base origin (length 1 along it).

    Attributes:
        negated_offsets: shape (2, 7), rad: minus each joint's theta offset.
        twists: shape (7, 2, 1, 1), complex: ``exp(-i alpha)`` of each DH row, joint first.
        with_a, with_d: per joint, whether any arm's row has a nonzero ``a`` (``d``).
        lengths: shape (K, 1, 2, 1), model units: each step's length per arm.
        steps_before: per point after the base, the index of its last step.
        rotations: shape (2, 3, 3): both base frames' rotations (columns: the axes).
        origins: shape (2, 3), model units: both base frames' origins.
    """

    negated_offsets: np.ndarray
    twists: np.ndarray
    with_a: tuple[bool, ...]
    with_d: tuple[bool, ...]
    lengths: np.ndarray
    steps_before: tuple[int, ...]
    rotations: np.ndarray
    origins: np.ndarray


_CHAINS: WeakKeyDictionary[RobotModel, _Chains] = WeakKeyDictionary()


def _chains(model: RobotModel) -> _Chains:
    """The model's :class:`_Chains` (cached: a model is immutable)."""
    chains = _CHAINS.get(model)
    if chains is None:
        a, alpha, d, offsets = np.moveaxis(model.dh_rows, -1, 0)
        with_a = tuple(bool(x) for x in (a != 0.0).any(axis=0))
        with_d = tuple(bool(x) for x in (d != 0.0).any(axis=0))
        lengths = [np.ones(ARM_COUNT)]
        steps_before = []
        for joint in range(JOINTS_PER_ARM):
            if with_d[joint]:
                lengths.append(d[:, joint])
            if with_a[joint]:
                lengths.append(a[:, joint])
            if joint + 1 in POINT_FRAMES:
                steps_before.append(len(lengths) - 1)
        chains = _Chains(
            negated_offsets=-offsets,
            twists=(np.cos(alpha) - 1j * np.sin(alpha)).T[:, :, None, None],
            with_a=with_a,
            with_d=with_d,
            lengths=np.array(lengths)[:, None, :, None],
            steps_before=tuple(steps_before),
            rotations=model.base_frames[:, :3, :3],
            origins=model.base_frames[:, :3, 3],
        )
        _CHAINS[model] = chains
    return chains


def pair_points(model: RobotModel, q: np.ndarray) -> np.ndarray:
    """Characteristic points of both arms in one batch: the standard DH chain of
    :func:`points` (the same values up to rounding), both arms stacked so that every numpy call
    serves both, and each joint's rotation done as two complex products.

    A frame is kept as its axes x, y, z (world vectors) and origin p. A DH transform
    ``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` turns x, y about z by theta, moves p by ``d z + a x``,
    then turns y, z about the new x by alpha. With the axes stored side by side, ``x + i y``
    times ``exp(-i theta)`` is ``x' + i u`` (u the turned y) and ``u + i z`` times
    ``exp(-i alpha)`` is ``y' + i z'``: each turn is one in-place complex multiply of a view.

    Args:
        q: shape (N, 14), rad, the model's joint order.

    Returns:
        shape (N, 2, 5, 3), world frame, model units.
    """
    chains = _chains(model)
    count = q.shape[0]
    turns = np.empty((JOINTS_PER_ARM, count, ARM_COUNT, 1, 1), dtype=complex)  # exp(-i theta)
    negated = chains.negated_offsets - q.reshape(count, ARM_COUNT, JOINTS_PER_ARM)
    np.cos(negated, out=turns.real[..., 0, 0].transpose(1, 2, 0))
    np.sin(negated, out=turns.imag[..., 0, 0].transpose(1, 2, 0))
    axes = np.empty((count, ARM_COUNT, 3, 3))  # (sample, arm, coordinate, axis x / y / z)
    axes[...] = chains.rotations
    xy = axes[..., 0:2].view(complex)  # x + i y, shape (N, 2, 3, 1)
    yz = axes[..., 1:3].view(complex)  # y + i z
    steps = np.empty((len(chains.lengths), count, ARM_COUNT, 3))  # the axes the origin moves on
    steps[0] = chains.origins
    step = 1
    for joint in range(JOINTS_PER_ARM):
        if chains.with_d[joint]:
            steps[step] = axes[..., 2]
            step += 1
        last = joint == JOINTS_PER_ARM - 1  # the hand end: no axis beyond it is needed
        if not last or chains.with_a[joint]:
            np.multiply(xy, turns[joint], out=xy)
        if chains.with_a[joint]:
            steps[step] = axes[..., 0]
            step += 1
        if not last:
            np.multiply(yz, chains.twists[joint], out=yz)
    steps *= chains.lengths
    for k in range(1, len(steps)):  # each origin: the base plus the steps so far
        steps[k] += steps[k - 1]
    out = np.empty((count, ARM_COUNT, len(POINT_FRAMES), 3))
    out[:, :, BASE] = steps[0]
    for point, last in enumerate(chains.steps_before, start=1):
        out[:, :, point] = steps[last]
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
