"""The answer to an ``<ns>/ik`` query: the closed-form IK solutions of one pose per arm.

Bytes in, bytes out, as :mod:`.handler` answers plans and with the same refusals (encoding,
size, malformed payload, duplicate keys, subnormal numbers, contract version 1), each with a
stable code and the field path. The solutions come from
:func:`twinarm.planner._pose_goals.ik_query`: per arm, within the joint and hand-forearm limits,
least straight-line duration from the reference first, each with its arm angle, its branch and
whether it is clear of the arm itself and the world (the model's safety distance). The query is
cheap and bounded (closed form and one batch of gaps per arm: 7-9 ms of CPU on the shared test
machine), so the service answers it where it takes it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import msgspec
from twinarm.planner import PlanningError
from twinarm.schemas import messages
from twinarm.schemas._codec import (
    codec,
)

from .handler import (
    Outcome,
    RequestKind,
    decode_request,
    error_outcome,
    odd_input,
    pose_numbers,
)

if TYPE_CHECKING:
    from .handler import Handler

IK_REQUEST = RequestKind(
    messages.IkRequest,
    "ik request",
    "empty payload: an ik query carries an IkRequest in JSON or MessagePack",
    "invalid ik request: arrays or maps nest deeper than the decoder's recursion limit",
)
"""What an ik query's payload decodes to, and how its refusals name it."""


def answer_ik(handler: Handler, data: bytes, declared: str | None) -> Outcome:
    """The answer to one ``<ns>/ik`` query of ``data`` in the ``declared`` encoding."""
    decoded = decode_request(data, declared, handler.max_payload, IK_REQUEST)
    if isinstance(decoded, Outcome):
        return decoded
    encoding, request = decoded
    refusal = _refusal(encoding, data, request)
    if refusal is not None:
        return refusal
    from twinarm.planner._pose_goals import ik_query

    try:
        arms = ik_query(handler.model, msgspec.to_builtins(request.poses), request.reference)
    except PlanningError as error:
        return error_outcome(encoding, request.id, error.code, error.message, error.detail)
    reply = messages.IkReply(id=request.id, arms=[_arm(*arm) for arm in arms])
    return Outcome(
        ok=True, payload=codec(encoding).encode(reply), encoding=encoding, request_id=request.id
    )


def _arm(solutions: Any, durations: Any) -> messages.IkArm:
    return messages.IkArm(
        arm=solutions.arm,
        solutions=[
            messages.IkSolution(
                positions=[float(v) for v in solutions.q[k]],
                arm_angle=float(solutions.arm_angle[k]),
                branch=[int(b) for b in solutions.branch[k]],
                clear=bool(solutions.clear[k]),
                duration=float(durations[k]),
            )
            for k in range(len(solutions.q))
        ],
    )


def _refusal(encoding: str, data: bytes, request: messages.IkRequest) -> Outcome | None:
    """``INVALID_INPUT`` for a duplicated key or a subnormal number, else ``None``."""
    numbers = list(pose_numbers(request.poses, "$.poses"))
    numbers += [(f"$.reference[{k}]", v) for k, v in enumerate(request.reference or ())]
    return odd_input(encoding, data, request.id, IK_REQUEST.what, numbers)


__all__ = [
    "IK_REQUEST",
    "answer_ik",
]
