"""Fixtures for the service and client tests: real Zenoh sessions on loopback, real log files.

Every session uses an explicit ``tcp/127.0.0.1:<free port>`` endpoint and no multicast
scouting. Waits are bounded: a service that does not come up fails the test within seconds.
A folder's ``conftest.py`` imports the fixtures its tests use (a test here is marked
``network`` by the root conftest).
"""

from __future__ import annotations

import os
import selectors
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

__all__ = [
    "EXIT_TIMEOUT_S",
    "STARTUP_TIMEOUT_S",
    "ServiceProcess",
    "client_factory",
    "endpoint",
    "free_port",
    "service_process",
    "start_service",
    "zenoh_router",
]

STARTUP_TIMEOUT_S = 15.0
"""Longest wait (s) for a service subprocess to print its ready line."""
EXIT_TIMEOUT_S = 5.0
"""Longest wait (s) for a service subprocess to exit after a signal."""


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@pytest.fixture
def endpoint() -> str:
    """A fresh loopback endpoint ``tcp/127.0.0.1:<port>``."""
    return f"tcp/127.0.0.1:{free_port()}"


@pytest.fixture
def start_service(tmp_path: Path, endpoint: str) -> Iterator[Callable[..., Any]]:
    """Start in-process services (``PlanningService``) on ``endpoint``; all stopped after.

    They plan on a thread of the test's process (``workers=0``) unless ``workers`` is given:
    starting planner processes takes a second or two."""
    from twinarm.service._server import PlanningService
    from twinarm.service.config import ServiceConfig

    started: list[PlanningService] = []

    def start(planner: Callable[..., Any] | None = None, **settings: Any) -> PlanningService:
        settings.setdefault("listen", (endpoint,))
        settings.setdefault("log_dir", tmp_path / "logs")
        settings.setdefault("workers", 0)
        service = PlanningService(ServiceConfig(**settings), planner=planner).start()
        started.append(service)
        return service

    yield start
    for service in started:
        service.stop()


@pytest.fixture
def client_factory(endpoint: str) -> Iterator[Callable[..., Any]]:
    """Open ``PlannerClient`` objects connected to ``endpoint``; all closed after."""
    from twinarm.clients import PlannerClient

    opened: list[PlannerClient] = []

    def connect(**options: Any) -> PlannerClient:
        options.setdefault("connect", [endpoint])
        options.setdefault("timeout", 5.0)
        client = PlannerClient(**options)
        opened.append(client)
        return client

    yield connect
    for client in opened:
        client.close()


def _limit_file_size(size: int) -> Callable[[], None]:
    """A ``preexec_fn`` that caps the size of any file the child writes at ``size`` bytes: a
    write past it fails with EFBIG, as on a full disk (Python ignores SIGXFSZ)."""
    import resource

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))

    return limit


class ServiceProcess:
    """``twinarm serve`` in a subprocess, with its ready line and its stderr."""

    def __init__(self, args: list[str], cwd: Path, file_size_limit: int | None = None) -> None:
        self.args = args
        self.process = subprocess.Popen(
            [sys.executable, "-m", "twinarm.cli.main", "serve", *args],
            cwd=cwd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
            preexec_fn=None if file_size_limit is None else _limit_file_size(file_size_limit),
        )
        self.ready_line = self._read_ready_line()

    def _read_ready_line(self) -> str:
        assert self.process.stderr is not None
        selector = selectors.DefaultSelector()
        selector.register(self.process.stderr, selectors.EVENT_READ)
        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        line = b""
        while time.monotonic() < deadline:
            if selector.select(timeout=0.1):
                line = self.process.stderr.readline()
                if not line or b" serving model " in line:
                    break
        selector.close()
        if b" serving model " not in line:
            self.process.kill()
            _, err = self.process.communicate(timeout=EXIT_TIMEOUT_S)
            raise AssertionError(f"service did not start: {(line + err).decode()!r}")
        return line.decode().strip()

    def stop(self, sig: int = signal.SIGTERM) -> tuple[int, float, str]:
        """Send ``sig``; returns the exit status, the seconds it took, and the rest of stderr."""
        began = time.monotonic()
        self.process.send_signal(sig)
        try:
            _, err = self.process.communicate(timeout=EXIT_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self.process.kill()
            _, err = self.process.communicate(timeout=EXIT_TIMEOUT_S)
            raise AssertionError(f"service did not exit within {EXIT_TIMEOUT_S} s") from None
        return self.process.returncode, time.monotonic() - began, err.decode()


@pytest.fixture
def service_process(tmp_path: Path) -> Iterator[Callable[..., ServiceProcess]]:
    """Start ``twinarm serve`` subprocesses; any still running after the test is killed."""
    running: list[ServiceProcess] = []

    def start(*args: str, file_size_limit: int | None = None) -> ServiceProcess:
        service = ServiceProcess(list(args), tmp_path, file_size_limit)
        running.append(service)
        return service

    yield start
    for service in running:
        if service.process.poll() is None:
            service.process.kill()
            service.process.communicate(timeout=EXIT_TIMEOUT_S)


@pytest.fixture
def zenoh_router() -> Iterator[str]:
    """A Zenoh router (zenoh-python in ``router`` mode) listening on a free loopback port;
    yields its endpoint."""
    import json

    import zenoh

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("router"))
    config.insert_json5("listen/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    with zenoh.open(config):
        yield endpoint
