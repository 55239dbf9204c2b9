"""The independent checker of twinarm trajectories (the test oracle, usable outside the tests).

Everything here is written from first principles and works from the plain model *document*
(design section 3, ``RobotModel.to_document()``); it imports nothing from ``twinarm.planner``
(only numpy), so a bug in the planner's kinematics or verification cannot hide a bad plan.
The test suite checks the planner with it (``from twinarm.evaluation import checker as
oracle``); ``twinarm evaluate`` checks every plan with :func:`check_trajectory`.

Conventions (design section 3):

* standard (distal) DH: ``T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``,
  ``theta_i = q_i + theta_offset_i``, rows ``[a, alpha, d, theta_offset]``;
* the base pose is ``xyz`` plus fixed-axis roll-pitch-yaw as in URDF:
  ``R = Rz(yaw) Ry(pitch) Rx(roll)``;
* the links of an arm are the segments between the world points base origin, shoulder (frame-2
  origin), elbow (frame-4 origin), wrist (frame-6 origin) and hand end (frame-7 origin);
* the clearance is the least distance between the axes (segments) of links of different arms.

Lengths are in the model's units, angles in rad, times in s.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

# The checker states the joint layout itself: it is independent of the planner by design.
JOINTS_PER_ARM = 7
ARM_COUNT = 2
JOINT_COUNT = ARM_COUNT * JOINTS_PER_ARM
POINT_FRAMES = (0, 2, 4, 6, 7)
"""Frame indices whose origins are the arm's points: base, shoulder, elbow, wrist, hand end."""
POINT_NAMES = ("base", "shoulder", "elbow", "wrist", "hand end")
LINK_NAMES = ("column", "upper_arm", "forearm", "hand")
"""Links in order: base-shoulder, shoulder-elbow, elbow-wrist, wrist-hand end."""

# --- tolerances (each named once) ---------------------------------------------------------------

SEGMENT_PARALLEL_TOLERANCE = 1e-12
"""Relative size (dimensionless) of the 2x2 determinant below which two segments are treated as
parallel when solving for the interior closest points (the boundary candidates are exact anyway)."""
TIME_TOLERANCE = 1e-9
"""s: allowed deviation of time_from_start[0] from 0 and of each interval from the period."""
ENDPOINT_TOLERANCE = 1e-9
"""rad: allowed |positions[0] - start| and |positions[-1] - goal| per joint."""
POSITION_LIMIT_TOLERANCE = 1e-9
"""rad: allowed excursion of a joint beyond its position limits."""
LIMIT_RELATIVE_TOLERANCE = 1e-6
"""Dimensionless: |v| and |a| may exceed limit * scale by this fraction of it (rounding only)."""
REST_TOLERANCE = 1e-9
"""rad/s and rad/s^2: allowed |v| and |a| at the first and last sample (rest to rest)."""
CONSISTENCY_ABSOLUTE_TOLERANCE = 1e-9
"""rad (positions) and rad/s (velocities): slack for floating-point rounding of the integrations."""
ACCELERATION_CONSISTENCY_FRACTION = 0.02
"""Dimensionless: the mean acceleration over an interval may leave the range spanned by the sampled
accelerations at its ends by this fraction of the joint's (scaled) acceleration limit."""
CLEARANCE_SAMPLE_TOLERANCE = 1e-9
"""Dimensionless: a sampled link distance may fall short of the safety distance by this fraction of
it (rounding only)."""
CLEARANCE_BETWEEN_SAMPLES_FRACTION = 1e-3
"""Dimensionless: between samples the link distance is certified to be at least
safety * (1 - this fraction); the subdivision stops once that is proved."""
CLEARANCE_MAX_BISECTIONS = 40
"""Safety stop of the between-samples subdivision (never reached for finite inputs)."""
HAND_ANGLE_TOLERANCE = 1e-9
"""Dimensionless: dot(forearm, hand) may be as low as -(cos(limit) + this) * |forearm| * |hand|,
where limit is the arm's ``min_hand_forearm_angle``."""
MAX_REPORTED = 3
"""How many occurrences of one kind of violation are spelled out (the count is always given)."""


# --- kinematics ---------------------------------------------------------------------------------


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
    theta = np.asarray(theta, dtype=float)
    n = theta.shape[0]
    rz = np.tile(np.eye(4), (n, 1, 1))
    rz[:, :3, :3] = _rot_z(theta)
    tz = np.eye(4)
    tz[2, 3] = d
    tx = np.eye(4)
    tx[0, 3] = a
    rx = np.eye(4)
    rx[:3, :3] = _rot_x(np.asarray(alpha, dtype=float))
    return rz @ (tz @ tx @ rx)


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
    dh = np.asarray(arm_doc["dh"], dtype=float)
    n = q.shape[0]
    out = np.empty((n, JOINTS_PER_ARM + 1, 4, 4))
    out[:, 0] = base_transform(arm_doc)
    for i in range(JOINTS_PER_ARM):
        a, alpha, d, offset = dh[i]
        out[:, i + 1] = out[:, i] @ dh_transform(a, alpha, d, q[:, i] + offset)
    return out


def arm_points(arm_doc: Mapping[str, Any], q: np.ndarray) -> np.ndarray:
    """World points of one arm.

    Args:
        arm_doc: one entry of the model document's ``arms``.
        q: shape (N, 7) or (7,), joint positions, rad.

    Returns:
        Shape (N, 5, 3), model units: base origin, shoulder (frame-2 origin), elbow (frame-4
        origin), wrist (frame-6 origin), hand end (frame-7 origin).
    """
    return frames(arm_doc, q)[:, list(POINT_FRAMES)][..., :3, 3]


def joint_reach(arm_doc: Mapping[str, Any]) -> np.ndarray:
    """Shape (7,), model units: for each joint j, a bound on the distance from joint j's axis of
    any point of the arm that joint j moves.

    Joint j's axis is the z axis of frame j-1 and passes through that frame's origin o_{j-1}.
    Every point moved by joint j lies on a link downstream of o_{j-1}, i.e. on a segment between
    consecutive frame origins o_{i-1}, o_i with i >= j, and o_i - o_{i-1} = d_i z_{i-1} + a_i x_i.
    By the triangle inequality (and convexity of the distance along a segment) such a point is
    within sum_{i >= j} (|a_i| + |d_i|) of o_{j-1}, hence at most that far from the axis. The
    bound never exceeds the arm's total length sum_i (|a_i| + |d_i|).
    """
    dh = np.asarray(arm_doc["dh"], dtype=float)
    lengths = np.abs(dh[:, 0]) + np.abs(dh[:, 2])
    return np.cumsum(lengths[::-1])[::-1]


def hand_forearm_limit(arm_doc: Mapping[str, Any]) -> float | None:
    """The arm's least allowed hand-forearm angle (rad), its document's optional
    ``min_hand_forearm_angle``; ``None`` when absent (no limit beyond the joint limits)."""
    limit = arm_doc.get("min_hand_forearm_angle")
    return None if limit is None else float(limit)


def hand_forearm_angle(arm_doc: Mapping[str, Any], q: np.ndarray) -> np.ndarray:
    """Hand-forearm angle of one arm: pi minus the angle between the forearm direction (elbow to
    wrist) and the hand direction (wrist to hand end), so pi is a straight wrist.

    Args:
        arm_doc: one entry of the model document's ``arms``.
        q: shape (N, 7) or (7,), joint positions, rad.

    Returns:
        Shape (N,), rad, in [0, pi].
    """
    pts = arm_points(arm_doc, q)
    forearm = pts[:, 3] - pts[:, 2]
    hand = pts[:, 4] - pts[:, 3]
    lengths = np.linalg.norm(forearm, axis=1) * np.linalg.norm(hand, axis=1)
    cosine = np.einsum("nk,nk->n", forearm, hand) / np.maximum(lengths, np.finfo(float).tiny)
    return np.pi - np.arccos(np.clip(cosine, -1.0, 1.0))


# --- segment distance ---------------------------------------------------------------------------


def _closest_on_segment(
    point: np.ndarray, origin: np.ndarray, direction: np.ndarray, length2: np.ndarray
) -> np.ndarray:
    """Clamped parameter in [0, 1] of the point of a segment closest to ``point``.

    Shapes (..., 3), (..., 3), (..., 3), (...,) -> (...,). A zero-length segment gives 0.
    """
    safe = np.where(length2 > 0, length2, 1.0)
    u = np.einsum("...k,...k->...", point - origin, direction) / safe
    return np.where(length2 > 0, np.clip(u, 0.0, 1.0), 0.0)


def segment_distance(
    p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact least distance between segments P = [p0, p1] and Q = [q0, q1].

    With P(s) = p0 + s (p1 - p0) and Q(t) = q0 + t (q1 - q0), the squared distance
    f(s, t) = |P(s) - Q(t)|^2 is a convex quadratic on the square [0, 1]^2. Its minimum is either
    the unconstrained stationary point (if that lies in the square) or lies on one of the four
    edges s = 0, s = 1, t = 0, t = 1. On each edge f is a convex quadratic in one variable, whose
    minimum over [0, 1] is the clamped projection of the fixed end point onto the other segment:
    exact, and well defined for zero-length segments (parameter 0). Parallel segments have no
    unique stationary point, but then the set of minimisers is a line meeting the boundary, so the
    edge candidates contain the minimum. The interior candidate (clamped into the square) is a
    real pair of points, so including it can only lower the result towards the true minimum.
    The result is the least of these five candidates, each evaluated as an actual point distance.

    Args:
        p0, p1, q0, q1: shape (..., 3), broadcastable, model units.

    Returns:
        ``(distance, s, t)``, each of the broadcast leading shape: the least distance and the
        parameters in [0, 1] of the closest points P(s), Q(t).
    """
    p0, p1, q0, q1 = (np.asarray(x, dtype=float) for x in (p0, p1, q0, q1))
    p0, p1, q0, q1 = np.broadcast_arrays(p0, p1, q0, q1)
    u = p1 - p0
    v = q1 - q0
    w = p0 - q0
    uu = np.einsum("...k,...k->...", u, u)
    vv = np.einsum("...k,...k->...", v, v)
    uv = np.einsum("...k,...k->...", u, v)
    uw = np.einsum("...k,...k->...", u, w)
    vw = np.einsum("...k,...k->...", v, w)

    # Interior stationary point: grad f = 0  <=>  [uu -uv; -uv vv] [s t]^T = [-uw vw]^T.
    det = uu * vv - uv * uv
    regular = det > SEGMENT_PARALLEL_TOLERANCE * uu * vv
    safe_det = np.where(regular, det, 1.0)
    s_in = np.where(regular, np.clip((uv * vw - vv * uw) / safe_det, 0.0, 1.0), 0.0)
    t_in = np.where(regular, np.clip((uu * vw - uv * uw) / safe_det, 0.0, 1.0), 0.0)

    zeros = np.zeros_like(uu)
    ones = np.ones_like(uu)
    candidates_s = [s_in, zeros, ones]
    candidates_t = [t_in]
    # Edges s = 0 and s = 1: project p0 and p1 onto Q.
    candidates_t.append(_closest_on_segment(p0, q0, v, vv))
    candidates_t.append(_closest_on_segment(p1, q0, v, vv))
    # Edges t = 0 and t = 1: project q0 and q1 onto P.
    candidates_s.append(_closest_on_segment(q0, p0, u, uu))
    candidates_s.append(_closest_on_segment(q1, p0, u, uu))
    candidates_t.extend([zeros, ones])

    s_all = np.stack(candidates_s, -1)
    t_all = np.stack(candidates_t, -1)
    gap = (
        p0[..., None, :]
        + s_all[..., None] * u[..., None, :]
        - q0[..., None, :]
        - t_all[..., None] * v[..., None, :]
    )
    dist = np.sqrt(np.einsum("...ck,...ck->...c", gap, gap))
    best = np.argmin(dist, axis=-1)[..., None]
    return (
        np.take_along_axis(dist, best, -1)[..., 0],
        np.take_along_axis(s_all, best, -1)[..., 0],
        np.take_along_axis(t_all, best, -1)[..., 0],
    )


# --- link distance ------------------------------------------------------------------------------


def link_distance(model_doc: Mapping[str, Any], q14: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least distance between a link of the first arm and a link of the second.

    Args:
        model_doc: the model document.
        q14: shape (N, 14) or (14,), joint positions of both arms, rad.

    Returns:
        ``(distance, pair)``: shape (N,) least distance over the 4 x 4 link pairs (model units),
        and shape (N, 2) int, the indices into :data:`LINK_NAMES` of the first and second arm's
        link of the closest pair.
    """
    q14 = np.atleast_2d(np.asarray(q14, dtype=float))
    if q14.shape[1:] != (JOINT_COUNT,):
        raise ValueError(f"q14 must have shape (N, {JOINT_COUNT}), got {q14.shape}")
    arm1, arm2 = model_doc["arms"]
    pts1 = arm_points(arm1, q14[:, :JOINTS_PER_ARM])
    pts2 = arm_points(arm2, q14[:, JOINTS_PER_ARM:])
    # Links as (N, 4, 1, 3) against (N, 1, 4, 3): all 16 pairs at once.
    dist, _, _ = segment_distance(
        pts1[:, :-1, None], pts1[:, 1:, None], pts2[:, None, :-1], pts2[:, None, 1:]
    )
    flat = dist.reshape(len(q14), -1)
    index = np.argmin(flat, axis=1)
    links = len(LINK_NAMES)
    return flat[np.arange(len(q14)), index], np.stack([index // links, index % links], axis=1)


# --- trajectory check ---------------------------------------------------------------------------


def _fmt(value: float) -> str:
    """A number as Python prints a float (no numpy scalar decoration)."""
    return repr(float(value))


def _joint_label(model_doc: Mapping[str, Any], joint: int) -> str:
    names = model_doc.get("joint_names") or []
    name = names[joint] if joint < len(names) else f"joint {joint}"
    arm = model_doc["arms"][joint // JOINTS_PER_ARM]["name"]
    return f"joint {joint} ({name!r}, joint {joint % JOINTS_PER_ARM + 1} of arm {arm!r})"


def _report(violations: list[str], kind: str, mask: np.ndarray, describe: Any) -> None:
    """Append one message for the occurrences in ``mask`` (shape (N, J)), naming the first few."""
    hits = np.argwhere(mask)
    if hits.size == 0:
        return
    shown = "; ".join(describe(*(int(i) for i in hit)) for hit in hits[:MAX_REPORTED])
    more = f" (and {len(hits) - MAX_REPORTED} more)" if len(hits) > MAX_REPORTED else ""
    violations.append(f"{kind}: {len(hits)} violation(s): {shown}{more}")


def _limits(model_doc: Mapping[str, Any], field: str) -> np.ndarray:
    return np.concatenate([np.asarray(arm[field], dtype=float) for arm in model_doc["arms"]])


def _continuous_clearance(
    model_doc: Mapping[str, Any], times: np.ndarray, positions: np.ndarray, safety: float
) -> list[str]:
    """Check the link distance between samples, on the joint-space linear interpolant.

    Argument. Along q(lam) = q_k + lam (q_{k+1} - q_k), lam in [0, 1], the velocity of any point
    p of an arm is sum_j (z_j x (p - o_j)) dq_j, where |z_j x (p - o_j)| is p's distance from
    joint j's axis, at most ``joint_reach[j]`` (see :func:`joint_reach`); points joint j does not
    move contribute nothing. So over a sub-interval of width w in lam every point of arm m moves
    at most w B_m with B_m = sum_j |dq_j| reach_j, every link of arm m stays within Hausdorff
    distance w B_m of where it was, and the least link distance D(lam) is Lipschitz with
    constant K = B_1 + B_2. On a sub-interval [lam_a, lam_b] (width w) with end values D_a, D_b,
    every point is within min(lam - lam_a, lam_b - lam) of an end, so
    D >= max(D_a - K (lam - lam_a), D_b - K (lam_b - lam)) >= (D_a + D_b - K w) / 2.
    A sub-interval is certified when that bound is >= safety (1 - CLEARANCE_BETWEEN_SAMPLES_
    FRACTION); otherwise it is bisected and the midpoint is evaluated (a midpoint below the
    safety distance is a violation). Once K w / 2 <= the allowed shortfall, ends at the safety
    distance certify, so the subdivision is finite (about log2(K / shortfall) levels) and the
    step between neighbouring evaluated configurations is then a small fraction of the margin.

    The interpolant is what the samples define; a smooth motion through the same samples
    deviates from it by at most a_max h^2 / 8 per joint within an interval of length h.
    """
    floor = safety * (1.0 - CLEARANCE_BETWEEN_SAMPLES_FRACTION)
    sample_floor = safety * (1.0 - CLEARANCE_SAMPLE_TOLERANCE)
    reach = np.concatenate([joint_reach(arm) for arm in model_doc["arms"]])
    dq = np.abs(np.diff(positions, axis=0))
    lipschitz = (
        dq[:, :JOINTS_PER_ARM] @ reach[:JOINTS_PER_ARM]
        + dq[:, JOINTS_PER_ARM:] @ reach[JOINTS_PER_ARM:]
    )
    dist, _ = link_distance(model_doc, positions)
    # Pending sub-intervals: interval index k, lam_a, lam_b, D_a, D_b.
    k = np.arange(len(positions) - 1)
    lam_a, lam_b = np.zeros(len(k)), np.ones(len(k))
    d_a, d_b = dist[:-1], dist[1:]
    failures: list[tuple[float, float]] = []
    for _ in range(CLEARANCE_MAX_BISECTIONS):
        bound = 0.5 * (d_a + d_b - lipschitz[k] * (lam_b - lam_a))
        pending = (bound < floor) & (d_a >= sample_floor) & (d_b >= sample_floor)
        if not pending.any():
            break
        k, lam_a, lam_b, d_a, d_b = (x[pending] for x in (k, lam_a, lam_b, d_a, d_b))
        lam_m = 0.5 * (lam_a + lam_b)
        q_m = positions[k] + lam_m[:, None] * (positions[k + 1] - positions[k])
        d_m, _ = link_distance(model_doc, q_m)
        bad = d_m < sample_floor
        failures.extend(
            zip(
                times[k[bad]] + lam_m[bad] * (times[k[bad] + 1] - times[k[bad]]),
                d_m[bad],
                strict=True,
            )
        )
        k, lam_a, lam_b, d_a, d_b = (
            np.concatenate(pair)
            for pair in ((k, k), (lam_a, lam_m), (lam_m, lam_b), (d_a, d_m), (d_m, d_b))
        )
    else:
        return [
            f"clearance between samples: could not certify {len(k)} sub-interval(s) in "
            f"{CLEARANCE_MAX_BISECTIONS} bisections"
        ]
    if not failures:
        return []
    failures.sort()
    worst = min(failures, key=lambda f: f[1])
    return [
        f"clearance between samples: the interpolated motion comes closer than the safety "
        f"distance {_fmt(safety)} at {len(failures)} point(s), first at "
        f"t = {failures[0][0]:.6g} s (distance {failures[0][1]:.6g}), least "
        f"{worst[1]:.6g} at t = {worst[0]:.6g} s"
    ]


def check_trajectory(
    model_doc: Mapping[str, Any],
    start: Any,
    goal: Any,
    time_from_start: Any,
    positions: Any,
    velocities: Any,
    accelerations: Any,
    *,
    safety_distance: float | None = None,
    velocity_scale: float = 1.0,
    acceleration_scale: float = 1.0,
    sample_period: float = 0.01,
) -> list[str]:
    """Every way the trajectory breaks the contract, as human-readable messages (empty = OK).

    Args:
        model_doc: the model document.
        start, goal: shape (14,), rad.
        time_from_start: shape (N,), s.
        positions: shape (N, 14), rad.
        velocities: shape (N, 14), rad/s.
        accelerations: shape (N, 14), rad/s^2.
        safety_distance: least allowed link distance, model units (``None``: the model's).
        velocity_scale, acceleration_scale: fractions of the limits that apply.
        sample_period: s.

    Each message starts with its kind: ``shape``, ``finite``, ``time``, ``start``, ``goal``,
    ``position limit``, ``velocity limit``, ``acceleration limit``, ``position/velocity
    consistency``, ``velocity/acceleration consistency``, ``rest``, ``clearance``, ``clearance
    between samples``, ``hand-forearm angle``.

    Consistency (per interval k of length h = t_{k+1} - t_k, per joint j, A_j = acceleration
    limit * scale * (1 + LIMIT_RELATIVE_TOLERANCE)):

    * positions from velocities: |q_{k+1} - q_k - h (v_k + v_{k+1}) / 2| <= A_j h^2 / 4 + eps.
      Justification: e(t) = v(t) - chord(t) vanishes at both ends and, with |dv/dt| <= A and
      chord slope m, has slope in [-A - m, A - m]; hence e <= min((A - m) t, (A + m) (h - t)) and
      |integral of e| <= (A^2 - m^2) h^2 / (4 A) <= A h^2 / 4. This is sound for any motion with
      bounded acceleration, including acceleration jumps (trapezoidal velocity profiles).
    * velocities from accelerations: no jerk bound is known, and accelerations may jump inside an
      interval, so the trapezoid rule is not usable with a small tolerance. Instead the mean
      acceleration (v_{k+1} - v_k) / h must lie in [min(a_k, a_{k+1}), max(a_k, a_{k+1})]
      widened by ACCELERATION_CONSISTENCY_FRACTION * A_j + eps / h. This holds exactly when the
      acceleration is monotone within each interval (linear, or constant with one jump); a
      smooth acceleration with an extremum inside an interval exceeds the range by about
      h^2 |a''| / 8, far below 2 % of the limit at a 10 ms period.
    """
    v: list[str] = []
    arms = model_doc["arms"]
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    times = np.asarray(time_from_start, dtype=float)
    pos, vel, acc = (np.asarray(x, dtype=float) for x in (positions, velocities, accelerations))

    n = times.shape[0] if times.ndim == 1 else -1
    for name, array, shape in (
        ("start", start, (JOINT_COUNT,)),
        ("goal", goal, (JOINT_COUNT,)),
        ("time_from_start", times, (max(n, 1),)),
        ("positions", pos, (max(n, 1), JOINT_COUNT)),
        ("velocities", vel, (max(n, 1), JOINT_COUNT)),
        ("accelerations", acc, (max(n, 1), JOINT_COUNT)),
    ):
        if array.shape != shape:
            v.append(f"shape: {name} has shape {list(array.shape)}, expected {list(shape)}")
    if v:
        return v
    for name, array in (
        ("start", start),
        ("goal", goal),
        ("time_from_start", times),
        ("positions", pos),
        ("velocities", vel),
        ("accelerations", acc),
    ):
        if not np.all(np.isfinite(array)):
            bad = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
            v.append(f"finite: {name}{list(bad)} = {_fmt(array[bad])} is not finite")
    if v:
        return v

    label = lambda j: _joint_label(model_doc, j)  # noqa: E731

    # Time.
    if abs(times[0]) > TIME_TOLERANCE:
        v.append(f"time: time_from_start[0] = {_fmt(times[0])} s, expected 0")
    dt = np.diff(times)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0))
        v.append(
            f"time: not strictly increasing: time_from_start[{k + 1}] = "
            f"{_fmt(times[k + 1])} s <= time_from_start[{k}] = {_fmt(times[k])} s"
        )
    if len(dt) > 1:
        off = np.abs(dt[:-1] - sample_period) > TIME_TOLERANCE
        if off.any():
            k = int(np.argmax(off))
            v.append(
                f"time: {int(off.sum())} interval(s) differ from the sample period "
                f"{_fmt(sample_period)} s, first time_from_start[{k + 1}] - "
                f"time_from_start[{k}] = {_fmt(dt[k])} s"
            )
    if len(dt) and dt[-1] > sample_period + TIME_TOLERANCE:
        v.append(
            f"time: the last interval {_fmt(dt[-1])} s is longer than the sample period "
            f"{_fmt(sample_period)} s"
        )

    # End points.
    for kind, sample, target in (("start", 0, start), ("goal", len(pos) - 1, goal)):
        _report(
            v,
            kind,
            (np.abs(pos[sample] - target) > ENDPOINT_TOLERANCE)[None],
            lambda _, j, sample=sample, target=target, kind=kind: (
                f"positions[{sample}][{j}] = {_fmt(pos[sample, j])} rad but {kind} "
                f"{label(j)} is {_fmt(target[j])} rad"
            ),
        )

    # Limits.
    lim = np.vstack([np.asarray(arm["position_limits"], dtype=float) for arm in arms])
    _report(
        v,
        "position limit",
        (pos < lim[:, 0] - POSITION_LIMIT_TOLERANCE) | (pos > lim[:, 1] + POSITION_LIMIT_TOLERANCE),
        lambda k, j: (
            f"positions[{k}][{j}] = {_fmt(pos[k, j])} rad of {label(j)} is outside "
            f"[{_fmt(lim[j, 0])}, {_fmt(lim[j, 1])}]"
        ),
    )
    vmax = _limits(model_doc, "velocity_limits") * velocity_scale
    amax = _limits(model_doc, "acceleration_limits") * acceleration_scale
    for kind, values, bound, unit in (
        ("velocity limit", vel, vmax, "rad/s"),
        ("acceleration limit", acc, amax, "rad/s^2"),
    ):
        _report(
            v,
            kind,
            np.abs(values) > bound * (1.0 + LIMIT_RELATIVE_TOLERANCE),
            lambda k, j, values=values, bound=bound, unit=unit: (
                f"|{_fmt(values[k, j])}| {unit} at sample {k} of {label(j)} exceeds "
                f"{_fmt(bound[j])}"
            ),
        )

    # Consistency.
    if len(dt) and np.all(dt > 0):
        h = dt[:, None]
        a_bound = amax * (1.0 + LIMIT_RELATIVE_TOLERANCE)
        pos_error = np.abs(np.diff(pos, axis=0) - h * (vel[:-1] + vel[1:]) / 2)
        pos_tol = a_bound * h**2 / 4 + CONSISTENCY_ABSOLUTE_TOLERANCE
        _report(
            v,
            "position/velocity consistency",
            pos_error > pos_tol,
            lambda k, j: (
                f"interval {k}-{k + 1} of {label(j)}: positions change by "
                f"{_fmt(pos[k + 1, j] - pos[k, j])} rad, the velocities integrate to "
                f"{_fmt(dt[k] * (vel[k, j] + vel[k + 1, j]) / 2)} rad "
                f"(tolerance {pos_tol[k, j]:.3g})"
            ),
        )
        mean_acc = np.diff(vel, axis=0) / h
        slack = ACCELERATION_CONSISTENCY_FRACTION * a_bound + CONSISTENCY_ABSOLUTE_TOLERANCE / h
        low = np.minimum(acc[:-1], acc[1:]) - slack
        high = np.maximum(acc[:-1], acc[1:]) + slack
        _report(
            v,
            "velocity/acceleration consistency",
            (mean_acc < low) | (mean_acc > high),
            lambda k, j: (
                f"interval {k}-{k + 1} of {label(j)}: mean acceleration "
                f"{_fmt(mean_acc[k, j])} rad/s^2 is outside the sampled range "
                f"[{_fmt(acc[k : k + 2, j].min())}, {_fmt(acc[k : k + 2, j].max())}] rad/s^2 "
                f"(slack {slack[k, j]:.3g})"
            ),
        )

    # Rest to rest.
    for sample in sorted({0, len(pos) - 1}):
        for what, values, unit in (("velocity", vel, "rad/s"), ("acceleration", acc, "rad/s^2")):
            _report(
                v,
                "rest",
                (np.abs(values[sample]) > REST_TOLERANCE)[None],
                lambda _, j, sample=sample, what=what, values=values, unit=unit: (
                    f"{what} at sample {sample} of {label(j)} is {_fmt(values[sample, j])} "
                    f"{unit}, expected 0"
                ),
            )

    # Clearance at the samples and between them.
    safety = float(model_doc["safety_distance"] if safety_distance is None else safety_distance)
    dist, pair = link_distance(model_doc, pos)
    close = dist < safety * (1.0 - CLEARANCE_SAMPLE_TOLERANCE)
    _report(
        v,
        "clearance",
        close[:, None],
        lambda k, _: (
            f"sample {k} (t = {_fmt(times[k])} s): links "
            f"{LINK_NAMES[pair[k, 0]]} of arm {arms[0]['name']!r} and "
            f"{LINK_NAMES[pair[k, 1]]} of arm {arms[1]['name']!r} are "
            f"{_fmt(dist[k])} apart, less than the safety distance {_fmt(safety)}"
        ),
    )
    if len(pos) > 1:
        v.extend(_continuous_clearance(model_doc, times, pos, safety))

    # Hand-forearm angle, on the arms that set a limit.
    for m, arm in enumerate(arms):
        limit = hand_forearm_limit(arm)
        if limit is None:
            continue
        pts = arm_points(arm, pos[:, m * JOINTS_PER_ARM : (m + 1) * JOINTS_PER_ARM])
        forearm = pts[:, 3] - pts[:, 2]
        hand = pts[:, 4] - pts[:, 3]
        dot = np.einsum("nk,nk->n", forearm, hand)
        lengths = np.linalg.norm(forearm, axis=1) * np.linalg.norm(hand, axis=1)
        floor = -(np.cos(limit) + HAND_ANGLE_TOLERANCE) * lengths
        angle = hand_forearm_angle(arm, pos[:, m * JOINTS_PER_ARM : (m + 1) * JOINTS_PER_ARM])
        _report(
            v,
            "hand-forearm angle",
            (dot < floor)[:, None],
            lambda k, _, arm=arm, angle=angle, limit=limit: (
                f"sample {k} of arm "
                f"{arm['name']!r}: the hand-forearm angle {np.degrees(angle[k]):.6g} deg is "
                f"below the arm's limit {np.degrees(limit):.6g} deg"
            ),
        )
    return v


def plan_violations(
    model_doc: Mapping[str, Any], start: Any, goal: Any, plan: Any, **options: Any
) -> list[str]:
    """:func:`check_trajectory` of a plan: anything with a ``trajectory`` holding
    ``time_from_start`` (N,) s, ``positions``, ``velocities`` and ``accelerations`` (N, 14)
    in rad, rad/s and rad/s^2; ``options`` as for :func:`check_trajectory`."""
    t = plan.trajectory
    return check_trajectory(
        model_doc,
        start,
        goal,
        t.time_from_start,
        t.positions,
        t.velocities,
        t.accelerations,
        **options,
    )
