"""``twinarm serve``: its flags (derived from ``ServiceConfig``), its ready line and signals.

Every setting of :class:`twinarm.service.config.ServiceConfig` is a flag ``--<name>`` (``_`` as
``-``): its help is the setting's description, its type and bounds the setting's (checked by
``ServiceConfig.validated``); a setting that is on by default is turned off by ``--no-<name>``,
one that is off is turned on by ``--<name>``, and a sequence takes the flag repeated.
:data:`FLAGS` adds what only a command line has: short options, metavars and defaults said in
words. Flags override the ``--config`` file, which holds the same settings.

Zenoh's errors on opening the session become advice here (:func:`session_failure`).
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import re
import signal
import sys
import threading
import typing
from dataclasses import dataclass, fields, replace
from pathlib import Path
from types import FrameType
from typing import Any, TextIO

from twinarm.clients._session import DEFAULT_ENDPOINT, ENDPOINT_FORM
from twinarm.service.config import SETTING_META, SETTING_TYPES, ServiceConfig, value_type

from ._usage import UsageError

__all__ = ["FLAGS", "Flag", "add_parser", "serve", "session_failure"]

SHUTDOWN_POLL_S = 0.2
"""How often (s) the serving loop looks whether a signal asked it to stop."""
_ZENOH_MESSAGE = re.compile(r'msg: "([^"]*)"?')
"""The message inside a Zenoh configuration error (``Json5Err(Message { msg: "..." ...``)."""


@dataclass(frozen=True)
class Flag:
    """What the command line adds to a setting.

    Attributes:
        short: a short option, e.g. ``-m``.
        metavar: the value's name in the help.
        default: the default as the help says it (``None``: the setting's default printed).
    """

    short: str | None = None
    metavar: str | None = None
    default: str | None = None


FLAGS: dict[str, Flag] = {
    "model": Flag(short="-m", default="'default'"),
    "namespace": Flag(short="-n"),
    "zenoh_config": Flag(metavar="FILE"),
    "listen": Flag(short="-l", metavar="ENDPOINT"),
    "connect": Flag(short="-e", metavar="ENDPOINT"),
    "log_dir": Flag(metavar="DIR"),
    "foxglove": Flag(metavar="[HOST:]PORT"),
    "rotate_mb": Flag(metavar="MIB"),
    "log_max_mb": Flag(metavar="MIB"),
    "log_keep_mb": Flag(metavar="MIB"),
    "max_reply_mb": Flag(metavar="MIB"),
    "workers": Flag(metavar="N", default="one per core"),
    "max_pending": Flag(metavar="N"),
    "max_payload": Flag(metavar="BYTES"),
    "express_ms": Flag(metavar="MS"),
    "worker_max_rss_mb": Flag(metavar="MIB"),
    "worker_max_vm_mb": Flag(metavar="MIB"),
    "deadline_s": Flag(metavar="S"),
}
"""The command line's additions to the settings that have any (every setting is a flag)."""


def add_parser(commands: Any) -> None:
    """Register ``serve`` on the ``twinarm`` subcommands."""
    p = commands.add_parser(
        "serve",
        help="run the planning service",
        description="Serve <ns>/plan, <ns>/ik and <ns>/model over Zenoh until "
        "SIGINT or SIGTERM. Defaults: the embedded default "
        "model, loopback only, no multicast scouting, log in "
        "./twinarm-logs. Flags override the --config file.",
    )
    p.add_argument(
        "--config",
        "-c",
        metavar="FILE",
        type=Path,
        help="TOML file with the same settings as these flags",
    )
    for setting in fields(ServiceConfig):
        _add_flag(p, setting.name, setting.default)
    p.add_argument("--verbose", "-v", action="store_true", help="log every refused query")
    p.set_defaults(run=run)


def _add_flag(parser: argparse.ArgumentParser, name: str, default: Any) -> None:
    """The flag of setting ``name`` (see the module's docstring)."""
    flag = FLAGS.get(name, Flag())
    kind = value_type(SETTING_TYPES[name])
    help_text = str(SETTING_META[name].description).replace("%", "%%")
    option = f"--{name.replace('_', '-')}"
    if kind is bool and default:
        parser.add_argument(
            f"--no-{option[2:]}",
            dest=name,
            action="store_false",
            default=None,
            help=f"turn off: {help_text} (on by default)",
        )
        return
    if kind is bool:
        parser.add_argument(option, action="store_true", default=None, help=help_text)
        return
    shown = flag.default if flag.default is not None else default
    if shown is not None and shown != ():
        help_text += f" (default {shown:g})" if isinstance(shown, float) else f" (default {shown})"
    options: dict[str, Any] = {"help": help_text, "metavar": flag.metavar}
    if typing.get_origin(kind) is tuple:
        options["action"] = "append"
    elif typing.get_origin(kind) is typing.Literal:
        options["metavar"] = "|".join(typing.get_args(kind))
    elif kind in (int, float, Path):
        options["type"] = kind
    parser.add_argument(*(option, flag.short) if flag.short else (option,), **options)


def config_of(args: argparse.Namespace) -> ServiceConfig:
    """The settings of the ``--config`` file (or the defaults), with the flags given laid over
    them; not yet validated."""
    from twinarm.service.config import load_config_file

    config = load_config_file(args.config) if args.config else ServiceConfig()
    given = {
        setting.name: getattr(args, setting.name)
        for setting in fields(ServiceConfig)
        if getattr(args, setting.name) is not None
    }
    for name in ("listen", "connect"):
        if name in given:
            given[name] = tuple(given[name])
    return replace(config, **given)


def run(args: argparse.Namespace) -> int:
    """``twinarm serve``: run the service until a signal; the process ends with its status."""
    from twinarm.planner import PlanningError
    from twinarm.service._server import SessionError
    from twinarm.service.config import ConfigError

    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.ERROR,
        format="%(asctime)s %(name)s %(levelname)s %(message)s",
    )
    logging.captureWarnings(True)  # numpy's warnings: log records (shown with --verbose only)
    if not args.verbose:  # the log's resumption is a warning worth seeing
        logging.getLogger("twinarm.log").setLevel(logging.WARNING)
    config: ServiceConfig | None = None
    try:
        config = config_of(args)
        status = serve(config.validated())
    except SessionError as error:
        assert config is not None
        raise UsageError(session_failure(error.reason, config)) from error
    except (ConfigError, PlanningError, FileNotFoundError) as error:
        raise UsageError(str(error)) from error
    _exit_now(status)
    return status  # not reached


def serve(config: ServiceConfig, ready: TextIO | None = None) -> int:
    """Run the service until SIGINT or SIGTERM; returns the exit status (0).

    ``ready`` (a text stream, default stderr) gets one line when the service is up.
    """
    from twinarm.service import SERVICE_VERSION
    from twinarm.service._server import PlanningService

    stop = threading.Event()

    def on_signal(signum: int, _frame: FrameType | None) -> None:
        stop.set()

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        with PlanningService(config) as service:
            log = str(service.log_paths[-1]) if service.log_paths else "off"
            if service.log_stopped:
                log = f"STOPPED ({service.log_stopped})"
            print(
                f"twinarm {SERVICE_VERSION} serving model {service.model.name!r} on "
                f"{service.plan_key} and {service.model_key}; listening on "
                f"{_endpoints(config)}; log {log}; instance {service.zid}, "
                f"{_planners(config.workers, config.express_ms)}",
                file=ready or sys.stderr,
                flush=True,
            )
            while not stop.wait(SHUTDOWN_POLL_S):
                pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0


def session_failure(reason: str, config: ServiceConfig) -> str:
    """What went wrong opening the session (Zenoh's ``reason``, its source location dropped),
    and what to do about it."""
    quoted = _ZENOH_MESSAGE.search(reason)
    reason = quoted.group(1) if quoted else reason
    endpoints = _endpoints(config)
    if "Address already in use" in reason:
        return (
            f"cannot listen on {endpoints}: the address is in use (another twinarm serve or "
            f"Zenoh router there?); choose a free port, e.g. --listen tcp/127.0.0.1:7448"
        )
    if "invalid port" in reason or "must be of the form" in reason or "Invalid" in reason:
        return f"invalid endpoint in {endpoints}: {reason}; an endpoint is {ENDPOINT_FORM}"
    hint = f" (check {config.zenoh_config})" if config.zenoh_config else ""
    return f"cannot open the Zenoh session on {endpoints}: {reason}{hint}"


def _endpoints(config: ServiceConfig) -> str:
    """Where the service listens, as its messages say it."""
    if config.listen is not None:
        return ", ".join(config.listen)
    return "the Zenoh file's endpoints" if config.zenoh_config else DEFAULT_ENDPOINT


def _planners(workers: int, express_ms: float) -> str:
    """How the instance plans, for its ready line."""
    if workers == 0:
        return "planning on a thread of this process"
    express = f" and an express one (direct plans up to {express_ms:g} ms)" if express_ms else ""
    return f"{workers} planner process{'es' if workers > 1 else ''}{express}"


def _exit_now(status: int) -> None:
    """End the process with ``status`` once the service has stopped (its log finished, its
    planner processes and Zenoh session closed), without the interpreter's finalisation.

    Finalisation ends the threads still alive, native ones of the Zenoh runtime among them, by
    forced unwinding; one of them caught it now and then, and the process aborted ("FATAL:
    exception not rethrown", status -6) after a clean stop. Nothing is left to flush but the
    standard streams and the logging handlers.
    """
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(status)
