"""Zenoh session configurations with safe defaults: loopback only, no multicast scouting.

Zenoh's own defaults are not safe for a robot (a peer listens on every interface and announces
itself by multicast), so every configuration built here sets the endpoints and turns multicast
scouting off explicitly. A Zenoh configuration file (TLS, user/password authentication, access
control, router endpoints) is taken as it is, then the explicit endpoints are laid over it.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import zenoh

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
"""Where the service listens and the clients connect by default (loopback only)."""
ENDPOINT_FORM = "<protocol>/<host>:<port>, e.g. tcp/127.0.0.1:7447"
"""What an endpoint looks like, for the messages about a malformed one."""


def zenoh_reason(error: BaseException) -> str:
    """Zenoh's error text without the source location it appends (`` at /home/.../x.rs:12``)."""
    return str(error).split(" at /", 1)[0].strip()


class InvalidEndpoint(ValueError):  # noqa: N818 - the name says what is wrong
    """An endpoint that Zenoh cannot read; the message names it and the form it needs."""


def service_config(
    file: str | Path | None = None,
    listen: Sequence[str] | None = None,
    connect: Sequence[str] = (),
    multicast_scouting: bool = False,
) -> zenoh.Config:
    """The configuration of the service's peer session.

    Args:
        file: a Zenoh configuration file (JSON5/YAML), or ``None``.
        listen: endpoints to listen on; ``None`` keeps the file's, or :data:`DEFAULT_ENDPOINT`
            without a file.
        connect: endpoints to connect to (routers, other peers), added to the file's.
        multicast_scouting: turn multicast scouting on (off unless asked for).
    """
    config = _base(file)
    if file is None:
        config.insert_json5("mode", json.dumps("peer"))
    if listen is not None:
        config.insert_json5("listen/endpoints", json.dumps(list(listen)))
    elif file is None:
        config.insert_json5("listen/endpoints", json.dumps([DEFAULT_ENDPOINT]))
    if connect:
        config.insert_json5("connect/endpoints", json.dumps(list(connect)))
    _scouting(config, multicast_scouting)
    return config


def client_config(
    file: str | Path | None = None,
    connect: Sequence[str] | None = None,
    multicast_scouting: bool = False,
) -> zenoh.Config:
    """The configuration of a client session.

    Without a file the session is a Zenoh ``client`` connecting to ``connect`` (default
    :data:`DEFAULT_ENDPOINT`) and listening nowhere; opening it fails at once when nothing
    listens there. With a file, its mode and endpoints are kept unless ``connect`` is given.
    """
    config = _base(file)
    if file is None:
        config.insert_json5("mode", json.dumps("client"))
        _connect(config, list(connect or [DEFAULT_ENDPOINT]))
    elif connect:
        _connect(config, list(connect))
    _scouting(config, multicast_scouting)
    return config


def _connect(config: zenoh.Config, endpoints: list[str]) -> None:
    """Set the endpoints to connect to; :class:`InvalidEndpoint` names a malformed one."""
    try:
        config.insert_json5("connect/endpoints", json.dumps(endpoints))
    except zenoh.ZError as error:
        for endpoint in endpoints:
            try:
                zenoh.Config().insert_json5("connect/endpoints", json.dumps([endpoint]))
            except zenoh.ZError:
                raise InvalidEndpoint(
                    f"invalid endpoint {endpoint!r}: an endpoint is {ENDPOINT_FORM}"
                ) from error
        raise


def _base(file: str | Path | None) -> zenoh.Config:
    if file is None:
        return zenoh.Config()
    path = Path(file)
    if not path.is_file():
        raise FileNotFoundError(f"Zenoh configuration file {str(path)!r} does not exist")
    return zenoh.Config.from_file(str(path))


def _scouting(config: zenoh.Config, multicast: bool) -> None:
    config.insert_json5("scouting/multicast/enabled", json.dumps(multicast))


__all__ = [
    "DEFAULT_ENDPOINT",
    "ENDPOINT_FORM",
    "InvalidEndpoint",
    "client_config",
    "service_config",
    "zenoh_reason",
]
