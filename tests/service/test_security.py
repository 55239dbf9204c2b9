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
import time
from pathlib import Path

import pytest
import zenoh
from twinarm.clients import PlannerClient, ServiceUnavailable
from twinarm.clients._session import client_config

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


USERS = ("operator", "observer", "twinarm-service")
"""The users of the examples' credentials.txt; twinarm-service is the one instances log in with."""


def write_credentials(folder: Path) -> dict[str, str]:
    passwords = {user: secrets.token_hex(16) for user in USERS}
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


# --- access control that holds: examples/03_secured_service/acl-service.json5 ----------------
#
# The service runs in this process on a session opened with the example file as it is (the
# endpoint laid over it, as ``twinarm serve --zenoh-config ... --listen`` does), so that the
# tests can watch what gets through the access control from inside the service's own Zenoh
# runtime: a subscriber and a liveliness subscriber on ``**``, and a querier on ``**`` that
# matches remote queryables only. A forged declaration the access control let through would
# reach them.

SETTLE_S = 0.5
"""Seconds given to declarations to propagate before checking that none got through."""
SEEN_TIMEOUT_S = 5.0
"""Longest wait (s) for an allowed declaration to be seen."""
QUERY_TIMEOUT_S = 3.0
FORGED_ZID = "f" * 32
"""A forged instance's id (the largest: it does not take the shared keys over when allowed)."""

REFUSED_PLAN_FORMS = (
    "twinarm/plan",
    "twinarm/plan/{zid}",
    "twinarm/plan/*",
    "*/plan",
    "twinarm/**",
    "twinarm/plan/**",
    "twinarm/**/plan",
    "**",
    "twinarm/*",
    "twinarm/pl$*",
    "twinarm/*/{zid}",
    "*/plan/*",
    "*/*",
    "*/**",
    "**/plan",
    "**/plan/**",
)
"""Every way of naming a plan key tried as ``observer``: each one is refused."""
OPERATOR_PLAN_FORMS = ("twinarm/plan", "twinarm/plan/{zid}", "twinarm/plan/*")
"""The plan keys the operator may query (the SDK uses the first two)."""


class ServiceRuntime:
    """The in-process service on the example ACL, with its session's witnesses."""

    def __init__(self, workdir: Path, endpoint: str) -> None:
        from twinarm.clients._session import service_config
        from twinarm.planner import plan
        from twinarm.service._server import PlanningService
        from twinarm.service.config import ServiceConfig

        self.passwords = write_credentials(workdir)
        self.endpoint = endpoint
        self.planned = 0

        def counting_planner(*args, **kwargs):
            self.planned += 1
            return plan(*args, **kwargs)

        self.session = zenoh.open(service_config("acl-service.json5", [endpoint]))
        settings = ServiceConfig(log=False, workers=0, listen=(endpoint,))
        self.service = PlanningService(settings, session=self.session, planner=counting_planner)
        self.service.start()
        self.zid = self.service.zid
        self.samples: list[str] = []
        self.tokens: list[str] = []
        remote = zenoh.Locality.REMOTE
        self.witnesses = [
            self.session.declare_subscriber("**", self._on_sample, allowed_origin=remote),
            self.session.liveliness().declare_subscriber(
                "**", lambda sample: self.tokens.append(str(sample.key_expr))
            ),
        ]
        self.queriers = [  # each forged queryable below includes one of these keys
            self.session.declare_querier(
                key, target=zenoh.QueryTarget.ALL, allowed_destination=remote
            )
            for key in (
                "twinarm/plan",
                f"twinarm/plan/{self.zid}",
                f"twinarm/plan/{FORGED_ZID}",
                "twinarm/model",
            )
        ]

    def remote_queryables(self) -> list[str]:
        """The witness keys that a queryable of another session now serves."""
        return [str(q.key_expr) for q in self.queriers if q.matching_status.matching]

    def _on_sample(self, sample: zenoh.Sample) -> None:
        self.samples.append(f"{sample.kind} {sample.key_expr}")

    def foreign_tokens(self) -> list[str]:
        return [key for key in self.tokens if key != self.service.token_key]

    def login(self, user: str) -> zenoh.Session:
        config = client_settings("usrpwd-client.json5", self.endpoint)
        for key, value in login(user, self.passwords[user]).items():
            config.insert_json5(key, json.dumps(value))
        return zenoh.open(config)

    def close(self) -> None:
        for witness in self.witnesses + self.queriers:
            witness.undeclare()
        self.service.stop()
        self.session.close()


@pytest.fixture
def runtime(workdir: Path, endpoint: str):
    runtime = ServiceRuntime(workdir, endpoint)
    yield runtime
    runtime.close()


def replies(session: zenoh.Session, key: str) -> list[zenoh.Reply]:
    from sample_requests import SAMPLE_GOAL, SAMPLE_START

    request = json.dumps({"start": SAMPLE_START, "goal": SAMPLE_GOAL})
    return list(session.get(key, payload=request, timeout=QUERY_TIMEOUT_S))


def genuine_plans(runtime: ServiceRuntime, answers: list[zenoh.Reply]) -> int:
    """How many of ``answers`` are plans from the service itself."""
    return sum(
        reply.ok is not None
        and str(reply.replier_id.zid) == runtime.zid
        and "trajectory" in json.loads(reply.ok.payload.to_bytes())
        for reply in answers
    )


def test_observer_is_refused_plans_under_every_wildcard_form(runtime: ServiceRuntime) -> None:
    operator, observer = runtime.login("operator"), runtime.login("observer")
    try:
        got = {
            form: len(replies(observer, form.format(zid=runtime.zid)))
            for form in REFUSED_PLAN_FORMS
        }
        assert got == dict.fromkeys(REFUSED_PLAN_FORMS, 0)
        assert runtime.planned == 0  # refused at the door: none of them was planned
        for key in ("twinarm/model", f"twinarm/model/{runtime.zid}"):
            (model,) = replies(observer, key)
            assert json.loads(model.ok.payload.to_bytes())["name"] == "dual-iiwa14"
        for form in OPERATOR_PLAN_FORMS:
            assert genuine_plans(runtime, replies(operator, form.format(zid=runtime.zid))) == 1
        assert runtime.planned == len(OPERATOR_PLAN_FORMS)
        wildcards = [form for form in REFUSED_PLAN_FORMS if form not in OPERATOR_PLAN_FORMS]
        assert [form for form in wildcards if replies(operator, form)] == []  # deny by default
    finally:
        operator.close()
        observer.close()


def test_inverse_kinematics_is_the_operators_alone(runtime: ServiceRuntime) -> None:
    """``<ns>/ik`` follows the plan rules: the operator is answered by the service on both ik
    keys, the observer on neither (nor through a wildcard)."""
    operator, observer = runtime.login("operator"), runtime.login("observer")
    keys = ("twinarm/ik", f"twinarm/ik/{runtime.zid}")
    try:
        for key in (*keys, "twinarm/ik/*", "twinarm/**", "*/ik"):
            assert replies(observer, key) == [], key
        for key in keys:
            answers = replies(operator, key)  # a plan's payload: refused as an ik request
            assert [str(reply.replier_id.zid) for reply in answers] == [runtime.zid], key
            assert answers[0].err is not None
            assert json.loads(answers[0].err.payload.to_bytes())["code"] == "INVALID_INPUT"
    finally:
        operator.close()
        observer.close()


FORGED_QUERYABLES = (
    "twinarm/plan",
    "twinarm/plan/{zid}",
    "twinarm/plan/" + FORGED_ZID,
    "twinarm/plan/*",
    "twinarm/model",
    "twinarm/**",
    "*/plan",
    "**",
)
FORGED_TOKENS = (
    "twinarm/instances/" + FORGED_ZID,
    "twinarm/instances/{zid}",
    "twinarm/instances/*",
    "twinarm/instances/x/y",
    "twinarm/**",
    "**",
)
FORGED_PUTS = ("twinarm/plan", "twinarm/plan/{zid}", "twinarm/instances/" + FORGED_ZID, "twinarm/x")


def forge(session: zenoh.Session, zid: str) -> list:
    """Pose as the service in every form above; returns the declared entities."""

    def answer(query: zenoh.Query) -> None:
        with query:
            query.reply(query.key_expr, b'{"forged": true}')

    entities = [session.declare_queryable(key.format(zid=zid), answer) for key in FORGED_QUERYABLES]
    liveliness = session.liveliness()
    entities += [liveliness.declare_token(key.format(zid=zid)) for key in FORGED_TOKENS]
    for key in FORGED_PUTS:
        session.put(key.format(zid=zid), b"forged")
        session.delete(key.format(zid=zid))
    return entities


@pytest.mark.parametrize("user", ["observer", "operator"])
def test_nobody_but_the_service_may_pose_as_the_service(runtime: ServiceRuntime, user) -> None:
    forger, operator = runtime.login(user), runtime.login("operator")
    try:
        entities = forge(forger, runtime.zid)
        time.sleep(SETTLE_S)
        assert runtime.samples == []
        assert runtime.foreign_tokens() == []
        assert runtime.remote_queryables() == []
        assert runtime.service.serves_shared_keys
        for key in ("twinarm/plan", f"twinarm/plan/{runtime.zid}"):
            answers = replies(operator, key)
            assert (len(answers), genuine_plans(runtime, answers)) == (1, 1)
        assert replies(operator, f"twinarm/plan/{FORGED_ZID}") == []
        with PlannerClient(session=operator, timeout=QUERY_TIMEOUT_S) as client:
            deadline = time.monotonic() + SEEN_TIMEOUT_S
            while not client.instances and time.monotonic() < deadline:
                time.sleep(0.02)
            time.sleep(SETTLE_S)  # for a forged token to come after the real one
            assert client.instances == [runtime.zid]
        for entity in entities:
            entity.undeclare()
    finally:
        forger.close()
        operator.close()


def test_the_service_identity_may_serve_beside_it(runtime: ServiceRuntime) -> None:
    """The control: another instance, logged in as twinarm-service, declares its token and
    queryable, and the witnesses and the operator see them."""
    instance, operator = runtime.login("twinarm-service"), runtime.login("operator")
    try:
        token = instance.liveliness().declare_token(f"twinarm/instances/{FORGED_ZID}")
        queryable = instance.declare_queryable(
            f"twinarm/plan/{FORGED_ZID}", lambda query: query.reply(query.key_expr, b"{}")
        )
        deadline = time.monotonic() + SEEN_TIMEOUT_S  # the queryable and the token, each
        while not (runtime.remote_queryables() and runtime.foreign_tokens()):
            if time.monotonic() > deadline:
                break
            time.sleep(0.02)
        assert runtime.remote_queryables() == [f"twinarm/plan/{FORGED_ZID}"]
        assert runtime.foreign_tokens() == [f"twinarm/instances/{FORGED_ZID}"]
        (reply,) = replies(operator, f"twinarm/plan/{FORGED_ZID}")
        assert str(reply.replier_id.zid) == str(instance.zid())
        queryable.undeclare()
        token.undeclare()
    finally:
        instance.close()
        operator.close()


def instance_file(folder: Path, router: str, password: str) -> Path:
    """A Zenoh file for an instance behind ``router``: client mode, logging in as
    twinarm-service."""
    path = folder / "instance.json5"
    usrpwd = {"user": "twinarm-service", "password": password}
    path.write_text(
        json.dumps(
            {
                "mode": "client",
                "connect": {"endpoints": [router]},
                "scouting": {"multicast": {"enabled": False}},
                "transport": {"auth": {"usrpwd": usrpwd}},
            }
        )
    )
    return path


def test_two_instances_behind_a_router_holding_the_rules(workdir: Path, endpoint: str) -> None:
    """The set-up docs/security.md gives for several instances: the example's rules in a Zenoh
    router, the instances connecting to it in client mode as twinarm-service."""
    from sample_requests import SAMPLE_GOAL, SAMPLE_START
    from twinarm.service._server import PlanningService
    from twinarm.service.config import ServiceConfig

    passwords = write_credentials(workdir)
    router_config = zenoh.Config.from_file("acl-service.json5")
    router_config.insert_json5("mode", '"router"')
    router_config.insert_json5("listen/endpoints", json.dumps([endpoint]))
    file = instance_file(workdir, endpoint, passwords["twinarm-service"])
    settings = ServiceConfig(log=False, workers=0, zenoh_config=file)
    operator = client_settings(
        "usrpwd-client.json5", endpoint, **login("operator", passwords["operator"])
    )
    observer = client_settings(
        "usrpwd-client.json5", endpoint, **login("observer", passwords["observer"])
    )
    with (
        zenoh.open(router_config),
        PlanningService(settings) as first,
        PlanningService(settings) as second,
    ):
        with PlannerClient(config=operator, timeout=QUERY_TIMEOUT_S) as client:
            deadline = time.monotonic() + SEEN_TIMEOUT_S
            while len(client.instances) < 2 and time.monotonic() < deadline:
                time.sleep(0.02)
            assert client.instances == sorted([first.zid, second.zid])
            ids = [client.plan(SAMPLE_START, SAMPLE_GOAL, id=f"r{i}").id for i in range(4)]
            assert ids == ["r0", "r1", "r2", "r3"]
        with PlannerClient(config=observer, timeout=QUERY_TIMEOUT_S) as client:
            assert client.model().name == "dual-iiwa14"
            with pytest.raises(ServiceUnavailable):
                client.plan(SAMPLE_START, SAMPLE_GOAL)
        with zenoh.open(observer) as session:
            wildcards = ("**", "twinarm/**", "*/plan")
            assert [len(replies(session, key)) for key in wildcards] == [0, 0, 0]
