"""The service's journal: every exchange recorded to the MCAP log, and what happens when it stops.

:class:`Journal` opens the log (``twinarm.log.recorder``), records each exchange (request and
reply, flushed, and with ``scene`` the ``foxglove.SceneUpdate`` messages of a plan), and keeps
the "log stopped" policy: when the log stops (the folder's cap, or a failed write such as a
full disk) the service keeps serving, since a robot's motion service that refused to plan for
want of a log would stop the robot. The journal says so loudly instead: an ERROR line on stderr
when it happens and at close (with the count of queries served without a log). The recorder
resumes by itself when space comes back; the next stop is announced again.

The journal has one writer at a time: the service calls :meth:`Journal.record` under its
writing lock, in the order of the replies sent.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

from twinarm.log.recorder import Exchange, Recorder, run_info
from twinarm.planner import RobotModel
from twinarm.planner._result import PLANNER_VERSION
from twinarm.schemas import codes

from . import SERVICE_VERSION
from .config import ConfigError, ServiceConfig
from .handler import Outcome

__all__ = ["Journal"]

LOG = logging.getLogger("twinarm.service")


class Journal:
    """The log of one service instance (or none), and its stop policy.

    Args:
        recorder: the open recorder, ``None`` without a log.
        model: the model served (for the scene of a plan).
        log_dir: the log's folder (named in the stop message).
        scene: also record the scene of every plan reply.
    """

    def __init__(
        self, recorder: Recorder | None, model: RobotModel, log_dir: Path, scene: bool
    ) -> None:
        self.recorder = recorder
        self._model = model
        self._log_dir = log_dir
        self._scene = scene
        self._stop_announced = False
        self._last_stop = ""
        """Why the log last stopped (it may have resumed since)."""
        self._unlogged = 0
        if recorder is not None and recorder.stopped:
            self._announce_stop()

    @classmethod
    def open(cls, config: ServiceConfig, model: RobotModel) -> Journal:
        """The journal of ``config`` (a log in ``config.log_dir``, or none without
        ``config.log``); :class:`ConfigError` if the folder cannot be made."""
        if not config.log:
            return cls(None, model, config.log_dir, config.scene)
        try:
            config.log_dir.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise ConfigError(
                f"cannot create the log folder {str(config.log_dir)!r}: {error.strerror or error}"
            ) from error
        info = run_info(
            model.to_document(),
            config.namespace,
            SERVICE_VERSION,
            PLANNER_VERSION,
            config.max_payload,
            config.max_reply,
        )
        recorder = Recorder(
            config.log_dir,
            info,
            config.rotate_bytes,
            config.log_max_bytes,
            compression=config.log_compression,
            keep_bytes=config.log_keep_bytes,
        )
        return cls(recorder, model, config.log_dir, config.scene)

    @property
    def paths(self) -> list[Path]:
        """The log files written so far (empty without a log)."""
        return list(self.recorder.paths) if self.recorder else []

    @property
    def stopped(self) -> str | None:
        """Why the log stopped while the service goes on serving (``None``: it has not)."""
        return self.recorder.stopped if self.recorder else None

    @property
    def unlogged(self) -> int:
        """Queries served after the log stopped."""
        return self._unlogged

    def record(
        self,
        kind: str,
        sequence: int,
        received: int,
        payload: bytes,
        declared: str | None,
        outcome: Outcome,
    ) -> None:
        """Log one exchange (flushed) of query ``sequence`` received at ``received`` (ns since
        the epoch); once the log has stopped, count it and say so (once)."""
        if self.recorder is None:
            return
        request_encoding = (
            outcome.encoding if outcome.code != codes.UNSUPPORTED_ENCODING else (declared or "")
        )
        sent = time.time_ns()
        try:
            written = self.recorder.record(
                Exchange(
                    kind=kind,
                    sequence=sequence,
                    request=payload,
                    request_encoding=request_encoding,
                    received_ns=received,
                    reply=outcome.payload,
                    reply_encoding=outcome.encoding,
                    ok=outcome.ok,
                    sent_ns=sent,
                )
            )
            if written and self._scene and kind == "plan" and outcome.ok:
                self._record_scene(payload, outcome, sent)
        except RuntimeError:  # closed while stopping
            written = False
        if not written:
            self._unlogged += 1
            self._announce_stop()
        else:  # logging (again): the next stop is announced
            self._stop_announced = False

    def _record_scene(self, request: bytes, outcome: Outcome, sent_ns: int) -> None:
        """The ``foxglove.SceneUpdate`` messages of a plan reply, with the request's obstacles
        and held objects; a failure is logged only (the scene is a view of the exchange, which
        is already recorded)."""
        from twinarm.log._scene import scene_messages
        from twinarm.schemas._codec import codec

        from ._scenery import request_scenery

        assert self.recorder is not None
        try:
            reply = codec(outcome.encoding).decode_untyped(outcome.payload)
            trajectory = reply["trajectory"]
            scenery = request_scenery(request, outcome.encoding)
            self.recorder.record_scene(
                scene_messages(
                    self._model,
                    trajectory["time_from_start"],
                    trajectory["positions"],
                    sent_ns,
                    obstacles=scenery.obstacles,
                    held=scenery.held,
                )
            )
        except (KeyError, TypeError, ValueError) as error:
            LOG.warning("no scene for a plan reply: %s: %s", type(error).__name__, error)

    def _announce_stop(self) -> None:
        if not self._stop_announced:
            self._stop_announced = True
            self._last_stop = self.stopped or "the recorder is closed"
            LOG.error(
                "LOG STOPPED, STILL SERVING: %s; later queries are answered but not "
                "logged. Free space in or move files out of %s (or raise --log-max-mb): "
                "logging resumes by itself when space comes back.",
                self._last_stop,
                self._log_dir,
            )

    def close(self) -> None:
        """Finish the log; say how many queries were served without it, if any."""
        if self.recorder is not None:
            self.recorder.close()
        if self._unlogged:
            LOG.error(
                "LOG STOPPED: %d queries were served without a log (%s)",
                self._unlogged,
                self.stopped or self._last_stop,
            )
