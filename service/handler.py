"""Bytes in, bytes out: the service's answer to one query, pure apart from calling the planner.

:class:`Handler` decodes a payload, calls the planner, and encodes the reply or the error in the
request's encoding. It never raises: every failure becomes an :class:`Outcome` with a stable
code (``twinarm.schemas.codes``) and a message that names the field. The Zenoh server and the
local replay both use it, so a replayed request goes through exactly the code that served it.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import msgspec
from twinarm.planner import PlanningError, RobotModel
from twinarm.planner.result import Plan, PlanOptions
from twinarm.schemas import codes, messages
from twinarm.schemas.codec import JSON, MSGPACK, UnsupportedEncodingError, codec, resolve_encoding

from .config import DEFAULT_MAX_PAYLOAD
from .convert import plan_options, plan_reply

LOG = logging.getLogger("twinarm.service")


PlanFunction = Callable[[RobotModel, Sequence[float], Sequence[float], PlanOptions], Plan]
_PATH = re.compile(r" - at `(\$[^`]*)`$")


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
        planner: the planning function; ``None`` uses ``twinarm.planner.plan``.
    """

    def __init__(self, model: RobotModel, *, max_payload: int = DEFAULT_MAX_PAYLOAD,
                 planner: PlanFunction | None = None) -> None:
        self.model = model
        self.max_payload = max_payload
        self._planner = planner
        document = msgspec.convert(model.to_document(), messages.ModelDocument)
        self._model_payloads = {enc: codec(enc).encode(document) for enc in (JSON, MSGPACK)}

    # --- plan ---------------------------------------------------------------------------------

    def plan(self, payload: bytes | None, declared: str | None) -> Outcome:
        """Answer a ``<ns>/plan`` query carrying ``payload`` in the ``declared`` encoding."""
        data = payload or b""
        try:
            encoding = resolve_encoding(declared, data)
        except UnsupportedEncodingError as error:
            return error_outcome(JSON, None, codes.UNSUPPORTED_ENCODING, str(error),
                          {"encoding": error.declared})
        if not data:
            return error_outcome(encoding, None, codes.MALFORMED,
                          "empty payload: a plan query carries a PlanRequest in JSON or "
                          "MessagePack", {})
        if len(data) > self.max_payload:
            return error_outcome(encoding, None, codes.PAYLOAD_TOO_LARGE,
                          f"payload of {len(data)} bytes exceeds the limit of "
                          f"{self.max_payload} bytes", {"size": len(data),
                                                        "limit": self.max_payload})
        try:
            request = codec(encoding).decode(data, messages.PlanRequest)
        except msgspec.ValidationError as error:
            return _invalid_request(encoding, data, error)
        except msgspec.DecodeError as error:
            return error_outcome(encoding, None, codes.MALFORMED,
                          f"payload is not valid {_label(encoding)}: {error}", {})
        return self._answer(encoding, request)

    def _answer(self, encoding: str, request: messages.PlanRequest) -> Outcome:
        try:
            plan = self.planner()(self.model, request.start, request.goal,
                                  plan_options(request.options))
            reply = codec(encoding).encode(plan_reply(plan, request.id, encoding))
        except PlanningError as error:
            return error_outcome(encoding, request.id, error.code, error.message, error.detail)
        except Exception as error:  # a bug: report it, keep serving
            LOG.exception("internal error on request %r", request.id)
            return error_outcome(encoding, request.id, codes.INTERNAL,
                          f"internal error: {type(error).__name__}: {error}", {})
        return Outcome(True, reply, encoding, request.id)

    def planner(self) -> PlanFunction:
        """The planning function (imported on first use)."""
        if self._planner is None:
            from twinarm.planner import plan

            self._planner = plan
        return self._planner

    # --- model --------------------------------------------------------------------------------

    def model_document(self, declared: str | None) -> Outcome:
        """Answer a ``<ns>/model`` query: the model document, JSON unless MessagePack is asked."""
        try:
            encoding = resolve_encoding(declared, b"")
        except UnsupportedEncodingError as error:
            return error_outcome(JSON, None, codes.UNSUPPORTED_ENCODING, str(error),
                          {"encoding": error.declared})
        return Outcome(True, self._model_payloads[encoding], encoding)


def _label(encoding: str) -> str:
    return "JSON" if encoding == JSON else "MessagePack"


def _invalid_request(encoding: str, data: bytes, error: msgspec.ValidationError) -> Outcome:
    text = str(error)
    match = _PATH.search(text)
    detail = {"path": match.group(1)} if match else {"path": "$"}
    return error_outcome(encoding, _peek_id(encoding, data), codes.INVALID_INPUT,
                  f"invalid plan request: {text}", detail)


def _peek_id(encoding: str, data: bytes) -> str | None:
    """The request's id from an otherwise invalid request, if it is a short string."""
    try:
        value = codec(encoding).decode_untyped(data)
    except (msgspec.DecodeError, ValueError):
        return None
    if isinstance(value, dict):
        found = value.get("id")
        if isinstance(found, str) and len(found) <= messages.TEXT_LIMIT:
            return found
    return None


def error_outcome(encoding: str, request_id: str | None, code: str, message: str,
                  detail: dict[str, Any]) -> Outcome:
    """An error :class:`Outcome` with its :class:`ErrorReply` encoded in ``encoding``."""
    reply = messages.ErrorReply(id=request_id, code=code, message=message, detail=dict(detail))
    try:
        payload = codec(encoding).encode(reply)
    except (TypeError, ValueError, OverflowError):  # a detail value that cannot be encoded
        reply = messages.ErrorReply(id=request_id, code=code, message=message,
                                    detail={"unencodable_detail": repr(detail)})
        payload = codec(encoding).encode(reply)
    return Outcome(False, payload, encoding, request_id, code)
