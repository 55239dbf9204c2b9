"""A sampled motion, the output of every time law, and the bound on its number of samples."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ._errors import WORK_LIMIT, PlanningError

MAX_SAMPLES = 40_000
"""Most output samples of one plan (33 s at 10 ms would be 3300; 400 s at 10 ms or 40 s at
1 ms is this many): beyond it the plan is refused as ``WORK_LIMIT`` rather than sampled, which
bounds a plan's memory and time, and its reply's size (the figures, measured:
docs/benchmarks.md, "Bounded work per request")."""


@dataclass(frozen=True)
class Samples:
    """Sampled motion: times (N,) s, positions/velocities/accelerations (N, 14), t (N,), and the
    instants (K,) s at which the motion passes (at rest) each breakpoint.

    A value: its arrays are made read-only; a motion that must differ is a new one
    (``dataclasses.replace`` with fresh arrays).
    """

    time: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    path_parameter: np.ndarray
    breakpoint_times: np.ndarray

    def __post_init__(self) -> None:
        for field in fields(self):
            getattr(self, field.name).flags.writeable = False

    def pinned(self, start: np.ndarray, goal: np.ndarray) -> Samples:
        """These samples with their first and last positions exactly ``start`` and ``goal``
        (14,) rad."""
        positions = self.positions.copy()
        positions[0], positions[-1] = start, goal
        return Samples(
            self.time,
            positions,
            self.velocities,
            self.accelerations,
            self.path_parameter,
            self.breakpoint_times,
        )


def too_many_samples(total: float, period: float, cause: str = "") -> PlanningError:
    """The ``WORK_LIMIT`` refusal of a motion of ``total`` s that needs more than
    :data:`MAX_SAMPLES` samples at ``period`` s; ``cause`` (ending in ``", or "``) comes first
    in the parenthesis that says why."""
    return PlanningError(
        WORK_LIMIT,
        f"the motion would take {total:.6g} s at these limits: more than {MAX_SAMPLES} "
        f"samples at {period:g} s ({cause}options.velocity_scale, options.acceleration_scale "
        f"or options.sample_period is too small)",
        {
            "duration": float(total),
            "sample_period": period,
            "max_samples": MAX_SAMPLES,
            "fields": [
                "options.velocity_scale",
                "options.acceleration_scale",
                "options.sample_period",
            ],
        },
    )


__all__ = [
    "MAX_SAMPLES",
    "Samples",
    "too_many_samples",
]
