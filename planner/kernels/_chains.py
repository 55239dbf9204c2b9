"""Both arms' standard DH chains, compiled: world frames 0 (base) to 7 (hand end).

A chain's constants, per arm, are its DH rows as :data:`CONSTANT_COLUMNS` (shape (7, 5)) and
its base frame's first three rows (shape (3, 4)); a frame is kept as its first three rows
(axes as columns, then the origin). Frame ``k + 1`` is frame k times
``T = Rz(theta) Tz(d) Tx(a) Rx(alpha)``, ``theta = q_k + theta_offset_k``.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import callee, kernel

A, D, OFFSET, COS_ALPHA, SIN_ALPHA = range(5)
CONSTANT_COLUMNS = ("a", "d", "theta_offset", "cos(alpha)", "sin(alpha)")
"""The columns of a chain's constants (a and d in model units, the offset in rad)."""
FRAMES = 8
"""Frames of a chain: the base and one per joint."""
POINT_FRAMES = np.array([0, 2, 4, 6, 7])
"""Frame index of each characteristic point (base, shoulder, elbow, wrist, hand end)."""


@callee
def arm_chain(q, row, column, constants, base, out):
    """Write into out (8, 3, 4) the world frames of the arm whose joints are
    ``q[row, column : column + 7]`` (rad); constants (7, 5), base (3, 4)."""
    for i in range(3):
        for j in range(4):
            out[0, i, j] = base[i, j]
    for k in range(FRAMES - 1):
        theta = q[row, column + k] + constants[k, OFFSET]
        ct, st = math.cos(theta), math.sin(theta)
        ca, sa = constants[k, COS_ALPHA], constants[k, SIN_ALPHA]
        a, d = constants[k, A], constants[k, D]
        for i in range(3):
            x, y, z, p = out[k, i, 0], out[k, i, 1], out[k, i, 2], out[k, i, 3]
            out[k + 1, i, 0] = x * ct + y * st
            out[k + 1, i, 1] = (y * ct - x * st) * ca + z * sa
            out[k + 1, i, 2] = (x * st - y * ct) * sa + z * ca
            out[k + 1, i, 3] = (x * ct + y * st) * a + z * d + p


@kernel("void(float64[:, :], float64[:, :], float64[:, :], float64[:, :, :, :])")
def arm_frames(q, constants, base, out):
    """One arm's frames: q (N, 7) rad, constants (7, 5), base (3, 4); out (N, 8, 4, 4)."""
    chain = np.empty((FRAMES, 3, 4))
    for n in range(q.shape[0]):
        arm_chain(q, n, 0, constants, base, chain)
        for f in range(FRAMES):
            for i in range(3):
                for j in range(4):
                    out[n, f, i, j] = chain[f, i, j]
            out[n, f, 3, 0] = 0.0
            out[n, f, 3, 1] = 0.0
            out[n, f, 3, 2] = 0.0
            out[n, f, 3, 3] = 1.0


@kernel("void(float64[:, :], float64[:, :, :], float64[:, :, :], int64[:], float64[:, :, :, :])")
def pair_points(q, constants, bases, point_frames, out):
    """Both arms' characteristic points: q (N, 14) rad, constants (2, 7, 5), bases (2, 3, 4),
    point_frames (5,) (:data:`POINT_FRAMES`); out (N, 2, 5, 3)."""
    chain = np.empty((FRAMES, 3, 4))
    joints = constants.shape[1]
    for n in range(q.shape[0]):
        for m in range(2):
            arm_chain(q, n, m * joints, constants[m], bases[m], chain)
            for k in range(point_frames.size):
                for i in range(3):
                    out[n, m, k, i] = chain[point_frames[k], i, 3]


__all__ = ["CONSTANT_COLUMNS", "FRAMES", "POINT_FRAMES", "arm_chain", "arm_frames", "pair_points"]
