"""The security set-ups of docs/security.md, each with `twinarm serve --zenoh-config FILE`: the
example files of examples/03_secured_service/ as they are (only the endpoint's port is changed, by
``--listen`` and ``--connect``), an allowed client served, a denied one refused with an error
that says what most likely happened.

Credentials and the throw-away CA are made in a temporary folder at test time; no key or
password is committed.
"""

from __future__ import annotations

import json
import secrets
import shutil
import subprocess
from pathlib import Path

import pytest
import zenoh
from twinarm.clients import PlannerClient, ServiceUnavailable
from twinarm.clients.session import client_config

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "03_secured_service"
CA_SCRIPT_TIMEOUT_S = 60


@pytest.fixture
def workdir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The examples copied into the service's working directory (also this test's: Zenoh takes
    relative paths from the working directory)."""
    for path in filter(Path.is_file, EXAMPLES.iterdir()):
        shutil.copy2(path, tmp_path / path.name)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def write_credentials(folder: Path) -> dict[str, str]:
    passwords = {user: secrets.token_hex(16) for user in ("operator", "observer")}
    (folder / "credentials.txt").write_text(
        "".join(f"{user}:{password}\n" for user, password in passwords.items())
    )
    return passwords


def client_settings(file: str, endpoint: str, **values: str) -> zenoh.Config:
    """The example client file ``file`` aimed at ``endpoint``, with ``values`` set
    (``transport/auth/usrpwd/password``...)."""
    config = client_config(file, [endpoint])
    for key, value in values.items():
        config.insert_json5(key, json.dumps(value))
    return config


def login(user: str, password: str) -> dict[str, str]:
    return {"transport/auth/usrpwd/user": user, "transport/auth/usrpwd/password": password}


def refused_session(config: zenoh.Config) -> str:
    with pytest.raises(ServiceUnavailable) as error:
        PlannerClient(config=config, timeout=3)
    return error.value.message


SESSION_REFUSED = (
    ". Most likely nothing listens at {endpoint}, or the peer refused this session: a "
    "user/password it does not know, a TLS certificate it does not trust (or one that does not "
    "name its host), or another protocol than its own (tcp/ against tls/)"
)


def test_user_and_password(service_process, workdir: Path, endpoint: str) -> None:
    passwords = write_credentials(workdir)
    service = service_process(
        "--zenoh-config", "usrpwd-service.json5", "--listen", endpoint, "--no-log"
    )
    config = client_settings(
        "usrpwd-client.json5", endpoint, **login("operator", passwords["operator"])
    )
    with PlannerClient(config=config, timeout=5) as client:
        assert client.model().name == "dual-iiwa14"
    for denied in (login("operator", "change-me"), login("intruder", passwords["operator"]), {}):
        config = (
            client_config(None, [endpoint])
            if not denied
            else client_settings("usrpwd-client.json5", endpoint, **denied)
        )
        message = refused_session(config)
        assert message.startswith(
            "cannot reach a Zenoh peer for the planning service: Unable "
            f"to connect to any of [Single({endpoint})]. Most"
        )
        assert message.endswith(SESSION_REFUSED.format(endpoint=endpoint))
    assert service.stop()[0] == 0


def make_throwaway_ca(folder: Path) -> None:
    done = subprocess.run(
        ["sh", str(folder / "make_throwaway_ca.sh"), str(folder / "tls")],
        capture_output=True,
        text=True,
        timeout=CA_SCRIPT_TIMEOUT_S,
    )
    assert done.returncode == 0, done.stderr


@pytest.mark.skipif(shutil.which("openssl") is None, reason="the CA script needs openssl")
def test_tls(service_process, workdir: Path, endpoint: str, tmp_path_factory) -> None:
    make_throwaway_ca(workdir)
    other = tmp_path_factory.mktemp("other-ca")
    shutil.copy2(EXAMPLES / "make_throwaway_ca.sh", other)
    make_throwaway_ca(other)
    assert not {"ca.pem", "ca.key", "service.pem", "service.key"} - {
        p.name for p in (workdir / "tls").iterdir()
    }
    tls = endpoint.replace("tcp/", "tls/")
    service = service_process("--zenoh-config", "tls-service.json5", "--listen", tls, "--no-log")
    with PlannerClient(config=client_settings("tls-client.json5", tls), timeout=5) as client:
        assert client.model().name == "dual-iiwa14"
    untrusting = client_settings(
        "tls-client.json5",
        tls,
        **{"transport/link/tls/root_ca_certificate": str(other / "tls" / "ca.pem")},
    )
    plain = client_config(None, [endpoint])  # tcp/ to the tls/ port
    for denied, where in ((untrusting, tls), (plain, endpoint)):
        message = refused_session(denied)
        assert message.endswith(SESSION_REFUSED.format(endpoint=where))
    assert service.stop()[0] == 0


def test_an_access_control_rule_denying_plan(service_process, workdir: Path, endpoint: str) -> None:
    from sample_requests import SAMPLE_GOAL, SAMPLE_START

    passwords = write_credentials(workdir)
    service = service_process(
        "--zenoh-config", "acl-service.json5", "--listen", endpoint, "--no-log"
    )
    operator = client_settings(
        "usrpwd-client.json5", endpoint, **login("operator", passwords["operator"])
    )
    with PlannerClient(config=operator, timeout=5) as client:
        assert client.plan(SAMPLE_START, SAMPLE_GOAL, id="allowed").id == "allowed"
    observer = client_settings(
        "usrpwd-client.json5", endpoint, **login("observer", passwords["observer"])
    )
    with PlannerClient(config=observer, timeout=5) as client:
        assert client.model().name == "dual-iiwa14"  # the rule leaves the model alone
        with pytest.raises(ServiceUnavailable) as error:
            client.plan(SAMPLE_START, SAMPLE_GOAL)
    assert error.value.message == (
        "no reply from twinarm/plan: a twinarm service is up under 'twinarm' (its liveliness "
        "token is seen) but this query got no reply: access control most likely denies it to "
        "this client"
    )
    assert service.stop()[0] == 0


def test_the_command_line_says_why_it_was_refused(
    service_process, workdir: Path, endpoint: str, capsys
) -> None:
    from twinarm.cli.main import EXIT_UNAVAILABLE, EXIT_USAGE, main

    write_credentials(workdir)
    service_process("--zenoh-config", "usrpwd-service.json5", "--listen", endpoint, "--no-log")
    status = main(["model", "--zenoh-config", "usrpwd-client.json5", "-e", endpoint])
    err = capsys.readouterr().err
    assert status == EXIT_UNAVAILABLE, err
    assert err.endswith(SESSION_REFUSED.format(endpoint=endpoint) + "; see usrpwd-client.json5\n")
    assert main(["model", "--zenoh-config", "missing.json5", "-e", endpoint]) == EXIT_USAGE
    assert capsys.readouterr().err == (
        "twinarm model: Zenoh configuration file 'missing.json5' does not exist\n"
    )
