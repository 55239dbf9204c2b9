"""``trusted_instances``: a client given the session ids of the real instances uses only them and
accepts only their replies. Against a real service and a real forged instance on loopback: a
session that declares its own liveliness token and queryables on its own plan key, on the real
instance's plan key and on the shared key, and answers each query with a real plan relabelled."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator

import pytest
import zenoh
from twinarm.clients import PlannerClient, ServiceUnavailable
from twinarm.schemas._codec import JSON

pytestmark = pytest.mark.network

FORGED_ID = "forged"
"""The request id the forged instance's replies carry."""
FORGER_ZID = "f" * 32
"""The forged instance's session id: the largest there is, so that the real instance keeps the
shared key (the smallest id up serves it) and every test sees the same replies."""
SEEN_TIMEOUT_S = 5.0
"""Longest wait (s) for a client to see a token, or the forger to be asked."""
PLANS = 6


def client_session_config(endpoint: str, zid: str | None = None) -> zenoh.Config:
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    if zid is not None:
        config.insert_json5("id", json.dumps(zid))
    return config


class ForgedInstance:
    """A session posing as a twinarm instance (see the module's docstring)."""

    def __init__(self, endpoint: str, real_zid: str) -> None:
        from sample_requests import SAMPLE_GOAL, SAMPLE_START

        self.session = zenoh.open(client_session_config(endpoint, FORGER_ZID))
        self.zid = str(self.session.zid())
        request = json.dumps({"id": FORGED_ID, "start": SAMPLE_START, "goal": SAMPLE_GOAL})
        (reply,) = self.session.get(f"twinarm/plan/{real_zid}", payload=request, timeout=5)
        self.reply = reply.ok.payload.to_bytes()  # a real plan whose id says "forged"
        self.asked = 0
        self._lock = threading.Lock()
        keys = ("twinarm/plan", f"twinarm/plan/{self.zid}", f"twinarm/plan/{real_zid}")
        self.entities = [self.session.declare_queryable(key, self._answer) for key in keys]
        self.entities.append(self.session.liveliness().declare_token(self.token))

    @property
    def token(self) -> str:
        return f"twinarm/instances/{self.zid}"

    def _answer(self, query: zenoh.Query) -> None:
        with self._lock:
            self.asked += 1
        with query:
            query.reply(query.key_expr, self.reply, encoding=zenoh.Encoding(JSON))

    def wait_asked(self, count: int) -> int:
        deadline = time.monotonic() + SEEN_TIMEOUT_S
        while self.asked < count and time.monotonic() < deadline:
            time.sleep(0.01)
        return self.asked

    def close(self) -> None:
        for entity in self.entities:
            entity.undeclare()
        self.session.close()


@pytest.fixture
def real_and_forged(start_service, endpoint) -> Iterator[tuple[str, ForgedInstance]]:
    service = start_service()
    forger = ForgedInstance(endpoint, service.zid)
    yield service.zid, forger
    forger.close()


def wait_until(condition) -> None:
    deadline = time.monotonic() + SEEN_TIMEOUT_S
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert condition()


def plan_ids(client: PlannerClient) -> list[str | None]:
    from sample_requests import SAMPLE_GOAL, SAMPLE_START

    return [client.plan(SAMPLE_START, SAMPLE_GOAL, id=f"p{index}").id for index in range(PLANS)]


def test_a_client_that_trusts_every_instance_gets_forged_plans(
    real_and_forged, client_factory
) -> None:
    real, forger = real_and_forged
    client = client_factory()
    wait_until(lambda: client.instances == sorted([real, forger.zid]))
    ids = plan_ids(client)
    assert ids.count(FORGED_ID) >= PLANS // 2  # every query to the forger's own key at least


def test_a_client_trusting_the_real_instance_uses_it_and_ignores_the_forged_one(
    real_and_forged, client_factory
) -> None:
    real, forger = real_and_forged
    client = client_factory(trusted_instances=[real])
    wait_until(lambda: client.untrusted_instances == [forger.zid])
    assert client.instances == [real]
    assert plan_ids(client) == [f"p{index}" for index in range(PLANS)]
    # the forger's queryable on the real instance's key was asked every query, and answered
    assert forger.wait_asked(PLANS) == PLANS


def test_only_untrusted_replies_raise_naming_the_repliers(real_and_forged, client_factory) -> None:
    real, forger = real_and_forged
    elsewhere = "abc123"  # an id that no session here has
    client = client_factory(trusted_instances=[elsewhere])
    wait_until(lambda: client.untrusted_instances == sorted([real, forger.zid]))
    assert client.instances == []
    with pytest.raises(ServiceUnavailable) as error:
        plan_ids(client)
    repliers = ", ".join(sorted([real, forger.zid]))
    assert error.value.message == (
        "no reply from twinarm/plan: a twinarm service is up under 'twinarm' (its liveliness "
        f"token is seen) but this query got no reply; 2 replies ignored from sessions not in "
        f"trusted_instances: {repliers}; instance tokens seen but not trusted: {repliers}"
    )


@pytest.mark.parametrize(
    ("ids", "message"),
    [
        ([], "trusted_instances is empty"),
        ("abc", "trusted_instances must be a list of session ids, got the text 'abc'"),
        (["0abc"], "trusted_instances holds '0abc': a Zenoh session id is 1 to 32 hex digits"),
        (["abc", "xyz", "1" * 33], "trusted_instances holds '" + "1" * 33 + "', 'xyz': a Zenoh"),
    ],
)
def test_malformed_trusted_ids_are_refused_before_any_session(ids, message) -> None:
    with pytest.raises(ValueError) as error:
        PlannerClient(trusted_instances=ids, connect=["tcp/127.0.0.1:1"])
    assert str(error.value).startswith(message)


def test_trusted_ids_are_taken_in_any_case(start_service, client_factory) -> None:
    service = start_service()
    client = client_factory(trusted_instances=[service.zid.upper()])
    assert client.trusted_instances == frozenset([service.zid])
    wait_until(lambda: client.instances == [service.zid])
    assert client.model().name == "dual-iiwa14"


def test_a_wildcard_token_names_no_instance(start_service, client_factory, endpoint) -> None:
    service = start_service()
    with zenoh.open(client_session_config(endpoint)) as session:
        tokens = [
            session.liveliness().declare_token(key)
            for key in ("twinarm/instances/*", "twinarm/instances/**", "twinarm/instances/a$*")
        ]
        client = client_factory()

        def tokens_up() -> int:
            seen = client._session.liveliness().get("twinarm/instances/*", timeout=SEEN_TIMEOUT_S)
            return len([reply for reply in seen if reply.ok is not None])

        wait_until(lambda: tokens_up() == 1 + len(tokens))
        wait_until(lambda: client.instances == [service.zid])
        time.sleep(0.2)  # the wildcard tokens came with the real one: still left out
        assert client.instances == [service.zid]
        assert client.model().name == "dual-iiwa14"
        for token in tokens:
            token.undeclare()
