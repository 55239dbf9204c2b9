"""The stable error codes of the contract (the ``code`` of an :class:`ErrorReply`).

The planner's codes (the same words as ``twinarm.planner._errors``, repeated here so that a client
needs no planner) and the service's own. A client adds :data:`UNAVAILABLE` for "no reply".
"""

from __future__ import annotations

# --- from the planner -------------------------------------------------------------------------
INVALID_INPUT = "INVALID_INPUT"
"""A request field is malformed: wrong type or length, not finite, out of range, unknown."""
INVALID_MODEL = "INVALID_MODEL"
"""The robot model is not two S-R-S 7-DOF arms or has inconsistent limits."""
OUT_OF_LIMITS = "OUT_OF_LIMITS"
"""A start/goal joint, or the only feasible path, leaves the joint or hand-forearm limits."""
UNREACHABLE = "UNREACHABLE"
"""A Cartesian target of the strategy cannot be reached by the arm."""
NO_COLLISION_FREE_PATH = "NO_COLLISION_FREE_PATH"
"""The method found no motion whose bodies keep the safety distance (the least surface gap)."""
IN_COLLISION = "IN_COLLISION"
"""The start or the goal itself has two bodies closer than the safety distance."""

WORK_LIMIT = "WORK_LIMIT"
"""The request would take more arithmetic work than one request may (too many samples, or a
verification that cannot decide within its bound): the message names the option that drives it."""
DEADLINE_EXCEEDED = "DEADLINE_EXCEEDED"
"""Planning ran past the request's deadline (``options.timeout``): the message says how long it
ran and in which candidate. The service also answers it, unplanned, to a query whose deadline
(its arrival plus ``options.timeout``, or the service's default) passed before a planner took
it: the client has given up on it."""

NO_SOLUTION_WITHIN_LIMITS = "NO_SOLUTION_WITHIN_LIMITS"
"""A pose goal is within reach but no IK solution (any arm angle, any branch) keeps the arm's
joint and hand-forearm limits: the message names the arm."""
ALL_SOLUTIONS_IN_COLLISION = "ALL_SOLUTIONS_IN_COLLISION"
"""Every IK solution of a pose goal within limits (of one arm, or every pair of both arms)
comes closer than the safety distance to some body: the message names the arm and the two
bodies of the least bad solution."""

PLANNER_CODES = (
    INVALID_INPUT,
    INVALID_MODEL,
    OUT_OF_LIMITS,
    UNREACHABLE,
    NO_COLLISION_FREE_PATH,
    IN_COLLISION,
    WORK_LIMIT,
    DEADLINE_EXCEEDED,
    NO_SOLUTION_WITHIN_LIMITS,
    ALL_SOLUTIONS_IN_COLLISION,
)

# --- from the service -------------------------------------------------------------------------
MALFORMED = "MALFORMED"
"""The payload is empty or is not JSON / MessagePack at all."""
UNSUPPORTED_ENCODING = "UNSUPPORTED_ENCODING"
"""The query declared an encoding other than JSON or MessagePack."""
PAYLOAD_TOO_LARGE = "PAYLOAD_TOO_LARGE"
"""The payload is larger than the service's limit."""
REPLY_TOO_LARGE = "REPLY_TOO_LARGE"
"""The plan's reply would be larger than the service's reply limit: the message says how many
samples it needs and which option to change."""
BUSY = "BUSY"
"""Too many queries are waiting for a planner (those being planned not counted); retry later."""
INTERNAL = "INTERNAL"
"""An unexpected failure inside the service (a bug): the message says what."""

SERVICE_CODES = (
    MALFORMED,
    UNSUPPORTED_ENCODING,
    PAYLOAD_TOO_LARGE,
    REPLY_TOO_LARGE,
    BUSY,
    INTERNAL,
)

# --- from the client --------------------------------------------------------------------------
UNAVAILABLE = "UNAVAILABLE"
"""No reply within the timeout: nobody serves the key, or access control denied the query."""

CODES = (*PLANNER_CODES, *SERVICE_CODES, UNAVAILABLE)

__all__ = [
    "BUSY",
    "CODES",
    "DEADLINE_EXCEEDED",
    "INTERNAL",
    "INVALID_INPUT",
    "INVALID_MODEL",
    "IN_COLLISION",
    "MALFORMED",
    "NO_COLLISION_FREE_PATH",
    "OUT_OF_LIMITS",
    "PAYLOAD_TOO_LARGE",
    "PLANNER_CODES",
    "REPLY_TOO_LARGE",
    "SERVICE_CODES",
    "UNAVAILABLE",
    "UNREACHABLE",
    "UNSUPPORTED_ENCODING",
    "WORK_LIMIT",
]
