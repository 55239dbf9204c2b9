"""The plan options: one table of their bounds, and the options' type, which checks them.

:data:`OPTION_BOUNDS` is the one statement of what a request may ask: the planner's
:class:`PlanOptions` validates against it on construction, and the contract's Structs
(``twinarm.schemas._option_bounds``, generated from this table and checked against it by the
tests), the command line's flags, the SDK and the README's request table are derived from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ._errors import INVALID_INPUT, PlanningError

STRATEGIES = ("auto", "direct", "coordinated", "paper", "paper_strategy", "fallback")
"""What ``PlanOptions.strategy`` may ask for:

* ``direct``: both arms on the straight joint-space line, synchronised, time-optimal.
* ``coordinated``: each arm on its own straight joint line, their timing coordinated so that
  one yields to the other (a coordination diagram over the two arms' path parameters).
* ``paper``: the paper's method where the arms meet: wrists on straight lines pushed apart at
  their closest approach (stage 1); elbows and hands follow the arms' own start-to-goal
  redundancy and turn towards the paper's stage 2 and 3 directions only where the arms come
  close.
* ``paper_strategy``: the paper's full strategy: every motion through the strategy's posture
  (elbows farthest apart, hands turned away from the other arm).
* ``fallback``: a sampling-based planner (RRT-Connect with shortcutting) in the 14-D joint
  space, within ``PlanOptions.budget``.
* ``auto``: ``direct``; where it does not verify, the shorter verified of ``coordinated`` and
  ``paper``; where neither does, ``fallback``.
"""
DEFAULT_BUDGET_S = 2.0
"""Default time budget (s) of the fallback."""
MAX_BUDGET_S = 60.0
"""Largest time budget (s) a request may give the fallback."""
MAX_TIMEOUT_S = 600.0
"""Longest time (s) a request may say its caller waits for the reply."""
SCALE_MIN = 1e-3
"""Least velocity or acceleration scale: a thousandth of the limits. Slower motions last hours
(and exceed any reply bound); smaller values, subnormal ones above all, only make the time law's
arithmetic overflow."""
SAMPLE_PERIOD_MIN = 1e-3
"""Least output sample period, s (1 kHz, a joint controller's rate). Shorter periods multiply a
reply's size without describing the motion any better."""
DISTANCE_BOUND = 1e6
"""Largest safety distance (model units) a request may ask; only there to refuse the absurd."""


@dataclass(frozen=True)
class Bound:
    """The interval a number option must lie in, and what the option is.

    Attributes:
        low, high: the ends.
        low_open: whether ``low`` itself is outside (``high`` is always inside).
        unit: the unit, or "" for a fraction.
        meaning: what the option sets, as the documentation says it.
        default: what an absent option means.
    """

    low: float
    high: float
    low_open: bool
    unit: str
    meaning: str
    default: str

    def contains(self, value: object) -> bool:
        """Whether ``value`` is a finite number (int or float) in the interval."""
        if not isinstance(value, int | float) or not math.isfinite(value):
            return False
        above = value > self.low if self.low_open else value >= self.low
        return above and value <= self.high

    def describe(self) -> str:
        """What the option sets, its unit and default, as the documentation writes it."""
        unit = f"{self.unit}; " if self.unit else ""
        return f"{self.meaning} ({unit}default: {self.default})"

    def interval(self) -> str:
        """The interval as the documentation writes it, e.g. ``[0.001, 1]`` or ``(0, 60]``."""
        return f"{'(' if self.low_open else '['}{_number(self.low)}, {_number(self.high)}]"


def _number(value: float) -> str:
    """A bound as the documentation writes it: ``0.001``, ``60``, ``1 000 000``."""
    return f"{value:g}" if abs(value) < 1e5 else f"{value:,.0f}".replace(",", " ")


OPTION_BOUNDS: dict[str, Bound] = {
    "safety_distance": Bound(
        0.0,
        DISTANCE_BOUND,
        False,
        "model units",
        "least surface gap between any two checked bodies",
        "the model's",
    ),
    "velocity_scale": Bound(
        SCALE_MIN, 1.0, False, "", "fraction of every joint velocity limit", "1"
    ),
    "acceleration_scale": Bound(
        SCALE_MIN, 1.0, False, "", "fraction of every joint acceleration limit", "1"
    ),
    "sample_period": Bound(SAMPLE_PERIOD_MIN, 1.0, False, "s", "output sample period", "0.01"),
    "budget": Bound(
        0.0, MAX_BUDGET_S, True, "s", "wall-clock budget of the fallback's search", "2"
    ),
    "timeout": Bound(
        0.0,
        MAX_TIMEOUT_S,
        True,
        "s",
        "how long the caller waits for the reply, after which planning stops with "
        "DEADLINE_EXCEEDED",
        "none, only the request's own work bounds",
    ),
}
"""Every number option of a plan request by name, with its bounds."""
OPTIONAL = frozenset({"safety_distance", "timeout"})
"""The number options that may be absent (``None``) in a :class:`PlanOptions`."""


@dataclass(frozen=True)
class PlanOptions:
    """Request options, checked on construction against :data:`OPTION_BOUNDS` and
    :data:`STRATEGIES` (a bad one raises ``INVALID_INPUT`` naming the field).

    Attributes:
        safety_distance: model units; ``None`` uses the model's.
        velocity_scale, acceleration_scale: fractions of the joint limits.
        sample_period: s.
        strategy: which candidates to try, one of :data:`STRATEGIES`.
        budget: s, of the fallback's search.
        timeout: s; ``None``: no limit but the request's own work bounds.
    """

    safety_distance: float | None = None
    velocity_scale: float = 1.0
    acceleration_scale: float = 1.0
    sample_period: float = 0.01
    strategy: str = "auto"
    budget: float = DEFAULT_BUDGET_S
    timeout: float | None = None

    def __post_init__(self) -> None:
        for name, bound in OPTION_BOUNDS.items():
            value = getattr(self, name)
            if (value is not None or name not in OPTIONAL) and not bound.contains(value):
                raise _out_of_bounds(name, bound, value)
        if self.strategy not in STRATEGIES:
            raise PlanningError(
                INVALID_INPUT,
                f"options.strategy must be one of {', '.join(STRATEGIES)}, got {self.strategy!r}",
                {"field": "options.strategy", "allowed": list(STRATEGIES)},
            )


def _out_of_bounds(name: str, bound: Bound, value: Any) -> PlanningError:
    """The ``INVALID_INPUT`` error of option ``name`` given ``value`` outside ``bound``."""
    unit = f" {bound.unit}" if bound.unit else ""
    return PlanningError(
        INVALID_INPUT,
        f"options.{name} must be in {bound.interval()}{unit}, got {value!r}",
        {"field": f"options.{name}"},
    )


__all__ = [
    "DEFAULT_BUDGET_S",
    "DISTANCE_BOUND",
    "MAX_BUDGET_S",
    "MAX_TIMEOUT_S",
    "OPTIONAL",
    "OPTION_BOUNDS",
    "SAMPLE_PERIOD_MIN",
    "SCALE_MIN",
    "STRATEGIES",
    "Bound",
    "PlanOptions",
]
