"""A service that plans only for clients that log in: Zenoh user/password authentication.

Run ``python examples/03_secured_service/serve_with_a_password.py``. In a throw-away folder it
writes a ``credentials.txt`` with a random password for the user ``operator``, starts
``twinarm serve --zenoh-config usrpwd-service.json5`` there on a free loopback port, asks for
the model with that password through ``usrpwd-client.json5``, is refused with a wrong one, and
stops the service. docs/security.md shows the same by hand, and TLS and access control.
"""

from __future__ import annotations

import json
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

import zenoh
from twinarm.clients import PlannerClient, ServiceUnavailable

HERE = Path(__file__).resolve().parent
READY_MARK = " serving model "
"""Part of the line ``twinarm serve`` prints on stderr when it is up."""


def free_endpoint() -> str:
    """A loopback TCP endpoint whose port was free a moment ago."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{probe.getsockname()[1]}"


def client(folder: Path, endpoint: str, password: str) -> zenoh.Config:
    """``usrpwd-client.json5`` aimed at ``endpoint``, logging in as operator with ``password``."""
    config = zenoh.Config.from_file(str(folder / "usrpwd-client.json5"))
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("transport/auth/usrpwd/password", json.dumps(password))
    return config


def main() -> int:
    folder = Path(tempfile.mkdtemp(prefix="twinarm-secured-"))
    for name in ("usrpwd-service.json5", "usrpwd-client.json5"):
        shutil.copy2(HERE / name, folder / name)
    password = secrets.token_hex(16)
    (folder / "credentials.txt").write_text(f"operator:{password}\n")
    endpoint = free_endpoint()
    command = ["serve", "--zenoh-config", "usrpwd-service.json5", "--listen", endpoint, "--no-log"]
    service = subprocess.Popen(
        [sys.executable, "-m", "twinarm.cli.main", *command],
        cwd=folder,  # Zenoh reads credentials.txt from the working directory
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert service.stderr is not None
        ready = service.stderr.readline()
        if READY_MARK not in ready:
            print(f"the service did not start: {ready.strip()}")
            return 1
        print(f"twinarm {' '.join(command)}")
        with PlannerClient(config=client(folder, endpoint, password), timeout=5) as allowed:
            print(f"operator with the password: model {allowed.model().name!r}")
        try:
            PlannerClient(config=client(folder, endpoint, "wrong"), timeout=3)
        except ServiceUnavailable as error:
            print(f"operator with a wrong password: refused ({error.code})")
        else:
            print("operator with a wrong password: served (it should not be)")
            return 1
    finally:
        service.send_signal(signal.SIGINT)
        service.communicate(timeout=10)
        shutil.rmtree(folder)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
