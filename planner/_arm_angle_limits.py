"""Feasible arm-angle intervals of an S-R-S arm (Shimizu et al., IEEE T-RO 24(5), 2008).

With the wrist point, the hand direction (frame-6 z axis) and joint 7 fixed, the elbow can
only turn about the shoulder-wrist axis, by the arm angle ``psi`` of
:mod:`~._inverse_kinematics` (elbow ``= centre + radius * e(psi)``, ``e(psi) = cos psi * ref +
sin psi * side``, ``side = axis x ref``). Every joint is then a function of ``psi`` in closed
form. In the arm's base frame, with ``sa_i = sin(alpha_i)`` (each +-1) and ``b_k`` the branch
sign of joint pair k:

* upper arm ``u = (elbow - shoulder) / s`` and forearm ``f = (wrist - elbow) / f_len`` are
  ``c + b cos psi + a sin psi`` (vectors): ``u = (centre - shoulder) / s + (r / s) e``,
  ``f = (wrist - centre) / f_len - (r / f_len) e``;
* joint 1 ``= atan2(b_1 sa_2 u_y, b_1 sa_2 u_x)``, joint 2 ``= b_1 acos(-sa_1 sa_2 u_z)``;
* joint 4 ``= b_2 acos(-sa_3 sa_4 u.f)``: ``u.f`` does not depend on ``psi``;
* frame 3 has ``y_3 = sa_3 u``; from ``f = sa_4 (sin t_4 x_3 - cos t_4 y_3)`` follows
  ``x_3 = (f + sa_3 sa_4 cos t_4 u) / (sa_4 sin t_4)`` and ``z_3 = x_3 x y_3``, which is
  ``-sa_3 (u x f) / (sa_4 sin t_4)`` with ``u x f = (u.axis f.e - u.e f.axis) axis x e``: both
  first order in ``(cos psi, sin psi)``. The base-z row of frames 2 and 3 gives
  ``x_3,z = sa_1 sin t_2 cos t_3`` and ``z_3,z = sa_1 sa_3 sin t_2 sin t_3``, so joint 3 ``=
  atan2(sa_1 sa_3 b_1 z_3,z, sa_1 b_1 x_3,z)``;
* frame 4 has ``x_4 = cos t_4 x_3 + sin t_4 y_3``, ``y_4 = sa_4 z_3``, ``z_4 = f``; with the
  hand direction ``h``, joint 5 ``= atan2(b_3 sa_6 y_4.h, b_3 sa_6 x_4.h)`` and joint 6 ``=
  b_3 acos(-sa_5 sa_6 f.h)``; the hand-forearm angle (where the arm limits it) bounds ``f.h``
  from below.

So each pivot joint (1, 3, 5) is ``atan2(N(psi), D(psi))`` and each hinge (2, 6) is
``b acos(S(psi))``, with ``N``, ``D``, ``S`` sinusoids ``a sin psi + b cos psi + c``. A joint
meets a limit ``L`` where ``sin L D - cos L N = 0`` (pivot) or ``S = cos L`` (hinge):
sinusoid equations with at most two roots each, in closed form. Between consecutive roots of
all joints no joint crosses a limit (the pivots' wrap at ``+-pi`` is a root too), so a test
at the midpoint of each cell decides the whole cell, and the feasible set, the intersection
over the joints, is the union of the feasible cells: no search and no stationary points
needed. Where a pair is singular (``sin t_2 = 0``,
stretched elbow ``sin t_4 = 0``, ``sin t_6 = 0``) the pivot before it is undefined; those are
isolated values of ``psi`` (or, for the elbow, a wrist on the reach shell, where the circle is
one point) and are not treated specially.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._geometry import dot
from ._inverse_kinematics import Branches, elbow_circle, reference_direction
from ._model import ArmModel
from .kernels import compiled

TWO_PI = 2.0 * np.pi
STRETCHED_SINE = 1e-9
"""|sin(joint 4 + offset)| below which the elbow is taken as stretched; frame 3 is then
undefined and no arm angle is taken as feasible (the elbow circle is a point anyway)."""


@dataclass(frozen=True)
class Sinusoid:
    """``a sin psi + b cos psi + c``, vectorised: each of a, b, c has shape (N,) or (N, 3)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray

    def at(self, psi: np.ndarray) -> np.ndarray:
        """Values at psi, shape (N, M) rad, for scalar coefficients (N,): shape (N, M)."""
        return self.on(np.sin(psi), np.cos(psi))

    def on(self, sine: np.ndarray, cosine: np.ndarray) -> np.ndarray:
        """:meth:`at` from the sine and the cosine of psi (each (N, M)), for the several
        sinusoids of the same angles."""
        return self.a[:, None] * sine + self.b[:, None] * cosine + self.c[:, None]

    def component(self, k: int) -> Sinusoid:
        """The k-th component (0, 1, 2 = x, y, z) of a vector sinusoid."""
        return Sinusoid(self.a[:, k], self.b[:, k], self.c[:, k])

    def dot(self, v: np.ndarray) -> Sinusoid:
        """Scalar sinusoid of the dot product with vectors v (N, 3) fixed in psi."""
        return Sinusoid(dot(self.a, v), dot(self.b, v), dot(self.c, v))

    def scaled(self, k: np.ndarray | float) -> Sinusoid:
        """This sinusoid times k (scalar or (N,), broadcast over components)."""
        k = np.asarray(k, dtype=float)
        if self.a.ndim == 2 and k.ndim == 1:
            k = k[:, None]
        return Sinusoid(self.a * k, self.b * k, self.c * k)

    def plus(self, other: Sinusoid) -> Sinusoid:
        """The sum of two sinusoids of the same shape."""
        return Sinusoid(self.a + other.a, self.b + other.b, self.c + other.c)

    def roots(self, value: np.ndarray) -> np.ndarray:
        """The (up to) two psi in (-pi, pi] where the sinusoid equals ``value`` (N,): shape
        (N, 2), NaN where there is none; ``a sin + b cos = R sin(psi + phi)``."""
        amplitude = np.hypot(self.a, self.b)
        phase = np.arctan2(self.b, self.a)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = (value - self.c) / amplitude
        reachable = np.abs(ratio) <= 1.0
        base = np.arcsin(np.clip(ratio, -1.0, 1.0))
        roots = np.stack([base - phase, np.pi - base - phase], axis=1)
        roots = np.angle(np.exp(1j * roots))
        return np.where(reachable[:, None], roots, np.nan)


@dataclass(frozen=True)
class ArmAngleJoints:
    """The joints of one arm as functions of the arm angle, for N wrist-hand poses.

    Attributes:
        pivots: joints 1, 3, 5 (indices 0, 2, 4) as (numerator, denominator) of atan2.
        hinges: joints 2, 6 (indices 1, 5) as the cosine of ``theta`` and the branch sign (an
            int, or per pose (N,)).
        elbow: joint 4's theta (N,) rad (independent of psi), NaN where the wrist is stretched.
        joint7: joint 7's theta (N,) rad.
        hand_cosine: ``f.h`` (forearm-hand direction cosine) as a sinusoid.
        offsets: shape (7,), the DH theta offsets (joint value = theta - offset).
    """

    pivots: tuple[tuple[Sinusoid, Sinusoid], ...]
    hinges: tuple[tuple[Sinusoid, int | np.ndarray], ...]
    elbow: np.ndarray
    joint7: np.ndarray
    hand_cosine: Sinusoid
    offsets: np.ndarray

    def sample(self, k: int) -> ArmAngleJoints:
        """The joints of pose k alone (N = 1)."""

        def take(sinusoid: Sinusoid) -> Sinusoid:
            return Sinusoid(sinusoid.a[k : k + 1], sinusoid.b[k : k + 1], sinusoid.c[k : k + 1])

        return ArmAngleJoints(
            tuple((take(n), take(d)) for n, d in self.pivots),
            tuple(
                (take(c), branch if np.ndim(branch) == 0 else np.asarray(branch)[k : k + 1])
                for c, branch in self.hinges
            ),
            self.elbow[k : k + 1],
            self.joint7[k : k + 1],
            take(self.hand_cosine),
            self.offsets,
        )

    def joints(self, psi: np.ndarray) -> np.ndarray:
        """Joint values at arm angles psi (N, M) rad: shape (N, M, 7) rad, pivots in
        (-pi, pi] before the offset is removed."""
        n, m = psi.shape
        theta = np.empty((n, m, 7))
        angle = np.sin(psi), np.cos(psi)
        for index, (numerator, denominator) in zip((0, 2, 4), self.pivots, strict=True):
            theta[..., index] = np.arctan2(numerator.on(*angle), denominator.on(*angle))
        for index, (cosine, branch) in zip((1, 5), self.hinges, strict=True):
            sign = np.reshape(branch, (-1, 1))  # one for all poses, or one per pose
            theta[..., index] = sign * np.arccos(np.clip(cosine.on(*angle), -1.0, 1.0))
        theta[..., 3] = self.elbow[:, None]
        theta[..., 6] = self.joint7[:, None]
        return theta - self.offsets


def arm_angle_joints(
    arm: ArmModel,
    wrist: np.ndarray,
    hand_direction: np.ndarray,
    joint7: np.ndarray,
    branches: Branches | tuple[np.ndarray, np.ndarray, np.ndarray],
) -> ArmAngleJoints:
    """The closed-form joints of the module docstring.

    Args:
        wrist: shape (N, 3), world frame; raises ``UNREACHABLE`` (via
            :func:`~._inverse_kinematics.elbow_circle`) outside the reach shell.
        hand_direction: shape (N, 3), unit, world frame.
        joint7: shape (N,), rad.
        branches: the branch signs of the three joint pairs: ints (every pose), or arrays
            (N,) of +-1 (one branch per pose, e.g. all 8 branches of one pose at once).
    """
    centre, radius, axis = elbow_circle(arm, wrist)
    reference = reference_direction(arm, axis)
    R = arm.base_rotation
    axis_b, ref_b = axis @ R, reference @ R
    side_b = np.cross(axis_b, ref_b)
    hand_b = hand_direction @ R
    s, f_len = arm.upper_arm, arm.forearm
    zero = np.zeros_like(axis_b)
    k_u, k_f = radius / s, -radius / f_len
    u = Sinusoid(side_b * k_u[:, None], ref_b * k_u[:, None], (centre - arm.shoulder) @ R / s)
    f = Sinusoid(side_b * k_f[:, None], ref_b * k_f[:, None], (wrist - centre) @ R / f_len)
    sa = np.sign(np.sin(arm.dh[:, 1]))
    offsets = arm.dh[:, 3]
    b1, b2, b3 = branches
    # joint 4: u.f = u.axis f.axis + u.e f.e (e _|_ axis, |e| = 1)
    u_axis, f_axis = dot(u.c, axis_b), dot(f.c, axis_b)
    u_e, f_e = k_u, k_f
    cos4 = np.clip(-sa[2] * sa[3] * (u_axis * f_axis + u_e * f_e), -1.0, 1.0)
    theta4 = b2 * np.arccos(cos4)
    sin4 = np.sin(theta4)
    stretched = np.abs(sin4) < STRETCHED_SINE
    safe_sin4 = np.where(stretched, 1.0, sin4)
    # x_3 = (f + sa_3 sa_4 cos t_4 u) / (sa_4 sin t_4)
    x3 = f.plus(u.scaled(sa[2] * sa[3] * np.cos(theta4))).scaled(1.0 / (sa[3] * safe_sin4))
    y3 = u.scaled(sa[2])
    # z_3 = -sa_3 (u x f) / (sa_4 sin t_4), u x f = (u_axis f_e - u_e f_axis) (axis x e)
    # axis x e(psi) = cos psi * side - sin psi * ref
    k_z = -sa[2] * (u_axis * f_e - u_e * f_axis) / (sa[3] * safe_sin4)
    z3 = Sinusoid(-ref_b * k_z[:, None], side_b * k_z[:, None], zero)
    x4 = x3.scaled(np.cos(theta4)).plus(y3.scaled(np.sin(theta4)))
    y4 = z3.scaled(sa[3])
    pivots = (
        (u.component(1).scaled(b1 * sa[1]), u.component(0).scaled(b1 * sa[1])),
        (z3.component(2).scaled(sa[0] * sa[2] * b1), x3.component(2).scaled(sa[0] * b1)),
        (y4.dot(hand_b).scaled(b3 * sa[5]), x4.dot(hand_b).scaled(b3 * sa[5])),
    )
    hand_cosine = f.dot(hand_b)
    hinges = (
        (u.component(2).scaled(-sa[0] * sa[1]), b1),
        (hand_cosine.scaled(-sa[4] * sa[5]), b3),
    )
    elbow = np.where(stretched, np.nan, theta4)
    return ArmAngleJoints(pivots, hinges, elbow, joint7 + offsets[6], hand_cosine, offsets)


@dataclass(frozen=True)
class FeasibleArmAngles:
    """The feasible arm angles of N poses as cells of (-pi, pi].

    Attributes:
        edges: shape (N, K + 1), sorted, from -pi to pi (NaN-free: unused edges repeat pi).
        feasible: shape (N, K): whether the cell between edges k and k + 1 is feasible.
    """

    edges: np.ndarray
    feasible: np.ndarray

    def intervals(self, sample: int) -> list[tuple[float, float]]:
        """Sample ``sample``'s feasible set as disjoint closed intervals (lo, hi) rad, sorted,
        with adjacent feasible cells merged (an interval through +-pi is split there)."""
        out: list[tuple[float, float]] = []
        edges, feasible = self.edges[sample], self.feasible[sample]
        for k in np.flatnonzero(feasible & (edges[1:] > edges[:-1])):
            lo, hi = float(edges[k]), float(edges[k + 1])
            if out and out[-1][1] == lo:
                out[-1] = (out[-1][0], hi)
            else:
                out.append((lo, hi))
        return out

    def contains(self, psi: np.ndarray) -> np.ndarray:
        """Whether arm angles psi (N, M) rad (any real) are feasible at their samples:
        (N, M)."""
        wrapped = np.angle(np.exp(1j * psi))
        inside = np.empty(wrapped.shape, dtype=bool)
        compiled("arm_angles").feasible_cells(self.edges, wrapped, self.feasible, inside)
        return inside

    def interval_of(self, sample: int, psi: float) -> tuple[float, float] | None:
        """The feasible interval (lo, hi), unwrapped to contain ``psi`` (rad, any real), that
        holds psi at ``sample``; intervals meeting at +-pi are joined; None if psi is
        infeasible there. ``(-inf, inf)`` if every arm angle is feasible."""
        merged = self.intervals(sample)
        if not merged:
            return None
        if merged[0][0] <= -np.pi and merged[-1][1] >= np.pi:
            if len(merged) == 1:
                return -np.inf, np.inf
            # the interval through +-pi: join its two halves
            merged = [(merged[-1][0] - TWO_PI, merged[0][1]), *merged[1:-1]]
        turns = np.floor((psi + np.pi) / TWO_PI)
        for lo, hi in merged:
            for shift in (turns * TWO_PI, (turns + 1) * TWO_PI, (turns - 1) * TWO_PI):
                if lo + shift <= psi <= hi + shift:
                    return lo + shift, hi + shift
        return None

    def nearest(self, sample: int, psi: float) -> float | None:
        """The feasible arm angle (rad, unwrapped near psi) closest to psi at ``sample``;
        None where none is feasible."""
        wrapped = float(np.angle(np.exp(1j * psi)))
        best: float | None = None
        for lo, hi in self.intervals(sample):
            for shift in (-TWO_PI, 0.0, TWO_PI):
                candidate = min(max(wrapped - shift, lo), hi) + shift
                if best is None or abs(candidate - wrapped) < abs(best - wrapped):
                    best = candidate
        return None if best is None else best + (psi - wrapped)


def feasible_arm_angles(
    joints: ArmAngleJoints, limits: np.ndarray, least_hand_cosine: float = -np.inf
) -> FeasibleArmAngles:
    """The arm angles at which every joint is within its limits.

    Args:
        joints: the closed-form joints of N poses.
        limits: shape (7, 2) or (N, 7, 2), ``[lo, hi]`` of each joint value, rad; a joint
            value is compared modulo 2 pi (a path's continuous value is within limits
            exactly where its wrapped value is, when the limits span less than a turn); a
            joint whose limits span a turn or more (``[-inf, inf]``: not asked) is never out.
        least_hand_cosine: least allowed forearm-hand direction cosine ``f.h`` (the arm's
            hand-forearm angle limit; -inf: none).

    Returns:
        The feasible cells of each pose.
    """
    n = joints.elbow.shape[0]
    limits = np.broadcast_to(limits, (n, 7, 2))
    theta_limits = limits + joints.offsets[None, :, None]
    edges = [np.full((n, 1), -np.pi), np.full((n, 1), np.pi)]
    unbounded = np.all(limits[:, :, 1] - limits[:, :, 0] >= TWO_PI, axis=0)
    for index, (numerator, denominator) in zip((0, 2, 4), joints.pivots, strict=True):
        if unbounded[index]:
            continue
        for bound in (theta_limits[:, index, 0], theta_limits[:, index, 1], np.full(n, np.pi)):
            crossing = denominator.scaled(np.sin(bound)).plus(numerator.scaled(-np.cos(bound)))
            edges.append(crossing.roots(np.zeros(n)))
    for index, (cosine, _) in zip((1, 5), joints.hinges, strict=True):
        if unbounded[index]:
            continue
        for side in (0, 1):
            edges.append(cosine.roots(np.cos(theta_limits[:, index, side])))
    if np.isfinite(least_hand_cosine):
        edges.append(joints.hand_cosine.roots(np.full(n, least_hand_cosine)))
    cuts = np.sort(np.where(np.isnan(all_edges := np.hstack(edges)), np.pi, all_edges), axis=1)
    middles = 0.5 * (cuts[:, :-1] + cuts[:, 1:])
    q = joints.joints(middles)
    span = (limits[:, :, 1] - limits[:, :, 0])[:, None, :]
    with np.errstate(invalid="ignore"):
        above_lower = np.mod(q - limits[:, None, :, 0], TWO_PI)
    inside = np.all((span >= TWO_PI) | (above_lower <= span), axis=2)
    if np.isfinite(least_hand_cosine):
        inside &= joints.hand_cosine.at(middles) >= least_hand_cosine
    inside &= ~np.isnan(joints.elbow)[:, None]
    return FeasibleArmAngles(cuts, inside)


__all__ = [
    "STRETCHED_SINE",
    "TWO_PI",
    "ArmAngleJoints",
    "FeasibleArmAngles",
    "Sinusoid",
    "arm_angle_joints",
    "feasible_arm_angles",
]
