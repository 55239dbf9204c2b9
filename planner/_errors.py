"""Typed planning errors with stable codes.

Every failure of the core is a :class:`PlanningError` carrying a stable upper-case ``code``
(part of the wire contract), a human ``message`` that says what is wrong and where, and a
JSON-compatible ``detail`` mapping for machines.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Any


class Code(StrEnum):
    """The stable codes of planning errors, part of the wire contract: each member is the
    string of its name (``schemas/codes.py`` spells the same words for clients), so it encodes
    and compares as that string."""

    INVALID_INPUT = "INVALID_INPUT"
    """A request field is malformed: wrong length, not finite, an option out of range."""
    INVALID_MODEL = "INVALID_MODEL"
    """The robot model is not two S-R-S 7-DOF arms or has inconsistent limits."""
    OUT_OF_LIMITS = "OUT_OF_LIMITS"
    """A start/goal joint, or the only feasible path, leaves the joint or hand-forearm limits."""
    UNREACHABLE = "UNREACHABLE"
    """A Cartesian target of the strategy cannot be reached by the arm."""
    NO_COLLISION_FREE_PATH = "NO_COLLISION_FREE_PATH"
    """The method found no motion whose bodies keep the safety distance (the least surface
    gap)."""
    IN_COLLISION = "IN_COLLISION"
    """The start or the goal itself has two bodies closer than the safety distance."""
    WORK_LIMIT = "WORK_LIMIT"
    """The request would take more arithmetic work than one request may (too many samples, or
    a verification that cannot decide within its bound): the message names the option that
    drives it."""
    DEADLINE_EXCEEDED = "DEADLINE_EXCEEDED"
    """Planning ran past the request's deadline: the message says how long it ran and in which
    candidate."""
    NO_SOLUTION_WITHIN_LIMITS = "NO_SOLUTION_WITHIN_LIMITS"
    """A pose goal is within reach but no IK solution (any arm angle, any branch) keeps the
    arm's joint and hand-forearm limits: the message names the arm."""
    ALL_SOLUTIONS_IN_COLLISION = "ALL_SOLUTIONS_IN_COLLISION"
    """Every IK solution of a pose goal within limits (of one arm, or every pair of both arms)
    comes closer than the safety distance to some body: the message names the arm and the two
    bodies of the least bad solution."""


INVALID_INPUT = Code.INVALID_INPUT
INVALID_MODEL = Code.INVALID_MODEL
OUT_OF_LIMITS = Code.OUT_OF_LIMITS
UNREACHABLE = Code.UNREACHABLE
NO_COLLISION_FREE_PATH = Code.NO_COLLISION_FREE_PATH
IN_COLLISION = Code.IN_COLLISION
WORK_LIMIT = Code.WORK_LIMIT
DEADLINE_EXCEEDED = Code.DEADLINE_EXCEEDED
NO_SOLUTION_WITHIN_LIMITS = Code.NO_SOLUTION_WITHIN_LIMITS
ALL_SOLUTIONS_IN_COLLISION = Code.ALL_SOLUTIONS_IN_COLLISION

CODES = tuple(Code)
"""Every code, in the contract's order."""


class PlanningError(Exception):
    """A planning failure: ``code`` (one of :data:`CODES`), ``message`` and ``detail``.

    Raised where the failure ends the request; a candidate's expected failures are returned
    as :class:`Refusal` values instead."""

    def __init__(self, code: str, message: str, detail: dict[str, Any] | None = None) -> None:
        if code not in CODES:
            raise ValueError(f"unknown planning error code {code!r}")
        super().__init__(f"{code}: {message}")
        self.code = Code(code)
        self.message = message
        self.detail: dict[str, Any] = dict(detail or {})


@dataclass(frozen=True)
class Refusal:
    """A refusal that its caller expects and may answer with another try (the next push
    distance, candidate or polyline), returned as a value rather than raised."""

    error: PlanningError

    @property
    def code(self) -> Code:
        return self.error.code

    @property
    def message(self) -> str:
        return self.error.message


def invalid_model(message: str, **detail: Any) -> PlanningError:
    """Shorthand for an :data:`INVALID_MODEL` error."""
    return PlanningError(INVALID_MODEL, message, detail)


__all__ = [
    "ALL_SOLUTIONS_IN_COLLISION",
    "CODES",
    "DEADLINE_EXCEEDED",
    "INVALID_INPUT",
    "INVALID_MODEL",
    "IN_COLLISION",
    "NO_COLLISION_FREE_PATH",
    "NO_SOLUTION_WITHIN_LIMITS",
    "OUT_OF_LIMITS",
    "UNREACHABLE",
    "WORK_LIMIT",
    "Code",
    "PlanningError",
    "invalid_model",
]
