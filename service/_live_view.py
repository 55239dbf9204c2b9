"""A live view of what the service plans: a Foxglove WebSocket server (``twinarm serve
--foxglove [HOST:]PORT``, the ``live`` extra: foxglove-sdk).

Channels (JSON, each with a JSON Schema):

- ``/scene``: ``foxglove.SceneUpdate`` of both arms (tools and the request's held objects),
  the model's surroundings and the request's obstacles, each served plan played back at real
  time (the frames of ``twinarm.log._scene``, one every 50 ms of the motion);
- ``/joint_states``: ``twinarm.JointState``, the 14 joint positions of each of those frames;
- ``/plan/request`` and ``/plan/reply``: ``twinarm.PlanRequestSummary`` and
  ``twinarm.PlanReplySummary`` of the plan queries as they are answered (see below).

It never slows planning or replies: the service only hands each answered query to
:meth:`LiveView.offer`, which queues it without waiting (a query offered while :data:`BACKLOG`
are waiting is dropped and counted); decoding, drawing and playback run on the view's own
thread. Queries get their summaries (decoded without the trajectory's samples; at most
:data:`SUMMARY_RATE` a second, the others counted); the newest plan is played, to its end or,
once a newer one is waiting, for at least :data:`LEAST_PLAYBACK_S`, so at most a few plans a
second are drawn however many are served. Nothing is decoded or drawn for channels nobody
subscribes to, and the server keeps at most :data:`CLIENT_BACKLOG` messages per viewer, dropping
the oldest for a viewer that reads too slowly.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import queue
import threading
import time
from dataclasses import dataclass
from typing import Any

import msgspec
from twinarm.log._scene import scene_messages, schema_bytes
from twinarm.planner import RobotModel
from twinarm.schemas._codec import codec

from ._scenery import request_scenery
from .config import ConfigError

LOG = logging.getLogger(__name__)

DEFAULT_HOST = "127.0.0.1"
BACKLOG = 64
"""Answered plan queries waiting for the view's thread beyond which new ones are dropped."""
SUMMARY_RATE = 50.0
"""Most request/reply summary pairs a second (a person reads far fewer; bounds the cost)."""
LEAST_PLAYBACK_S = 0.5
"""Shortest playback (s, plan time) of a plan before a newer one takes its place."""
CLIENT_BACKLOG = 256
"""Messages the server buffers per viewer; a slower viewer loses the oldest."""
STOP_TIMEOUT_S = 5.0
"""Longest wait (s) for the view's thread when the service stops."""

JOINT_STATE_SCHEMA = {
    "title": "twinarm.JointState",
    "type": "object",
    "properties": {
        "timestamp": {"type": "object", "properties": {"sec": {}, "nsec": {}}},
        "name": {"type": "array", "items": {"type": "string"}},
        "position": {"type": "array", "items": {"type": "number"}, "description": "rad"},
    },
    "required": ["timestamp", "name", "position"],
}
REQUEST_SCHEMA = {
    "title": "twinarm.PlanRequestSummary",
    "type": "object",
    "properties": {
        "sequence": {"type": "integer"},
        "skipped": {"type": "integer", "description": "queries since the last summary without one"},
        "id": {"type": ["string", "null"]},
        "start": {"type": ["array", "null"], "items": {"type": "number"}},
        "goal": {"type": ["array", "null"], "items": {"type": "number"}},
        "options": {"type": ["object", "null"]},
    },
    "required": ["sequence"],
}
REPLY_SCHEMA = {
    "title": "twinarm.PlanReplySummary",
    "type": "object",
    "properties": {
        "sequence": {"type": "integer"},
        "skipped": {"type": "integer", "description": "queries since the last summary without one"},
        "id": {"type": ["string", "null"]},
        "ok": {"type": "boolean"},
        "code": {"type": ["string", "null"]},
        "message": {"type": ["string", "null"]},
        "method": {"type": ["string", "null"]},
        "duration": {"type": ["number", "null"], "description": "s"},
        "samples": {"type": ["integer", "null"]},
        "clearance": {"type": ["number", "null"]},
    },
    "required": ["sequence", "ok"],
}


def parse_address(text: str) -> tuple[str, int]:
    """``[HOST:]PORT`` as (host, port); the host defaults to loopback. Raises ``ValueError``."""
    host, _, port = text.rpartition(":")
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"foxglove: expected [HOST:]PORT with PORT in 1..65535, got {text!r}")
    return (host.strip("[]") or DEFAULT_HOST), int(port)


@dataclass(frozen=True)
class _Answered:
    sequence: int
    request: bytes
    reply: bytes
    encoding: str
    ok: bool
    sent_ns: int


class LiveView:
    """The Foxglove server and the thread that feeds it; :meth:`close` stops both."""

    def __init__(self, model: RobotModel, address: str) -> None:
        """Start serving on ``address`` (``[HOST:]PORT``); raises ``ConfigError`` saying what to
        change when the extra is missing or the address cannot be served."""
        try:
            import foxglove
        except ImportError as error:
            raise ConfigError(
                "--foxglove needs the 'live' extra: pip install 'twinarm[live]'"
            ) from error
        host, port = parse_address(address)
        self.model = model
        self.dropped = 0
        """Answered queries not shown (the backlog was full)."""
        self._context = foxglove.Context()
        try:
            self._server = foxglove.start_server(
                name="twinarm",
                host=host,
                port=port,
                context=self._context,
                message_backlog_size=CLIENT_BACKLOG,
            )
        except Exception as error:  # the SDK raises its own error types
            raise ConfigError(f"cannot serve the live view on {host}:{port}: {error}") from error
        self.port = self._server.port

        def channel(topic: str, name: str, schema: bytes) -> Any:
            return foxglove.Channel(
                topic,
                schema=foxglove.Schema(name=name, encoding="jsonschema", data=schema),
                message_encoding="json",
                context=self._context,
            )

        self._scene = channel("/scene", "foxglove.SceneUpdate", schema_bytes())
        self._joints = channel("/joint_states", "twinarm.JointState", _json(JOINT_STATE_SCHEMA))
        self._requests = channel(
            "/plan/request", "twinarm.PlanRequestSummary", _json(REQUEST_SCHEMA)
        )
        self._replies = channel("/plan/reply", "twinarm.PlanReplySummary", _json(REPLY_SCHEMA))
        self._queue: queue.Queue[_Answered | None] = queue.Queue(maxsize=BACKLOG)
        self._next: _Answered | None = None
        self._summarised = -math.inf
        """``time.monotonic()`` of the last summaries (the view's thread only)."""
        self._skipped = 0
        """Queries answered since then without summaries."""
        """The newest answered plan not yet played (the view's thread only)."""
        self._thread = threading.Thread(target=self._run, name="twinarm-live-view", daemon=True)
        self._thread.start()

    def offer(self, sequence: int, request: bytes, reply: bytes, encoding: str, ok: bool) -> None:
        """Hand over an answered plan query (never blocks; dropped when the backlog is full)."""
        try:
            self._queue.put_nowait(
                _Answered(sequence, bytes(request), bytes(reply), encoding, ok, time.time_ns())
            )
        except queue.Full:
            self.dropped += 1

    def close(self) -> None:
        """Stop the thread (a playback in progress is cut short) and the server."""
        while True:
            try:
                self._queue.put_nowait(None)
                break
            except queue.Full:
                with contextlib.suppress(queue.Empty):
                    self._queue.get_nowait()
        self._thread.join(STOP_TIMEOUT_S)
        self._server.stop()

    # --- the view's thread ------------------------------------------------------------------

    def _run(self) -> None:
        while True:
            try:
                self._loop()
            except _StoppingError:
                return
            except Exception as error:  # a view must never take the service down
                LOG.warning("live view: %s: %s", type(error).__name__, error)

    def _loop(self) -> None:
        """Take answered queries as they come (their summaries at once); play the newest plan,
        to its end or, when a newer one is waiting, for at least :data:`LEAST_PLAYBACK_S`."""
        while True:
            item = self._queue.get()
            if item is None:
                raise _StoppingError
            self._next = None
            self._summarise(item)
            while self._next is not None:
                playing, self._next = self._next, None
                if self._scene.has_sinks() or self._joints.has_sinks():
                    self._play(playing)

    def _drain(self) -> None:
        """Summarise every query waiting (non-blocking); :class:`_StoppingError` at the stop."""
        while True:
            try:
                item = self._queue.get_nowait()
            except queue.Empty:
                return
            if item is None:
                raise _StoppingError
            self._summarise(item)

    def _summarise(self, answered: _Answered) -> None:
        """Publish the query's summaries (if anyone subscribes; at most :data:`SUMMARY_RATE` a
        second, the queries in between counted in the next one's ``skipped``); a plan becomes
        the next to play. A malformed payload is summarised as far as it decodes."""
        if answered.ok:
            self._next = answered
        if not (self._requests.has_sinks() or self._replies.has_sinks()):
            return
        now = time.monotonic()
        if now - self._summarised < 1.0 / SUMMARY_RATE:
            self._skipped += 1
            return
        self._summarised, skipped, self._skipped = now, self._skipped, 0
        try:
            format_ = codec(answered.encoding)
            request = _decoded(format_, answered.request, _RequestHead)
            reply = _decoded(format_, answered.reply, _ReplyHead)
            stamp = answered.sent_ns
            summary = _request_summary(answered.sequence, request) | {"skipped": skipped}
            self._requests.log(summary, log_time=stamp)
            summary = _reply_summary(answered.sequence, answered.ok, reply) | {"skipped": skipped}
            self._replies.log(summary, log_time=stamp)
        except Exception as error:  # a view must never take the service down
            LOG.warning("live view: %s: %s", type(error).__name__, error)

    def _play(self, answered: _Answered) -> None:
        """Play the plan's frames at real time from now; between frames, summarise the queries
        answered meanwhile, and give way to a newer plan once this one has played for
        :data:`LEAST_PLAYBACK_S`. Frames nobody watches are skipped."""
        try:
            motion = codec(answered.encoding).decode(answered.reply, _Motion).trajectory
            scenery = request_scenery(answered.request, answered.encoding)
        except (msgspec.DecodeError, TypeError, ValueError):
            return
        start_ns = time.time_ns()
        frames = scene_messages(
            self.model,
            motion.time_from_start,
            motion.positions,
            start_ns,
            obstacles=scenery.obstacles,
            held=scenery.held,
        )
        rows = _frame_rows(motion.time_from_start, [stamp for stamp, _ in frames], start_ns)
        began = time.monotonic_ns()
        for (stamp, scene), row in zip(frames, rows, strict=True):
            delay = (stamp - start_ns) - (time.monotonic_ns() - began)
            if delay > 0:
                time.sleep(delay / 1e9)
            self._drain()
            if self._next is not None and stamp - start_ns >= LEAST_PLAYBACK_S * 1e9:
                return
            if self._scene.has_sinks():
                self._scene.log(scene, log_time=stamp)
            if self._joints.has_sinks():
                self._joints.log(
                    {
                        "timestamp": {"sec": stamp // 10**9, "nsec": stamp % 10**9},
                        "name": motion.joint_names,
                        "position": motion.positions[row],
                    },
                    log_time=stamp,
                )


class _StoppingError(Exception):
    """The service stops: the view's thread ends."""


def _json(schema: dict[str, Any]) -> bytes:
    return json.dumps(schema).encode()


class _RequestHead(msgspec.Struct):
    """The fields of a plan request that its summary shows (the rest is skipped)."""

    id: Any = None
    start: Any = None
    goal: Any = None
    options: Any = None


class _TrajectoryTimes(msgspec.Struct):
    time_from_start: list[float] = []


class _ReplyHead(msgspec.Struct):
    """The fields of a plan reply or error that its summary shows: the trajectory's samples
    are skipped, which is most of a reply's bytes."""

    id: Any = None
    code: Any = None
    message: Any = None
    report: dict[str, Any] = {}
    trajectory: _TrajectoryTimes | None = None


class _Trajectory(msgspec.Struct):
    joint_names: list[str]
    time_from_start: list[float]
    positions: list[list[float]]


class _Motion(msgspec.Struct):
    """What a plan's playback needs of its reply."""

    trajectory: _Trajectory


def _decoded(format_: Any, payload: bytes, kind: type) -> dict[str, Any]:
    """The fields of ``kind`` of a payload, as a dictionary (empty if it does not decode)."""
    try:
        return msgspec.structs.asdict(format_.decode(payload, kind))
    except (msgspec.DecodeError, TypeError, ValueError):
        return {}


def _request_summary(sequence: int, request: dict[str, Any]) -> dict[str, Any]:
    return {
        "sequence": sequence,
        "id": request.get("id"),
        "start": request.get("start"),
        "goal": request.get("goal"),
        "options": request.get("options"),
    }


def _reply_summary(sequence: int, ok: bool, reply: dict[str, Any]) -> dict[str, Any]:
    report = reply.get("report") or {}
    trajectory = reply.get("trajectory")
    clearance = report.get("clearance") or {}
    return {
        "sequence": sequence,
        "id": reply.get("id"),
        "ok": ok,
        "code": None if ok else reply.get("code"),
        "message": None if ok else reply.get("message"),
        "method": report.get("method"),
        "duration": report.get("duration"),
        "samples": len(trajectory.time_from_start) if ok and trajectory else None,
        "clearance": clearance.get("distance", clearance.get("gap")),
    }


def _frame_rows(times: list[float], stamps: list[int], start_ns: int) -> list[int]:
    """The trajectory row of each frame (frames are stamped ``start + time of their row``)."""
    rows, row = [], 0
    for stamp in stamps:
        target = (stamp - start_ns) / 1e9
        while row + 1 < len(times) and times[row] < target - 1e-9:
            row += 1
        rows.append(row)
    return rows


__all__ = [
    "BACKLOG",
    "CLIENT_BACKLOG",
    "DEFAULT_HOST",
    "JOINT_STATE_SCHEMA",
    "LEAST_PLAYBACK_S",
    "REPLY_SCHEMA",
    "REQUEST_SCHEMA",
    "STOP_TIMEOUT_S",
    "SUMMARY_RATE",
    "LiveView",
    "parse_address",
]
