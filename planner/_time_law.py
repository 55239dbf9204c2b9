"""One time law for both arms: rest to rest on each stage-1 segment, C2 in time, near time-optimal.

The path ``q(t)`` has corners at the intermediate points (the wrists change direction there),
so any finite acceleration needs the motion to stop there: each segment is a rest-to-rest motion
and the segments follow one another. The 14 joints share the path parameter ``t``; on a segment
``[t_a, t_b]``, in four steps, each its own module (toppra's seams: path, constraints and
algorithm, output):

1. Path (:mod:`~._joint_spline`). ``q``, ``q'`` and ``q''`` at knots (central differences; the
   path of every segment is evaluated in one call, it is expensive) define a C2 quintic spline,
   which is all that is used afterwards.
2. Phase plane (:mod:`~._phase_profile`). The time-optimal bang-bang profile on a grid of ``t``,
   under the maximum velocity curve, by a backward and a forward pass.
3. Smoothing (:mod:`~._time_scaling`). That profile gives ``t(tau)`` piecewise quadratic
   (acceleration jumps); two box filters make it C3 at the joints' scale of interest, still on
   the path and at rest at both ends. The filtered speed and acceleration are window averages
   of feasible ones, so the limits hold up to how much the path's derivatives vary over one
   window: the passes plan with :data:`ACCELERATION_BUDGET` of the acceleration limits.
4. Check and scale (:mod:`~._time_scaling`). Where a sample exceeds a limit, the motion is
   slowed there and sampled again.

:func:`parameterise` is the front: it runs the steps and chooses among three ways of slowing.
Everything is closed form apart from the two passes' loops over the grid.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ._joint_spline import JointSpline, PathFunction, path_splines
from ._phase_profile import GRID_INTERVALS, PhasePlane, phase_plane
from ._samples import Samples
from ._time_scaling import (
    Segment,
    capped_where_needed,
    concatenate,
    filter_width,
    sample_ratios,
    scaled_uniformly,
)

__all__ = ["ACCELERATION_BUDGET", "LOCAL_ROUNDS", "VELOCITY_BUDGET", "parameterise"]

ACCELERATION_BUDGET = 0.97
"""Share of the acceleration limits that the phase-plane passes plan with (the smoothing and
the grid use some of the rest; the check and scale step removes whatever remains over)."""
VELOCITY_BUDGET = 0.995
"""Share of the velocity limits that the phase-plane passes plan with."""
LOCAL_ROUNDS = 8
"""Rounds of profiles, the first included, of which all but the first are recomputed with the
speed capped around the samples that exceed a limit (:func:`~._time_scaling.capped_where_needed`),
before the check-and-scale rounds slow whole segments uniformly."""


def parameterise(
    path: PathFunction,
    breakpoints: np.ndarray,
    velocity_limits: np.ndarray,
    acceleration_limits: np.ndarray,
    period: float,
    resolution: int = 1,
    checkpoint: Callable[[], None] | None = None,
) -> Samples:
    """Sample both arms' motion along ``path`` at a fixed period, plus the final sample.

    Three ways, in turn: the first profiles' samples where they respect the limits; else the
    shorter of the profiles slowed locally (:func:`_slowed_locally`) and the first profiles
    slowed uniformly per segment (:func:`~._time_scaling.scaled_uniformly`).

    Args:
        path: q(t), see :data:`~._joint_spline.PathFunction`.
        breakpoints: shape (K,), conditional times 0 = t_0 < ... < t_K-1 = 1 of the corners.
        velocity_limits, acceleration_limits: shape (14,), rad/s and rad/s^2 (scaled).
        period: output sample period, s.
        resolution: multiplies the knots and grid intervals per segment, for a segment whose
            path turns several times (a blended polyline).
        checkpoint: called before each round of profiles; it stops the work by raising (e.g.
            when the request's deadline has passed).
    """
    law = _Law(
        splines=path_splines(path, np.asarray(breakpoints, dtype=float), resolution),
        vmax=np.asarray(velocity_limits, dtype=float),
        amax=np.asarray(acceleration_limits, dtype=float),
        period=period,
        resolution=resolution,
        checkpoint=checkpoint,
    )
    caps = np.full((len(law.splines), GRID_INTERVALS * resolution + 1), np.inf)
    first = law.segments(caps)
    samples, owner = concatenate(first, period)
    needed = sample_ratios(samples, owner, law.vmax, law.amax)
    if _within_limits(needed):
        return samples
    local = _slowed_locally(law, caps, first, samples, owner, needed)
    uniform = scaled_uniformly(first, period, law.vmax, law.amax)
    return uniform if uniform.time[-1] < local.time[-1] else local


@dataclass(frozen=True)
class _Law:
    """What every round of :func:`parameterise` shares: the splines (one per segment), the
    limits ``vmax`` rad/s and ``amax`` rad/s^2 (14,), the period (s), the resolution and the
    checkpoint."""

    splines: list[JointSpline]
    vmax: np.ndarray
    amax: np.ndarray
    period: float
    resolution: int
    checkpoint: Callable[[], None] | None

    @cached_property
    def plane(self) -> PhasePlane:
        """The segments' phase plane within the budgets of the limits: what does not change
        from one round to the next (only the caps do)."""
        return phase_plane(
            self.splines,
            self.vmax * VELOCITY_BUDGET,
            self.amax * ACCELERATION_BUDGET,
            self.period,
            self.resolution,
        )

    @property
    def width(self) -> float:
        """Width (s) of each smoothing filter (:func:`~._time_scaling.filter_width`)."""
        return filter_width(self.period)

    def segments(self, caps: np.ndarray) -> list[Segment]:
        """One round: every segment's profile with x = t_dot^2 at most ``caps``
        (S, grid points), within the budgets of the limits."""
        if self.checkpoint is not None:
            self.checkpoint()
        found = self.plane.profiles(caps)
        return [
            Segment(spline=spline, profile=profile, width=self.width, scale=1.0)
            for spline, profile in zip(self.splines, found, strict=True)
        ]


def _within_limits(needed: np.ndarray) -> bool:
    """Whether samples whose time scales needed are ``needed`` (N,) respect the limits."""
    return bool(needed.max(initial=0.0) <= 1.0)


def _slowed_locally(
    law: _Law,
    caps: np.ndarray,
    segments: list[Segment],
    samples: Samples,
    owner: np.ndarray,
    needed: np.ndarray,
) -> Samples:
    """The samples of profiles recomputed with the speed capped around the samples that need
    it, for up to :data:`LOCAL_ROUNDS` rounds in all; should that not settle, the last round's
    segments slowed uniformly.

    Args:
        law: the rounds' common part.
        caps: the caps of x (S, grid points) of the round that gave ``segments``.
        segments, samples, owner, needed: that round's segments, samples, each sample's
            segment (N,) and the time scale each sample needs (N,).
    """
    for _ in range(1, LOCAL_ROUNDS):
        caps = capped_where_needed(caps, segments, samples, owner, needed, law.period)
        segments = law.segments(caps)
        samples, owner = concatenate(segments, law.period)
        needed = sample_ratios(samples, owner, law.vmax, law.amax)
        if _within_limits(needed):
            return samples
    return scaled_uniformly(segments, law.period, law.vmax, law.amax)
