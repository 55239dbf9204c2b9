"""Bytes in, bytes out: the service's answer to one query, pure apart from calling the planner.

:class:`Handler` decodes a payload, calls the planner, and encodes the reply or the error in the
request's encoding. It never raises: every failure becomes an :class:`Outcome` with a stable
code (``twinarm.schemas.codes``) and a message that names the field. The Zenoh server and the
local replay both use it, so a replayed request goes through exactly the code that served it.

Beyond what the Structs check, a request is refused when a map holds a key twice (decoders keep
the last one), when it nests deeper than the decoder's recursion limit, or when a number is
subnormal; a plan whose reply would exceed ``max_reply`` bytes is refused before it is encoded.
Messages have their control characters escaped (``twinarm.schemas._text``).

Two ways to answer a plan query (``twinarm.service._workers`` runs them in different lanes):

* :meth:`Handler.plan`: the full answer.
* :meth:`Handler.express`: an answer only where it is cheap and is exactly the full one: a
  refused request (nothing to plan), or the ``direct`` candidate of an ``auto`` or ``direct``
  request when it settles the query: ``auto`` returns ``direct`` where it verifies, and stops
  at a refusal that no other candidate could mend (a code outside the planner's
  ``RETRIED_CODES``), so the reply bytes are those of :meth:`Handler.plan` (``report.timing``
  apart). Anything else is ``None``: the query is to be planned in full.

A query carries its arrival time (``time.monotonic()`` of the service process; the clock is
the machine's, the same in every process). A query whose deadline (arrival plus
``options.timeout`` when the request gives one, else ``deadline_s``) has passed when a
planner takes it is not planned: it is answered ``DEADLINE_EXCEEDED``.
"""

from __future__ import annotations

import contextlib
import logging
import math
import re
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, replace
from typing import Any

import msgspec
from twinarm.planner import PlanningError, RobotModel
from twinarm.planner._candidates import RETRIED_CODES
from twinarm.planner._result import Plan, PlanOptions
from twinarm.schemas import codes, messages
from twinarm.schemas._codec import (
    JSON,
    MSGPACK,
    UnsupportedEncodingError,
    codec,
    duplicate_key,
    resolve_encoding,
)
from twinarm.schemas._text import printable

from ._convert import plan_options, plan_reply, request_world
from .config import DEFAULT_DEADLINE_S, DEFAULT_MAX_PAYLOAD, DEFAULT_MAX_REPLY_MB, MIB

LOG = logging.getLogger("twinarm.service")


PlanFunction = Callable[..., Plan]
"""``planner(model, start, goal, options, *, deadline, obstacles=..., held=...) -> Plan``, as
:func:`twinarm.planner.plan`: the deadline an absolute ``time.monotonic()`` value, s;
``obstacles`` a list of shape documents, ``held`` two lists of them, ``goal_poses`` two pose
documents with the goal ``None`` (these keywords are passed only when the request gives
them)."""
_PATH = re.compile(r" - at `(\$[^`]*)`$")

SMALLEST_NORMAL = sys.float_info.min
"""Least positive normal float64 (2.2e-308): a nonzero number closer to 0 is subnormal."""
REPLY_SAMPLE_BYTES = {MSGPACK: 390, JSON: 1081}
"""Most bytes one trajectory sample adds to a plan reply: 43 float64 (time, then 14 positions,
velocities and accelerations) of 9 bytes and 3 row headers in MessagePack; 43 numbers of at
most 24 characters and a comma, and the brackets of 3 rows, in JSON."""
REPLY_OVERHEAD_BYTES = 64 * 1024
"""Allowance, bytes, for the rest of a plan reply (joint names, report, waypoints)."""
MIN_PLAN_SAMPLES = 2
"""Samples of the shortest motion (start and goal): a reply limit that holds fewer cannot be
mended by a longer sample period."""
WARM_STEP_RAD = 0.1
"""How far (rad) the first joint moves in the plan :meth:`Handler.warm` makes."""
EXPRESS_STRATEGIES = ("auto", "direct")
"""The strategies whose first candidate is ``direct`` (:meth:`Handler.express`)."""


@dataclass(frozen=True)
class Outcome:
    """The answer to one query.

    Attributes:
        ok: True for a reply, False for an error reply.
        payload: the encoded reply or :class:`~twinarm.schemas.messages.ErrorReply`.
        encoding: MIME type of ``payload`` (the request's encoding).
        request_id: the request's id when it could be read.
        code: the error code, ``None`` for a reply.
    """

    ok: bool
    payload: bytes
    encoding: str
    request_id: str | None = None
    code: str | None = None


class Handler:
    """Answers plan and model queries for one robot model.

    Args:
        model: the robot model served.
        max_payload: largest request payload accepted, bytes.
        max_reply: largest plan reply, bytes (bounded before encoding, see
            :data:`REPLY_SAMPLE_BYTES`).
        planner: the planning function; ``None`` uses ``twinarm.planner.plan``.
        deadline_s: how long (s) after its arrival a query without ``options.timeout`` may
            still be planned.
    """

    def __init__(
        self,
        model: RobotModel,
        *,
        max_payload: int = DEFAULT_MAX_PAYLOAD,
        max_reply: int = int(DEFAULT_MAX_REPLY_MB * MIB),
        planner: PlanFunction | None = None,
        deadline_s: float = DEFAULT_DEADLINE_S,
    ) -> None:
        self.model = model
        self.max_payload = max_payload
        self.max_reply = max_reply
        self.deadline_s = deadline_s
        self._planner = planner
        document = msgspec.convert(model.to_document(), messages.ModelDocument)
        self._model_payloads = {enc: codec(enc).encode(document) for enc in (JSON, MSGPACK)}

    # --- plan ---------------------------------------------------------------------------------

    def plan(
        self, payload: bytes | None, declared: str | None, arrival: float | None = None
    ) -> Outcome:
        """Answer a ``<ns>/plan`` query carrying ``payload`` in the ``declared`` encoding that
        arrived at ``arrival`` (``time.monotonic()``, s; ``None``: now)."""
        outcome = self._guarded(payload, declared, arrival)
        assert outcome is not None
        return outcome

    def express(
        self,
        payload: bytes | None,
        declared: str | None,
        arrival: float | None = None,
        bound_s: float = math.inf,
    ) -> Outcome | None:
        """The answer of :meth:`plan` where it is cheap (see the module's docstring), else
        ``None``: the query is to be planned in full. The ``direct`` attempt stops ``bound_s``
        s after it began (the query is then to be planned in full)."""
        return self._guarded(payload, declared, arrival, bound_s)

    def _guarded(
        self,
        payload: bytes | None,
        declared: str | None,
        arrival: float | None,
        bound_s: float | None = None,
    ) -> Outcome | None:
        try:
            return self._plan(
                payload or b"", declared, time.monotonic() if arrival is None else arrival, bound_s
            )
        except Exception as error:  # a bug: report it, keep serving
            LOG.exception("internal error on a plan query")
            return internal_outcome(error)

    def _plan(
        self, data: bytes, declared: str | None, arrival: float, bound_s: float | None
    ) -> Outcome | None:
        """The answer; with ``bound_s`` (express, see :meth:`express`) or ``None``."""
        decoded = decode_request(data, declared, self.max_payload, PLAN_REQUEST)
        if isinstance(decoded, Outcome):
            return decoded
        encoding, request = decoded
        refusal = _refusal(encoding, data, request) or self._expired(encoding, request, arrival)
        if refusal is not None:
            return refusal
        options = plan_options(request.options)
        deadline = arrival + self._timeout(request)
        if bound_s is None:
            return self._answer(encoding, request, options, deadline)
        if options.strategy not in EXPRESS_STRATEGIES or request.goal_poses:
            return None  # pose goals: planned in full (each goal pair with every candidate)
        bound = time.monotonic() + bound_s
        outcome = self._answer(
            encoding, request, replace(options, strategy="direct"), min(deadline, bound)
        )
        if options.strategy == "auto" and outcome.code in RETRIED_CODES:
            return None  # auto goes on with the other candidates
        if outcome.code == codes.DEADLINE_EXCEEDED and bound < deadline:
            return None  # stopped by the express bound, not by the query's deadline
        return outcome

    def _timeout(self, request: messages.PlanRequest) -> float:
        """How long after its arrival (s) the query may be answered: ``options.timeout``, else
        :attr:`deadline_s`."""
        given = request.options.timeout if request.options is not None else None
        return self.deadline_s if given is None else float(given)

    def _expired(
        self, encoding: str, request: messages.PlanRequest, arrival: float
    ) -> Outcome | None:
        """A ``DEADLINE_EXCEEDED`` error if the query's deadline has passed, else ``None``."""
        given = request.options.timeout if request.options is not None else None
        timeout = self._timeout(request)
        waited = time.monotonic() - arrival
        if waited < timeout:
            return None
        bound = (
            f"its options.timeout of {timeout:g} s"
            if given is not None
            else f"the service's deadline of {timeout:g} s for a request without options.timeout"
        )
        return error_outcome(
            encoding,
            request.id,
            codes.DEADLINE_EXCEEDED,
            f"not planned: the query waited {waited:.3g} s for a planner, past {bound}",
            {"path": "$.options.timeout", "timeout": timeout, "waited": waited},
        )

    def _answer(
        self,
        encoding: str,
        request: messages.PlanRequest,
        options: PlanOptions,
        deadline: float,
    ) -> Outcome:
        """Plan ``request`` with ``options`` until ``deadline`` (``time.monotonic()``, s)."""
        try:
            plan = self.planner()(
                self.model,
                request.start,
                request.goal or None,  # absent (UNSET) with goal_poses
                options,
                deadline=deadline,
                **request_world(request),
            )
            too_large = self._reply_too_large(encoding, request, plan, options)
            if too_large is not None:
                return too_large
            reply = codec(encoding).encode(plan_reply(plan, request.id, encoding))
        except PlanningError as error:
            return error_outcome(encoding, request.id, error.code, error.message, error.detail)
        except Exception as error:  # a bug: report it, keep serving
            LOG.exception("internal error on request %r", request.id)
            return internal_outcome(error, encoding, request.id)
        return Outcome(ok=True, payload=reply, encoding=encoding, request_id=request.id)

    def _reply_too_large(
        self, encoding: str, request: messages.PlanRequest, plan: Plan, options: PlanOptions
    ) -> Outcome | None:
        """A ``REPLY_TOO_LARGE`` error if the plan's reply could exceed :attr:`max_reply`."""
        samples = len(plan.trajectory.time_from_start)
        size = reply_bytes(samples, encoding)
        if size <= self.max_reply:
            return None
        allowed = max_reply_samples(self.max_reply, encoding)
        duration = float(plan.report.duration)
        period = float(options.sample_period)
        needed = _round_up(duration / (allowed - 1)) if allowed >= MIN_PLAN_SAMPLES else math.inf
        fixes = []
        if needed <= 1.0:
            fixes.append(f"set options.sample_period to at least {needed:g} s")
        elif allowed >= MIN_PLAN_SAMPLES:
            fixes.append("no sample period of the contract (<= 1 s) is long enough")
        if encoding == JSON and max_reply_samples(self.max_reply, MSGPACK) > allowed:
            fixes.append(
                f"send MessagePack (up to {max_reply_samples(self.max_reply, MSGPACK)} samples)"
            )
        if allowed < MIN_PLAN_SAMPLES:
            fixes.append("ask the operator to raise the service's --max-reply-mb")
        elif options.velocity_scale < 1.0 or options.acceleration_scale < 1.0:
            fixes.append("raise options.velocity_scale or options.acceleration_scale")
        message = (
            f"the motion needs {samples} samples ({duration:.6g} s at sample_period "
            f"{period:g} s), a reply of up to {size / MIB:.1f} MiB in "
            f"{_label(encoding)}: over the service's reply limit of "
            f"{self.max_reply / MIB:g} MiB ({allowed} samples); " + ", or ".join(fixes)
        )
        return error_outcome(
            encoding,
            request.id,
            codes.REPLY_TOO_LARGE,
            message,
            {
                "path": "$.options.sample_period",
                "samples": samples,
                "max_samples": allowed,
                "reply_bytes": size,
                "max_reply_bytes": self.max_reply,
                "duration": duration,
                "sample_period": period,
                "min_sample_period": needed if math.isfinite(needed) else None,
            },
        )

    def planner(self) -> PlanFunction:
        """The planning function (imported on first use)."""
        if self._planner is None:
            from twinarm.planner import plan

            self._planner = plan
        return self._planner

    def warm(self) -> float:
        """Make this process ready to plan: import the planner, compile or load its kernels
        (:func:`twinarm.planner.kernels.load`) and plan one short ``direct`` motion of the model
        (from the middle of its joint ranges; a refusal warms as much), so that the first query
        costs what later ones do (its scene, caches and first calls are made now). Returns the
        seconds it took. Only a process that plans calls it: the Zenoh front never loads the
        compiler."""
        began = time.perf_counter()
        self.planner()
        from twinarm.planner import PlanOptions, kernels, plan

        kernels.load()
        start = self.model.position_limits.mean(axis=1)
        goal = start.copy()
        goal[0] += WARM_STEP_RAD
        with contextlib.suppress(PlanningError):
            plan(self.model, start, goal, PlanOptions(strategy="direct"))
        return time.perf_counter() - began

    # --- inverse kinematics -------------------------------------------------------------------

    def ik(self, payload: bytes | None, declared: str | None) -> Outcome:
        """Answer a ``<ns>/ik`` query (``twinarm.service._ik_query``); never raises."""
        from ._ik_query import answer_ik

        try:
            return answer_ik(self, payload or b"", declared)
        except Exception as error:  # a bug: report it, keep serving
            LOG.exception("internal error on an ik query")
            return internal_outcome(error)

    # --- model --------------------------------------------------------------------------------

    def model_document(self, declared: str | None) -> Outcome:
        """Answer a ``<ns>/model`` query: the model document, JSON unless MessagePack is asked."""
        try:
            encoding = resolve_encoding(declared, b"")
        except UnsupportedEncodingError as error:
            return error_outcome(
                JSON, None, codes.UNSUPPORTED_ENCODING, str(error), {"encoding": error.declared}
            )
        return Outcome(ok=True, payload=self._model_payloads[encoding], encoding=encoding)


@dataclass(frozen=True)
class RequestKind:
    """What the payload of a kind of query decodes to, and how its refusals name it.

    Attributes:
        struct: the request's msgspec Struct.
        what: its name in messages (``plan request``).
        empty: the ``MALFORMED`` message of an empty payload.
        too_deep: the ``INVALID_INPUT`` message of a payload nested past the decoder's limit.
    """

    struct: type[Any]
    what: str
    empty: str
    too_deep: str


PLAN_REQUEST = RequestKind(
    messages.PlanRequest,
    "plan request",
    "empty payload: a plan query carries a PlanRequest in JSON or MessagePack",
    "invalid plan request: arrays or maps nest deeper than the decoder's recursion limit (a "
    "plan request nests 4 levels)",
)


def decode_request(
    data: bytes, declared: str | None, max_payload: int, kind: RequestKind
) -> tuple[str, Any] | Outcome:
    """``(encoding, request)`` of a query's payload ``data`` (``declared`` its encoding, at most
    ``max_payload`` bytes), or the error answer that refuses it: an unsupported encoding, an
    empty, too large, undecodable or invalid payload, or a request of contract version 1."""
    try:
        encoding = resolve_encoding(declared, data)
    except UnsupportedEncodingError as error:
        return error_outcome(
            JSON, None, codes.UNSUPPORTED_ENCODING, str(error), {"encoding": error.declared}
        )
    if not data:
        return error_outcome(encoding, None, codes.MALFORMED, kind.empty, {})
    if len(data) > max_payload:
        return error_outcome(
            encoding,
            None,
            codes.PAYLOAD_TOO_LARGE,
            f"payload of {len(data)} bytes exceeds the limit of {max_payload} bytes",
            {"size": len(data), "limit": max_payload},
        )
    try:
        request = codec(encoding).decode(data, kind.struct)
    except msgspec.ValidationError as error:
        return _invalid_request(encoding, data, error, kind.what)
    except msgspec.DecodeError as error:
        return error_outcome(
            encoding, None, codes.MALFORMED, f"payload is not valid {_label(encoding)}: {error}", {}
        )
    except RecursionError:
        return error_outcome(encoding, None, codes.INVALID_INPUT, kind.too_deep, {"path": "$"})
    if request.schema_version == 1:
        return error_outcome(
            encoding,
            request.id,
            codes.INVALID_INPUT,
            messages.VERSION_1_REFUSAL,
            {"path": "$.schema_version", "field": "schema_version"},
        )
    return encoding, request


def reply_bytes(samples: int, encoding: str) -> int:
    """Most bytes a plan reply of ``samples`` samples takes in ``encoding``."""
    return samples * REPLY_SAMPLE_BYTES[encoding] + REPLY_OVERHEAD_BYTES


def max_reply_samples(max_reply: int, encoding: str) -> int:
    """Most samples whose reply fits in ``max_reply`` bytes in ``encoding``."""
    return max((max_reply - REPLY_OVERHEAD_BYTES) // REPLY_SAMPLE_BYTES[encoding], 0)


def smallest_reply_limit() -> int:
    """The least reply limit, bytes, that holds a plan of :data:`MIN_PLAN_SAMPLES` samples in
    either encoding (a service refuses a smaller one at start-up)."""
    return max(reply_bytes(MIN_PLAN_SAMPLES, encoding) for encoding in REPLY_SAMPLE_BYTES)


def _round_up(value: float, digits: int = 2) -> float:
    """``value`` rounded up to ``digits`` significant digits (0 and less: ``value``)."""
    if not value > 0:
        return value
    scale = 10.0 ** (math.floor(math.log10(value)) - digits + 1)
    return math.ceil(value / scale * (1 - 1e-12)) * scale


def _label(encoding: str) -> str:
    return "JSON" if encoding == JSON else "MessagePack"


def _refusal(encoding: str, data: bytes, request: messages.PlanRequest) -> Outcome | None:
    """An ``INVALID_INPUT`` error for a decoded plan request with a duplicated key or a
    subnormal number, else ``None``."""
    return odd_input(encoding, data, request.id, PLAN_REQUEST.what, _numbers(request))


def odd_input(
    encoding: str,
    data: bytes,
    request_id: str | None,
    what: str,
    numbers: Iterable[tuple[str, float]],
) -> Outcome | None:
    """An ``INVALID_INPUT`` error for a decoded request (``what``, e.g. ``plan request``) whose
    payload ``data`` gives a key twice or whose ``numbers`` (path, value) hold a subnormal one,
    else ``None``: msgspec accepts both, the contract does not."""
    duplicate = duplicate_key(data, encoding)
    if duplicate is not None:
        path, key = duplicate
        return error_outcome(
            encoding,
            request_id,
            codes.INVALID_INPUT,
            f"invalid {what}: key `{key}` given twice - at `{path}`",
            {"path": path, "key": key},
        )
    for path, value in numbers:
        if 0.0 < abs(value) < SMALLEST_NORMAL:
            return error_outcome(
                encoding,
                request_id,
                codes.INVALID_INPUT,
                f"invalid {what}: {value!r} is subnormal (nonzero and "
                f"smaller than {SMALLEST_NORMAL!r} in magnitude): send 0 or a "
                f"normal number - at `{path}`",
                {"path": path},
            )
    return None


def _numbers(request: messages.PlanRequest) -> Iterator[tuple[str, float]]:
    """Every float of a request with its path (``$.goal[13]``, ``$.options.sample_period``);
    options of other types (text, integers) are left out."""
    for name in ("start", "goal"):
        for index, value in enumerate(getattr(request, name) or ()):
            yield f"$.{name}[{index}]", value
    yield from pose_numbers(request.goal_poses or (), "$.goal_poses")
    if request.options is not None:
        for name in request.options.__struct_fields__:
            value = getattr(request.options, name)
            if isinstance(value, float):
                yield f"$.options.{name}", value
    lists: list[tuple[str, list[Any]]] = [("$.obstacles", request.obstacles)]
    lists += [(f"$.held[{m}]", shapes) for m, shapes in enumerate(request.held or [])]
    for where, shapes in lists:
        for index, shape in enumerate(shapes):
            for name in shape.__struct_fields__:
                value = getattr(shape, name)
                path = f"{where}[{index}].{name}"
                if isinstance(value, float):
                    yield path, value
                elif isinstance(value, list):
                    for k, element in enumerate(value):
                        yield f"{path}[{k}]", element


def pose_numbers(poses: Any, where: str) -> Iterator[tuple[str, float]]:
    """Every float of a list of pose goals with its path (``$.goal_poses[1].orientation[3]``)."""
    for index, pose in enumerate(poses):
        for name in ("position", "orientation"):
            for k, value in enumerate(getattr(pose, name)):
                yield f"{where}[{index}].{name}[{k}]", value
        if pose.arm_angle is not None:
            yield f"{where}[{index}].arm_angle", pose.arm_angle


def _invalid_request(
    encoding: str, data: bytes, error: msgspec.ValidationError, what: str = "plan request"
) -> Outcome:
    text = str(error)
    match = _PATH.search(text)
    detail = {"path": match.group(1)} if match else {"path": "$"}
    return error_outcome(
        encoding,
        _peek_id(encoding, data),
        codes.INVALID_INPUT,
        f"invalid {what}: {text}",
        detail,
    )


def _peek_id(encoding: str, data: bytes) -> str | None:
    """The request's id from an otherwise invalid request, if it is a short string."""
    try:
        value = codec(encoding).decode_untyped(data)
    except (msgspec.DecodeError, ValueError, RecursionError):
        return None
    if isinstance(value, dict):
        found = value.get("id")
        if isinstance(found, str) and len(found) <= messages.TEXT_LIMIT:
            return found
    return None


def error_outcome(
    encoding: str, request_id: str | None, code: str, message: str, detail: dict[str, Any]
) -> Outcome:
    """An error :class:`Outcome` with its :class:`ErrorReply` encoded in ``encoding``; the
    message's control characters are escaped and its length bounded (``printable``)."""
    reply = messages.ErrorReply(
        id=request_id, code=code, message=printable(message), detail=dict(detail)
    )
    try:
        payload = codec(encoding).encode(reply)
    except (TypeError, ValueError, OverflowError):  # a detail value that cannot be encoded
        reply = messages.ErrorReply(
            id=request_id,
            code=code,
            message=printable(message),
            detail={"unencodable_detail": repr(detail)},
        )
        payload = codec(encoding).encode(reply)
    return Outcome(ok=False, payload=payload, encoding=encoding, request_id=request_id, code=code)


def internal_outcome(
    error: BaseException, encoding: str = JSON, request_id: str | None = None
) -> Outcome:
    """The ``INTERNAL`` error answer for a failure that is not the query's fault (a bug, a
    planner process that died), naming the exception."""
    return error_outcome(
        encoding, request_id, codes.INTERNAL, f"internal error: {type(error).__name__}: {error}", {}
    )


__all__ = [
    "EXPRESS_STRATEGIES",
    "MIN_PLAN_SAMPLES",
    "PLAN_REQUEST",
    "REPLY_OVERHEAD_BYTES",
    "REPLY_SAMPLE_BYTES",
    "SMALLEST_NORMAL",
    "Handler",
    "Outcome",
    "PlanFunction",
    "RequestKind",
    "decode_request",
    "error_outcome",
    "internal_outcome",
    "max_reply_samples",
    "odd_input",
    "reply_bytes",
    "smallest_reply_limit",
]
