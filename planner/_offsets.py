"""What the repairs change on a path: per arm, offsets of the elbow's arm angle and the hand's
azimuth over a span of the path, and joint-limit corrections on a grid of ``t`` (values; see
:mod:`~._path`, :mod:`~._limit_repair` and :mod:`~._clearance_repair`)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal, TypeVar

import numpy as np

from ._geometry import smoothstep

CORRECTION_GRID = np.linspace(0.0, 1.0, 257)
"""Times t at which a joint-limit correction of the arm angle is stored (linear in between)."""
CORRECTION_GRID.flags.writeable = False
OffsetKind = Literal["arm_angle", "hand"]
"""Which turn an offset of :class:`Offsets` makes: the elbow's arm angle or the hand's azimuth
about the forearm."""
Span = tuple[float, float, float]
"""Where a weight applies on the path: (lo, hi, ramp) in t, 1 on [lo, hi], fading (C2) over
``ramp`` on each side; ramp 0 is no weight anywhere."""
NO_SPAN: Span = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class LimitCorrection:
    """One arm's joint-limit correction, at the :data:`CORRECTION_GRID` times.

    Attributes:
        elbow: the elbow's turn about the shoulder-wrist axis, shape (grid,), rad.
        hand: then the hand's turn about the forearm, which turns joint 5 by as much and no
            other joint, shape (grid,), rad; None: no turn.
        carried: whether the hand turns with the elbow, rigid in the forearm's frame (joints
            4 to 7 unchanged), or stays where the rest of the path puts it (the wrist joints
            take up the elbow's turn).
    """

    elbow: np.ndarray
    hand: np.ndarray | None = None
    carried: bool = False


@dataclass(frozen=True)
class Offsets:
    """What the repairs and the least-intervention turn change on a path.

    Attributes:
        arm_angle: per arm, the elbow's arm-angle offset, rad.
        hand: per arm, the hand's azimuth offset about the forearm, rad.
        spans: per arm, where its offsets apply.
        strategy: where the least-intervention path turns towards the strategy.
        limits: per arm, its joint-limit correction or None
            (see :func:`~._limit_repair.respect_limits`).
    """

    arm_angle: tuple[float, float] = (0.0, 0.0)
    hand: tuple[float, float] = (0.0, 0.0)
    spans: tuple[Span, Span] = (NO_SPAN, NO_SPAN)
    strategy: Span = NO_SPAN
    limits: tuple[LimitCorrection | None, LimitCorrection | None] = (None, None)

    def offset(self, kind: OffsetKind, arm: int, value: float, span: Span) -> Offsets:
        """These offsets with arm ``arm``'s ``kind`` set to ``value`` over ``span``."""
        spans = _with_item(self.spans, arm, span)
        if kind == "hand":
            return replace(self, hand=_with_item(self.hand, arm, value), spans=spans)
        return replace(self, arm_angle=_with_item(self.arm_angle, arm, value), spans=spans)

    def limited(self, arm: int, correction: LimitCorrection) -> Offsets:
        """These offsets with arm ``arm``'s joint-limit correction set to ``correction``."""
        return replace(self, limits=_with_item(self.limits, arm, correction))


T = TypeVar("T")


def _with_item(pair: tuple[T, T], index: int, value: T) -> tuple[T, T]:
    """``pair`` with item ``index`` (0 or 1) replaced by ``value``."""
    return (value, pair[1]) if index == 0 else (pair[0], value)


@dataclass(frozen=True)
class Turns:
    """The offsets' turns at each sample, per arm (each (N,) rad): the elbow's arm-angle turn
    and the hand's azimuth turn about the forearm."""

    arm_angle: tuple[np.ndarray, np.ndarray]
    hand: tuple[np.ndarray, np.ndarray]

    @staticmethod
    def of(offsets: Offsets, t: np.ndarray) -> Turns:
        """Each arm's offsets at times t (N,), weighted by :func:`bump` over its span."""
        weights = [bump(t, span) for span in offsets.spans]
        return Turns(
            (weights[0] * offsets.arm_angle[0], weights[1] * offsets.arm_angle[1]),
            (weights[0] * offsets.hand[0], weights[1] * offsets.hand[1]),
        )

    def with_turn(self, kind: OffsetKind, arm: int, turn: np.ndarray) -> Turns:
        """These turns with arm ``arm``'s ``kind`` turn (N,) rad replaced by ``turn``."""
        if kind == "hand":
            return replace(self, hand=_with_item(self.hand, arm, turn))
        return replace(self, arm_angle=_with_item(self.arm_angle, arm, turn))


def bump(t: np.ndarray, span: Span) -> np.ndarray:
    """Weight (N,) at t of a span (lo, hi, ramp): 1 on [lo, hi], fading (C2) over ``ramp`` on
    each side; 0 everywhere for ramp 0."""
    lo, hi, ramp = span
    if ramp <= 0.0:
        return np.zeros_like(t)
    return smoothstep((t - (lo - ramp)) / ramp) * smoothstep(((hi + ramp) - t) / ramp)


NO_OFFSETS = Offsets()
"""A path's offsets before any repair (immutable, so shared)."""

__all__ = [
    "CORRECTION_GRID",
    "NO_OFFSETS",
    "NO_SPAN",
    "LimitCorrection",
    "OffsetKind",
    "Offsets",
    "Span",
    "T",
    "Turns",
    "bump",
]
