"""Replay a service log: send every logged request again and compare with the logged answer.

Locally (:func:`replay_local`) each request goes through the same ``Handler`` code the service
ran, on the model document stored in the log; remotely (:func:`replay_remote`) it goes as the
same bytes through a running service. Replies are compared value by value after decoding:
exactly (bit for bit, sign of zero included) by default, or within an absolute ``tolerance``.
``report.timing`` (wall-clock planning time) is the only non-deterministic part of a reply and
is left out of every comparison. Errors are compared by code, message and detail. ``BUSY``
errors depend on load, not on the request, and are skipped.

The planner and the service are imported only by :func:`replay_local`.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import msgspec
from twinarm.schemas import codes
from twinarm.schemas._codec import JSON, codec, resolve_encoding
from twinarm.schemas._text import printable
from twinarm.schemas.messages import SCHEMA_VERSION

if TYPE_CHECKING:
    from twinarm.clients._client import PlannerClient
    from twinarm.log.reader import LoggedExchange
    from twinarm.service.handler import Handler

EXCLUDED_PATHS = frozenset({"$.report.timing"})
"""Parts of a reply left out of comparisons: wall-clock planning time."""
SKIPPED_CODES = frozenset({codes.BUSY, codes.DEADLINE_EXCEEDED})
"""Logged error codes that depend on load and time rather than on the request: not replayed."""
SHOWN_DIFFERENCES = 5
"""Differences listed per case in a summary."""
VERSION_CHANGES = {
    ("1", "2"): "version 1's safety_distance was the least distance between the axes of links "
    "of different arms and its report gave axis distances, while version 2's is the least "
    "surface gap between any two bodies (link capsules, tools, held objects, the surroundings, "
    "obstacles, each arm against itself) and its report names the two bodies",
}
"""Why a log of one contract version (schema_version, as logged) cannot be replayed by another."""


@dataclass(frozen=True)
class Difference:
    """One value that differs: JSON-path-like ``path``, the ``logged`` and ``replayed`` value."""

    path: str
    logged: Any
    replayed: Any

    def __str__(self) -> str:
        """One line; the path's keys come from the logged reply: escaped (the values are
        shown as ``repr``, which escapes control characters itself)."""
        return f"{printable(self.path)}: logged {self.logged!r}, replayed {self.replayed!r}"


@dataclass(frozen=True)
class CaseResult:
    """The outcome of replaying one logged query.

    Attributes:
        kind: ``"plan"``, ``"model"`` or ``"ik"``.
        sequence: the query's number in the logged run.
        request_id: the request's id, if any.
        differences: what differs (empty: equal).
        max_abs_difference: the largest |logged - replayed| over numbers, 0 if none.
    """

    kind: str
    sequence: int
    request_id: str | None
    differences: tuple[Difference, ...]
    max_abs_difference: float

    @property
    def ok(self) -> bool:
        """True if the replay matched."""
        return not self.differences

    @property
    def name(self) -> str:
        """A short name: ``plan-0003`` or ``plan-0003-<id>`` (the logged id escaped, see
        ``twinarm.schemas._text.printable``)."""
        base = f"{self.kind}-{self.sequence:04d}"
        return f"{base}-{printable(self.request_id)}" if self.request_id else base

    def describe(self) -> str:
        """One line, plus one per shown difference."""
        if self.ok:
            return f"{self.name}: equal"
        lines = [
            f"{self.name}: {len(self.differences)} difference(s), max |diff| "
            f"{self.max_abs_difference:.3g}"
        ]
        lines += [f"    {d}" for d in self.differences[:SHOWN_DIFFERENCES]]
        if len(self.differences) > SHOWN_DIFFERENCES:
            lines.append(f"    ... and {len(self.differences) - SHOWN_DIFFERENCES} more")
        return "\n".join(lines)


@dataclass
class ReplayReport:
    """All cases of one log file, and how many logged queries were skipped (and why)."""

    path: Path
    cases: list[CaseResult] = field(default_factory=list)
    skipped: dict[str, int] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True if every case matched."""
        return all(case.ok for case in self.cases)

    def summary(self, verbose: bool = False) -> str:
        """Readable lines: the differing cases (all cases if ``verbose``) and the totals."""
        lines = [case.describe() for case in self.cases if verbose or not case.ok]
        failed = sum(not case.ok for case in self.cases)
        skipped = ", ".join(f"{n} {why}" for why, n in sorted(self.skipped.items()))
        lines.append(
            f"{printable(self.path.name)}: {len(self.cases)} replayed, {failed} differ"
            + (f", skipped {skipped}" if skipped else "")
            + " (report.timing excluded)"
        )
        return "\n".join(lines)


# --- comparison -------------------------------------------------------------------------------


def compare(
    logged: bytes,
    logged_encoding: str,
    replayed: bytes,
    replayed_encoding: str,
    tolerance: float = 0.0,
) -> tuple[list[Difference], float]:
    """Compare two encoded answers; returns the differences and the largest |difference|.

    Both are decoded without a schema; :data:`EXCLUDED_PATHS` are ignored. With
    ``tolerance == 0`` floats must be bit-identical; otherwise they may differ by at most
    ``tolerance`` (absolute).
    """
    differences: list[Difference] = []
    if logged_encoding != replayed_encoding:
        differences.append(
            Difference(path="encoding", logged=logged_encoding, replayed=replayed_encoding)
        )
    try:
        left = codec(_wire(logged_encoding, logged)).decode_untyped(logged)
        right = codec(_wire(replayed_encoding, replayed)).decode_untyped(replayed)
    except (msgspec.DecodeError, ValueError) as error:
        return [
            *differences,
            Difference(path="$", logged=f"undecodable: {error}", replayed=None),
        ], math.inf
    largest = _walk("$", left, right, tolerance, differences)
    return differences, largest


def _wire(encoding: str, payload: bytes) -> str:
    try:
        return resolve_encoding(encoding, payload)
    except ValueError:
        return JSON


def _walk(path: str, left: Any, right: Any, tolerance: float, out: list[Difference]) -> float:
    if path in EXCLUDED_PATHS:
        return 0.0
    if isinstance(left, dict) and isinstance(right, dict):
        largest = 0.0
        for key in sorted(set(left) | set(right), key=str):
            sub = f"{path}.{key}"
            if key not in left or key not in right:
                if sub not in EXCLUDED_PATHS:
                    out.append(
                        Difference(
                            path=sub,
                            logged=left.get(key, "<absent>"),
                            replayed=right.get(key, "<absent>"),
                        )
                    )
                continue
            largest = max(largest, _walk(sub, left[key], right[key], tolerance, out))
        return largest
    if isinstance(left, list) and isinstance(right, list):
        if len(left) != len(right):
            out.append(Difference(path=f"{path} (length)", logged=len(left), replayed=len(right)))
            return math.inf
        return max(
            (
                _walk(f"{path}[{i}]", a, b, tolerance, out)
                for i, (a, b) in enumerate(zip(left, right, strict=True))
            ),
            default=0.0,
        )
    if _is_number(left) and _is_number(right):
        return _compare_numbers(path, left, right, tolerance, out)
    if type(left) is not type(right) or left != right:
        out.append(Difference(path=path, logged=left, replayed=right))
    return 0.0


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _compare_numbers(
    path: str, left: float, right: float, tolerance: float, out: list[Difference]
) -> float:
    gap = abs(float(left) - float(right))
    if tolerance > 0:
        equal = gap <= tolerance
    else:
        equal = struct.pack("<d", float(left)) == struct.pack("<d", float(right))
    if not equal:
        out.append(Difference(path=path, logged=left, replayed=right))
    return gap


# --- replay -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class ReplayCase:
    """One logged query to replay: the exchange and what the log says about its run."""

    exchange: LoggedExchange
    model_document: bytes
    max_payload: int
    path: Path
    max_reply: int = 0

    @property
    def name(self) -> str:
        """``plan-0003`` or ``plan-0003-<id>``."""
        return CaseResult(
            kind=self.exchange.kind,
            sequence=self.exchange.sequence,
            request_id=self.request_id,
            differences=(),
            max_abs_difference=0.0,
        ).name

    @property
    def request_id(self) -> str | None:
        """The logged request's id, if it can be read."""
        return _request_id(self.exchange)


def load_cases(path: str | Path) -> tuple[list[ReplayCase], dict[str, int]]:
    """The replayable queries of a log file, and the counts of those skipped, by reason."""
    from twinarm.log.reader import error_code, exchanges, read_log

    contents = read_log(path)
    refuse_other_versions(contents.run, Path(path).name)
    document = contents.model_document
    if document is None:
        raise ValueError(
            f"{Path(path).name}: the log holds no model document "
            "(model.json attachment); it cannot be replayed"
        )
    max_payload = int(contents.run.get("max_payload", 0)) or _default_max_payload()
    max_reply = int(contents.run.get("max_reply", 0))
    cases: list[Any] = []
    skipped: dict[str, int] = {}
    for exchange in exchanges(contents):
        reason = None
        if exchange.reply is None:
            reason = "unanswered"
        elif exchange.request_digest is not None:
            reason = "logged as a digest"
        elif error_code(exchange) in SKIPPED_CODES:
            reason = str(error_code(exchange))
        if reason:
            skipped[reason] = skipped.get(reason, 0) + 1
            continue
        cases.append(
            ReplayCase(
                exchange=exchange,
                model_document=document,
                max_payload=max_payload,
                path=Path(path),
                max_reply=max_reply,
            )
        )
    return cases, skipped


def refuse_other_versions(run: dict[str, str], name: str) -> None:
    """Raise ``ValueError`` saying why a log written by another contract version cannot be
    replayed (its replies cannot be reproduced, so every case would differ); a log that does
    not say its version is replayed."""
    from twinarm.log.reader import other_contract_version

    logged = other_contract_version(run)
    if logged is None:
        return
    from twinarm.planner._result import PLANNER_VERSION

    why = VERSION_CHANGES.get(
        (logged, str(SCHEMA_VERSION)), "the two contracts mean different things by its fields"
    )
    raise ValueError(
        f"{name} was written by contract version {logged} (planner "
        f"{run.get('planner_version', '?')}); this twinarm speaks version {SCHEMA_VERSION} "
        f"(planner {PLANNER_VERSION}): {why}, so its replies cannot be reproduced and it is not "
        "replayed. Replay it with the twinarm version that wrote it, or record the run again"
    )


def replay_case_local(case: ReplayCase, tolerance: float = 0.0) -> CaseResult:
    """Replay one case through the service's handler in this process."""
    handler = _handler(case.model_document, case.max_payload, case.max_reply)
    exchange = case.exchange
    if exchange.kind == "plan":
        outcome = handler.plan(exchange.request, exchange.request_encoding)
    elif exchange.kind == "ik":
        outcome = handler.ik(exchange.request, exchange.request_encoding)
    else:
        outcome = handler.model_document(exchange.request_encoding)
    return _result(case, outcome.ok, outcome.payload, outcome.encoding, tolerance)


def replay_case_remote(
    case: ReplayCase, client: PlannerClient, tolerance: float = 0.0
) -> CaseResult:
    """Replay one case through a running service (the same request bytes and encoding)."""
    exchange = case.exchange
    raw = client.request(exchange.kind, exchange.request, exchange.request_encoding)
    encoding = _wire(raw.encoding, raw.payload)
    return _result(case, raw.ok, raw.payload, encoding, tolerance)


def replay(
    paths: Iterable[str | Path], *, client: PlannerClient | None = None, tolerance: float = 0.0
) -> Iterator[ReplayReport]:
    """Replay each log file, locally or (with ``client``) remotely; one report per file."""
    for path in paths:
        cases, skipped = load_cases(path)
        report = ReplayReport(path=Path(path), skipped=skipped)
        for case in cases:
            if client is None:
                report.cases.append(replay_case_local(case, tolerance))
            else:
                report.cases.append(replay_case_remote(case, client, tolerance))
        yield report


def _result(
    case: ReplayCase, ok: bool, payload: bytes, encoding: str, tolerance: float
) -> CaseResult:
    exchange = case.exchange
    assert exchange.reply is not None and exchange.reply_encoding is not None
    differences, largest = compare(
        exchange.reply, exchange.reply_encoding, payload, encoding, tolerance
    )
    if ok != exchange.ok:
        differences.insert(
            0,
            Difference(
                path="outcome",
                logged="reply" if exchange.ok else "error",
                replayed="reply" if ok else "error",
            ),
        )
    return CaseResult(
        kind=exchange.kind,
        sequence=exchange.sequence,
        request_id=case.request_id,
        differences=tuple(differences),
        max_abs_difference=largest if differences else 0.0,
    )


def _request_id(exchange: LoggedExchange) -> str | None:
    try:
        value = codec(_wire(exchange.request_encoding, exchange.request)).decode_untyped(
            exchange.request
        )
    except (msgspec.DecodeError, ValueError, RecursionError):
        return None
    found = value.get("id") if isinstance(value, dict) else None
    return found if isinstance(found, str) else None


@cache
def _handler(model_document: bytes, max_payload: int, max_reply: int) -> Handler:
    """The service's handler for a logged run (``max_reply`` 0: the default reply limit)."""
    from twinarm.planner import RobotModel
    from twinarm.service.handler import Handler

    document = msgspec.json.decode(model_document)
    model = RobotModel.from_document(document)
    if max_reply:
        return Handler(model, max_payload=max_payload, max_reply=max_reply)
    return Handler(model, max_payload=max_payload)


def _default_max_payload() -> int:
    from twinarm.service.config import DEFAULT_MAX_PAYLOAD

    return DEFAULT_MAX_PAYLOAD


__all__ = [
    "EXCLUDED_PATHS",
    "SHOWN_DIFFERENCES",
    "SKIPPED_CODES",
    "VERSION_CHANGES",
    "CaseResult",
    "Difference",
    "ReplayCase",
    "ReplayReport",
    "compare",
    "load_cases",
    "refuse_other_versions",
    "replay",
    "replay_case_local",
    "replay_case_remote",
]
