"""Closed-form time law of a straight joint-space line, rest to rest, all joints synchronised.

On the line ``q(s) = start + s (goal - start)``, ``s`` in [0, 1], joint ``j`` moves at
``delta_j s_dot`` and accelerates at ``delta_j s_ddot``, so the limits are limits on ``s`` alone:
``|s_dot| <= V = min_j v_j / |delta_j|`` and ``|s_ddot| <= A = min_j a_j / |delta_j|``. The
time-optimal motion is the bang-bang profile of ``s`` (accelerate at ``A``, cruise at ``V`` if it
is reached, decelerate at ``A``). Its acceleration jumps; one box filter of width ``w``
(:data:`REVERSAL_S`) turns each jump into a linear ramp of duration ``w``, so the filtered ``s``
is C2 in time with bounded jerk, lasts ``w`` longer than the bang-bang profile, and, as a window
average of feasible speeds and accelerations, keeps every joint within its limits exactly, at
every instant and not only at the samples. The width is therefore set by the jerk it allows,
not by the sample period (the general law's filters, :func:`~._time_scaling.filter_width`, are wider
because its limits hold only up to how the path's derivatives vary over a window). Everything
is closed form: each jump of the acceleration at ``tau_k`` by ``c_k`` contributes
``c_k g(tau - tau_k)`` with the filtered step's second integral ``g`` (:func:`_ramp_integrals`).
"""

from __future__ import annotations

import numpy as np

from ._samples import MAX_SAMPLES, Samples, too_many_samples

REVERSAL_S = 0.01
"""Width of the line's box filter, s: the least time in which a joint's acceleration swings from
its negative to its positive limit, the line's jerk bound (joint j's jerk is at most
``2 a_j / REVERSAL_S``: 590-940 rad/s^3 for the dual-iiwa14's assumed accelerations). KUKA
publishes no jerk limit for the iiwa; Franka's FCI (libfranka ``rate_limiting.h``) allows a joint
to reach its acceleration limit from zero in 2 ms (e.g. 15 rad/s^2 and 7500 rad/s^3), a reversal
in 4 ms, 2.5 times steeper than this."""


def bang_bang_duration(delta: np.ndarray, vmax: np.ndarray, amax: np.ndarray) -> float:
    """Time-optimal rest-to-rest duration (s) of the straight line ``delta`` (14,) rad under
    velocity limits ``vmax`` (14,) rad/s and acceleration limits ``amax`` (14,) rad/s^2."""
    speed, accel = _path_limits(delta, vmax, amax)
    if speed == np.inf:
        return 0.0
    if speed <= np.sqrt(accel):
        return 1.0 / speed + speed / accel
    return 2.0 / np.sqrt(accel)


def _path_limits(delta: np.ndarray, vmax: np.ndarray, amax: np.ndarray) -> tuple[float, float]:
    """Limits (V, A) on s_dot (1/s) and s_ddot (1/s^2); ``inf`` for a line that does not move."""
    moving = np.abs(delta) > 0.0
    if not moving.any():
        return np.inf, np.inf
    d = np.abs(delta[moving])
    return float((vmax[moving] / d).min()), float((amax[moving] / d).min())


def _ramp_integrals(x: np.ndarray, width: float) -> np.ndarray:
    """A unit step at 0 filtered by a box of ``width`` (s): the ramp, its first and its second
    integral, at times x (...,) s; shape (3, ...).

    With ``u = clip(x, 0, width)`` (the part of x spent on the ramp) and ``y = max(x - width, 0)``
    (the part after it), the ramp is ``u / width``, its integral ``u^2 / (2 width) + y`` and the
    second integral ``u^3 / (6 width) + y (width + y) / 2``: the three pieces (before, on and
    after the ramp) in one expression, with no selection.
    """
    out = np.empty((3, *x.shape))
    ramp, first, second = out
    after = np.maximum(x, width)
    after -= width  # y
    on = np.minimum(np.maximum(x, 0.0), width)  # u
    np.divide(on, width, out=ramp)  # exactly 1 after the ramp
    squared = on * on
    np.multiply(squared, 0.5 / width, out=first)
    first += after
    np.multiply(squared, on, out=second)
    second *= 1.0 / (6.0 * width)
    squared = after + width  # y + width
    squared *= after
    squared *= 0.5
    second += squared
    return out


def line_samples(
    start: np.ndarray,
    goal: np.ndarray,
    velocity_limits: np.ndarray,
    acceleration_limits: np.ndarray,
    period: float,
) -> Samples:
    """Samples every ``period`` s (plus the final instant) of the straight line start -> goal.

    Args:
        start, goal: shape (14,), rad.
        velocity_limits, acceleration_limits: shape (14,), rad/s and rad/s^2 (scaled).
        period: output sample period, s.

    Returns:
        :class:`~._samples.Samples` whose first position is exactly ``start`` and last exactly
        ``goal``; ``path_parameter`` is ``s``; ``breakpoint_times`` are 0 and the duration.
    """
    delta = goal - start
    speed, accel = _path_limits(delta, velocity_limits, acceleration_limits)
    if speed == np.inf:
        zero = np.zeros((1, delta.size))
        return Samples(
            time=np.zeros(1),
            positions=start[None].copy(),
            velocities=zero,
            accelerations=zero.copy(),
            path_parameter=np.zeros(1),
            breakpoint_times=np.zeros(2),
        )
    if speed <= np.sqrt(accel):  # the cruise speed is reached
        ramp_up, cruise = speed / accel, 1.0 / speed - speed / accel
    else:
        ramp_up, cruise = float(np.sqrt(1.0 / accel)), 0.0
    width = REVERSAL_S
    bang = 2.0 * ramp_up + cruise
    total = bang + width
    if not np.isfinite(total) or total / period > MAX_SAMPLES:
        raise too_many_samples(total, period)
    clock = np.arange(0.0, total, period)
    if total - clock[-1] > 1e-12 * max(total, 1.0):
        clock = np.concatenate((clock, (total,)))
    else:
        clock[-1] = total
    jumps = np.array([0.0, ramp_up, ramp_up + cruise, bang])
    scale = np.array([accel, -accel, -accel, accel])
    s_ddot, s_dot, s = _ramp_integrals(clock[:, None] - jumps, width) @ scale
    s = np.minimum(np.maximum(s, 0.0), 1.0)
    s[-1], s_dot[-1], s_ddot[-1] = 1.0, 0.0, 0.0
    positions = start + s[:, None] * delta
    positions[0], positions[-1] = start, goal
    return Samples(
        time=clock,
        positions=positions,
        velocities=s_dot[:, None] * delta,
        accelerations=s_ddot[:, None] * delta,
        path_parameter=s,
        breakpoint_times=np.array([0.0, total]),
    )


__all__ = [
    "REVERSAL_S",
    "bang_bang_duration",
    "line_samples",
]
