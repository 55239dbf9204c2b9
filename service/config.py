"""The service's settings: defaults, a TOML configuration file, and command-line overrides.

A configuration file holds the same settings as the ``twinarm serve`` flags, with underscores::

    model = "paper"                       # a preset name or a .json/.toml model file
    namespace = "robots/r1/twinarm"
    zenoh_config = "zenoh.json5"          # TLS, authentication, access control, routers
    listen = ["tcp/127.0.0.1:7447"]
    connect = []
    log_dir = "twinarm-logs"
    log = true
    scene = false                         # foxglove.SceneUpdate channel of every plan
    foxglove = "127.0.0.1:8765"           # live view: a Foxglove WebSocket server (extra 'live')
    rotate_mb = 64
    log_max_mb = 1024                     # cap of the log folder; at it logging stops
    log_compression = "lz4"               # MCAP chunk compression: none, lz4 or zstd
    log_keep_mb = 512                     # retention: delete the oldest files past 512 MiB
    max_reply_mb = 8                      # largest plan reply
    workers = 2                           # planner processes (0: a thread of the service)
    express_ms = 25                       # the express lane's bound on a direct plan (0: off)
    worker_max_rss_mb = 256               # a planner process past it is replaced
    worker_max_vm_mb = 4096               # address space of a planner process (0: no ceiling)
    deadline_s = 60                       # a query without options.timeout: planned until

Relative paths in a file are taken from the file's folder. Unknown keys are refused.
"""

from __future__ import annotations

import math
import os
import re
import types
import typing
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Annotated, Any, Literal

import msgspec
from msgspec import Meta
from twinarm.log.recorder import DEFAULT_COMPRESSION

DEFAULT_NAMESPACE = "twinarm"
DEFAULT_LOG_DIR = Path("twinarm-logs")
DEFAULT_WORKERS = os.cpu_count() or 1
"""Planner processes by default: one per core."""
DEFAULT_MAX_PENDING = 256
"""Queries that may wait for a planner (those being planned not counted) before new ones get a
``BUSY`` error."""
DEFAULT_EXPRESS_MS = 25.0
"""The express lane's bound (ms) on the ``direct`` attempt it makes for an ``auto`` or
``direct`` query before the bulk lane plans it in full (``twinarm.service._workers``); a
``direct`` plan of the README's sample takes ~0.5 ms, a refused one of a crossing ~2 ms."""
DEFAULT_WORKER_MAX_RSS_MB = 256.0
"""A planner process whose resident memory (MiB) is past this after a query is replaced by a
fresh one before it takes the next (an idle planner process: ~40 MiB, pages shared with its
fork server included)."""
DEFAULT_WORKER_MAX_VM_MB = 4096.0
"""Address space (MiB) of each planner process (``RLIMIT_AS``), the last net under the planner's
own work bounds: an allocation past it fails and the query is answered ``INTERNAL`` (an idle
planner process maps ~200 MiB; the largest plan the reply limit lets through peaks at ~440 MiB
of RSS)."""
DEFAULT_DEADLINE_S = 60.0
"""How long (s) after its arrival a plan query without ``options.timeout`` may still be
planned: past it the query is answered ``DEADLINE_EXCEEDED`` unplanned (the SDK's default reply
timeout is 5 s; 60 s is the fallback's largest ``options.budget``)."""
DEFAULT_ROTATE_MB = 64.0
DEFAULT_MAX_PAYLOAD = 64 * 1024
"""Largest accepted request payload, bytes (a plan request is ~0.5 KB in JSON)."""
DEFAULT_MAX_REPLY_MB = 8.0
"""Largest plan reply, MiB: 21,300 samples in MessagePack, 7,700 in JSON (77 s at the default
10 ms; the README's 3000-scenario evaluation has a p99 duration of 16.6 s)."""
DEFAULT_LOG_MAX_MB = 1024.0
"""Cap of the log folder, MiB (every ``twinarm-*.mcap`` file in it, earlier runs included)."""
MIN_WORKER_MAX_VM_MB = 512.0
"""Least address-space ceiling (MiB) of a planner process."""
MAX_WORKERS = 256
"""Most planner processes of one instance."""
MAX_EXPRESS_MS = 1000.0
"""Largest express lane bound, ms."""
MIB = 1024 * 1024

_CHUNK = re.compile(r"^[A-Za-z0-9_\-.]+$")


class ConfigError(ValueError):
    """A setting is invalid: the message names it."""


@dataclass(frozen=True)
class ServiceConfig:
    """Everything ``twinarm serve`` needs: the one statement of every setting, its type, its
    bounds (``msgspec.Meta``) and its meaning (the Meta's description). The configuration
    file's schema (:func:`load_config_file`) and the ``twinarm serve`` flags (:data:`FLAGS`,
    ``twinarm.cli._serve``) are derived from it; :meth:`validated` checks the bounds.

    Relations between settings, and what only code can say (a namespace, an address, the
    least reply limit), are checked by :meth:`validated` alone.
    """

    model: Annotated[
        str, Meta(description="model preset (default, paper, dual-iiwa14) or a .json/.toml file")
    ] = "default"
    namespace: Annotated[
        str, Meta(description="key-expression prefix of the queryables, e.g. robots/r1/twinarm")
    ] = DEFAULT_NAMESPACE
    zenoh_config: Annotated[
        Path | None,
        Meta(description="Zenoh configuration file (TLS, authentication, access control, routers)"),
    ] = None
    listen: Annotated[
        tuple[str, ...] | None,
        Meta(description="endpoint to listen on (repeatable; default tcp/127.0.0.1:7447)"),
    ] = None
    connect: Annotated[
        tuple[str, ...], Meta(description="endpoint to connect to (repeatable)")
    ] = ()
    multicast_scouting: Annotated[
        bool, Meta(description="turn Zenoh multicast scouting on (off by default)")
    ] = False
    log: Annotated[bool, Meta(description="write the MCAP log")] = True
    log_dir: Annotated[Path, Meta(description="log folder")] = DEFAULT_LOG_DIR
    scene: Annotated[
        bool,
        Meta(
            description="also log a foxglove.SceneUpdate channel of both arms moving through "
            "every plan (for Foxglove's 3D panel; twinarm.log._scene)"
        ),
    ] = False
    foxglove: Annotated[
        str | None,
        Meta(
            description="serve a live view of every plan to Foxglove on this WebSocket address "
            "[HOST:]PORT (host default 127.0.0.1; needs the 'live' extra)"
        ),
    ] = None
    rotate_mb: Annotated[
        float, Meta(gt=0, le=1e6, description="start a new log file past this size, MiB")
    ] = DEFAULT_ROTATE_MB
    log_max_mb: Annotated[
        float,
        Meta(
            gt=0,
            le=1e9,
            description="cap of the log folder's twinarm-*.mcap files, MiB, earlier runs "
            "included; when reached, logging stops and the service keeps serving, saying so "
            "on stderr; logging resumes by itself when space comes back (the folder under 90% "
            "of the cap, or room on the disk after a failed write)",
        ),
    ] = DEFAULT_LOG_MAX_MB
    log_compression: Annotated[
        Literal["none", "lz4", "zstd"],
        Meta(
            description="MCAP chunk compression of the log (lz4: plans 1.3x smaller in "
            "MessagePack, 1.4x in JSON, for ~0.4 and ~2 ns a byte; zstd: 1.45x and 2.5x "
            "for ~3.4 and 7-13 ns a byte; none)"
        ),
    ] = DEFAULT_COMPRESSION
    log_keep_mb: Annotated[
        float | None,
        Meta(
            gt=0,
            le=1e9,
            description="retention, MiB, off by default: when a log file is finished, delete "
            "the oldest finished twinarm-<start>-<pid>-<index>.mcap files of the folder until "
            "the rest hold at most this much (never the open file, nor a file cut short)",
        ),
    ] = None
    max_reply_mb: Annotated[
        float,
        Meta(
            gt=0,
            le=1e4,
            description="largest plan reply, MiB; a longer motion is refused with REPLY_TOO_LARGE",
        ),
    ] = DEFAULT_MAX_REPLY_MB
    workers: Annotated[
        int,
        Meta(
            ge=0,
            le=MAX_WORKERS,
            description="planner processes (twinarm.service._workers); 0 plans on a thread "
            "of the service",
        ),
    ] = DEFAULT_WORKERS
    max_pending: Annotated[
        int,
        Meta(
            ge=1,
            description="queries waiting for a planner (in either lane, those being planned "
            "not counted) at which new ones get BUSY",
        ),
    ] = DEFAULT_MAX_PENDING
    max_payload: Annotated[int, Meta(ge=1, description="largest request payload, bytes")] = (
        DEFAULT_MAX_PAYLOAD
    )
    express_ms: Annotated[
        float,
        Meta(
            ge=0,
            le=MAX_EXPRESS_MS,
            description="bound, ms, of the express lane's direct attempt before a query is "
            "planned in full (0: no express lane, first in first out; only with workers >= 1)",
        ),
    ] = DEFAULT_EXPRESS_MS
    worker_max_rss_mb: Annotated[
        float,
        Meta(
            gt=0,
            le=1e6,
            description="a planner process whose resident memory passes this, MiB, is "
            "replaced between queries",
        ),
    ] = DEFAULT_WORKER_MAX_RSS_MB
    worker_max_vm_mb: Annotated[
        float,
        Meta(
            ge=0,
            le=1e9,
            description="address space, MiB, of each planner process, the last net under the "
            "planner's own bounds (0: no ceiling)",
        ),
    ] = DEFAULT_WORKER_MAX_VM_MB
    deadline_s: Annotated[
        float,
        Meta(
            gt=0,
            le=1e6,
            description="a query without options.timeout not taken by a planner within this "
            "many seconds of its arrival is answered DEADLINE_EXCEEDED",
        ),
    ] = DEFAULT_DEADLINE_S

    def validated(self) -> ServiceConfig:
        """This configuration, or a :class:`ConfigError` naming the bad setting."""
        check_namespace(self.namespace)
        if self.foxglove is not None:
            from ._live_view import parse_address

            try:
                parse_address(self.foxglove)
            except ValueError as error:
                raise ConfigError(str(error)) from error
        for name, meta in SETTING_BOUNDS.items():
            problem = out_of_bounds(getattr(self, name), meta)
            if problem is not None:
                raise ConfigError(f"{name} must be {problem}, got {getattr(self, name)!r}")
        if self.log_keep_mb is not None and not self.log_keep_mb >= self.rotate_mb:
            raise ConfigError(
                f"log_keep_mb must be at least rotate_mb ({self.rotate_mb:g}), got "
                f"{self.log_keep_mb:g}: retention would delete each file as soon as it is "
                "finished"
            )
        choices = typing.get_args(SETTING_TYPES["log_compression"])
        if self.log_compression not in choices:
            raise ConfigError(
                f"log_compression must be one of {', '.join(choices)}, got {self.log_compression!r}"
            )
        if self.worker_max_vm_mb != 0 and not self.worker_max_vm_mb >= MIN_WORKER_MAX_VM_MB:
            raise ConfigError(
                f"worker_max_vm_mb must be 0 (no ceiling) or at least {MIN_WORKER_MAX_VM_MB:g} "
                f"(a planner process maps ~200 MiB idle), got {self.worker_max_vm_mb}"
            )
        check_max_reply_mb(self.max_reply_mb)
        return self

    @property
    def rotate_bytes(self) -> int:
        """The rotation size in bytes."""
        return int(self.rotate_mb * MIB)

    @property
    def log_max_bytes(self) -> int:
        """The log folder's cap in bytes."""
        return int(self.log_max_mb * MIB)

    @property
    def log_keep_bytes(self) -> int | None:
        """The retention size in bytes (``None``: no retention)."""
        return None if self.log_keep_mb is None else int(self.log_keep_mb * MIB)

    @property
    def max_reply(self) -> int:
        """The plan reply limit in bytes."""
        return int(self.max_reply_mb * MIB)

    @property
    def worker_max_rss(self) -> int:
        """The planner processes' resident memory threshold in bytes."""
        return int(self.worker_max_rss_mb * MIB)

    @property
    def worker_max_vm(self) -> int:
        """The planner processes' address-space ceiling in bytes (0: none)."""
        return int(self.worker_max_vm_mb * MIB)


SETTING_HINTS: dict[str, Any] = typing.get_type_hints(ServiceConfig, include_extras=True)
"""Each setting's annotation: ``Annotated[type, Meta(bounds, description)]``."""
SETTING_TYPES: dict[str, Any] = {
    name: typing.get_args(hint)[0] for name, hint in SETTING_HINTS.items()
}
"""Each setting's type, its :class:`Meta` taken off."""
SETTING_META: dict[str, Meta] = {
    name: typing.get_args(hint)[1] for name, hint in SETTING_HINTS.items()
}
"""Each setting's :class:`Meta`: its description, and its bounds if it has any."""
SETTING_BOUNDS: dict[str, Meta] = {
    name: meta
    for name, meta in SETTING_META.items()
    if any(bound is not None for bound in (meta.ge, meta.gt, meta.le, meta.lt))
}
"""The settings with numeric bounds."""


def out_of_bounds(value: float | None, meta: Meta) -> str | None:
    """What ``value`` must be if it is outside the bounds (``ge``, ``gt``, ``le``) of ``meta``,
    e.g. ``in [0, 256]``, ``in (0, 1e+06]``, ``at least 1`` (``None``: inside, or no value)."""
    if value is None:
        return None
    above = (meta.ge is None or value >= meta.ge) and (meta.gt is None or value > meta.gt)
    if above and (meta.le is None or value <= meta.le):
        return None
    low = f"[{_number(meta.ge)}" if meta.ge is not None else f"({_number(meta.gt)}"
    if meta.le is not None:
        return f"in {low}, {_number(meta.le)}]"
    return f"at least {_number(meta.ge)}" if meta.ge is not None else f"more than {low[1:]}"


def _number(value: float | None) -> str:
    """A bound as a message says it: ``1000000``, ``0.5``."""
    assert value is not None
    return str(int(value)) if float(value).is_integer() else f"{value:g}"


def value_type(kind: Any) -> Any:
    """A setting's type without ``None``: ``float`` of ``float | None``."""
    if typing.get_origin(kind) in (typing.Union, types.UnionType):
        members = [member for member in typing.get_args(kind) if member is not type(None)]
        return members[0] if len(members) == 1 else typing.Union[tuple(members)]  # noqa: UP007
    return kind


def _file_type(hint: Any) -> Any:
    """The type of a setting in a configuration file: paths as strings, sequences as arrays,
    the bounds kept, and absent allowed (``None``: not set)."""
    kind, meta = typing.get_args(hint)
    base = value_type(kind)
    if typing.get_origin(base) is tuple:
        base = list[str]
    elif base is Path:
        base = str
    return Annotated[base, meta] | None


_File = msgspec.defstruct(
    "_File",
    [(name, _file_type(hint), None) for name, hint in SETTING_HINTS.items()],
    forbid_unknown_fields=True,
    kw_only=True,
)
"""The settings a configuration file may hold (all optional), derived from
:class:`ServiceConfig`."""


def check_max_reply_mb(max_reply_mb: float) -> float:
    """``max_reply_mb`` (MiB) if it holds the reply of a plan of 2 samples (the least a motion
    has) in either encoding, else :class:`ConfigError` saying the least that does."""
    from .handler import smallest_reply_limit  # the handler imports this module

    least = smallest_reply_limit()
    if int(max_reply_mb * MIB) < least:
        raise ConfigError(
            f"max_reply_mb {max_reply_mb:g} is too small to hold any plan: a reply of "
            f"2 samples (the shortest motion) takes up to {least} bytes in JSON; give at "
            f"least {math.ceil(least / MIB * 1000) / 1000:g}"
        )
    return max_reply_mb


def load_config_file(path: str | Path, base: ServiceConfig | None = None) -> ServiceConfig:
    """``base`` (default: the defaults) updated with the settings of TOML file ``path``."""
    path = Path(path)
    try:
        settings = msgspec.toml.decode(path.read_bytes(), type=_File)
    except OSError as error:
        raise ConfigError(f"cannot read configuration file {str(path)!r}: {error}") from error
    except msgspec.ValidationError as error:
        raise ConfigError(f"{path.name}: {error}") from error
    except msgspec.DecodeError as error:
        raise ConfigError(f"{path.name}: not valid TOML: {error}") from error
    folder = path.parent
    updates: dict[str, Any] = {}
    for name in SETTING_HINTS:
        value = getattr(settings, name)
        if value is None:
            continue
        if name in ("zenoh_config", "log_dir"):
            value = folder / value
        elif name == "model" and (folder / value).suffix.lower() in (".json", ".toml"):
            value = str(folder / value)
        elif name in ("listen", "connect"):
            value = tuple(value)
        updates[name] = value
    return replace(base or ServiceConfig(), **updates)


def check_namespace(namespace: str) -> str:
    """``namespace`` if it is a plain key expression (no wildcards), else :class:`ConfigError`."""
    chunks = namespace.split("/")
    if not namespace or not all(_CHUNK.match(chunk) for chunk in chunks):
        raise ConfigError(
            f"namespace {namespace!r} must be '/'-separated chunks of letters, digits, "
            "'_', '-' or '.', without wildcards, e.g. 'robots/r1/twinarm'"
        )
    return namespace


__all__ = [
    "DEFAULT_DEADLINE_S",
    "DEFAULT_EXPRESS_MS",
    "DEFAULT_LOG_DIR",
    "DEFAULT_LOG_MAX_MB",
    "DEFAULT_MAX_PAYLOAD",
    "DEFAULT_MAX_PENDING",
    "DEFAULT_MAX_REPLY_MB",
    "DEFAULT_NAMESPACE",
    "DEFAULT_ROTATE_MB",
    "DEFAULT_WORKERS",
    "DEFAULT_WORKER_MAX_RSS_MB",
    "DEFAULT_WORKER_MAX_VM_MB",
    "MAX_EXPRESS_MS",
    "MAX_WORKERS",
    "MIB",
    "MIN_WORKER_MAX_VM_MB",
    "SETTING_BOUNDS",
    "SETTING_HINTS",
    "SETTING_META",
    "SETTING_TYPES",
    "ConfigError",
    "ServiceConfig",
    "check_max_reply_mb",
    "check_namespace",
    "load_config_file",
    "out_of_bounds",
    "value_type",
]
