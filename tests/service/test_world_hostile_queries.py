"""Malformed world fields (obstacles, held objects) through a real service on loopback: each gets
``INVALID_INPUT`` naming its field path (in the message, and as ``detail["path"]``), never
``INTERNAL``, and the service keeps serving.

These need the version 2 planner and contract (``obstacles`` and ``held`` in a plan request).
"""

from __future__ import annotations

import re

import pytest
from hostile_queries import MSGPACK, WORLD_MALFORMED, fuzz_world_queries, request, sphere
from twinarm.schemas import codes
from twinarm.schemas._codec import codec, resolve_encoding

WORLD_FUZZ_SEED = 20261219
WORLD_FUZZ_COUNT = 400
"""Fuzzed world queries per run."""


def answer_of(raw) -> tuple[str | None, dict]:
    """The code (``None`` for a plan reply) and the decoded answer."""
    encoding = resolve_encoding(raw.encoding, raw.payload)
    value = codec(encoding).decode_untyped(raw.payload)
    return (None if raw.ok else value["code"]), value


@pytest.fixture(scope="module")
def service_and_client(tmp_path_factory):
    """One in-process service (no log) and one client for the whole module."""
    from loopback import free_port
    from twinarm.clients import PlannerClient
    from twinarm.service._server import PlanningService
    from twinarm.service.config import ServiceConfig

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    config = ServiceConfig(listen=(endpoint,), log=False, workers=0)
    service = PlanningService(config).start()
    client = PlannerClient(connect=[endpoint], timeout=30.0)
    yield service, client
    client.close()
    service.stop()


@pytest.mark.network
@pytest.mark.parametrize("query", WORLD_MALFORMED, ids=[q.name for q in WORLD_MALFORMED])
def test_a_malformed_world_field_is_invalid_input_naming_its_path(service_and_client, query):
    _, client = service_and_client
    code, answer = answer_of(client.request("plan", query.payload, query.declared))
    assert code == codes.INVALID_INPUT, answer
    assert names_path(answer["message"], query.path, query.exact), answer["message"]
    path = answer["detail"].get("path", "")
    assert path == query.path if query.exact else path.startswith(query.path), answer["detail"]
    assert client.model().name == "dual-iiwa14"  # still serving


def names_path(message: str, path: str, exact: bool) -> bool:
    """Whether ``message`` names ``path`` (quoted or not; ``exact``: not a path inside it; the
    top-level field may be named without its ``$.``)."""
    after = r"(?![\w.\[])" if exact else ""
    return any(
        re.search(rf"(?<![\w.\]]){re.escape(name)}{after}", message)
        for name in (path, path.removeprefix("$."))
    )


@pytest.mark.network
def test_the_contracts_largest_obstacle_list_is_accepted(service_and_client):
    """256 obstacles, far above the arms: planned (or refused for the motion, never for the
    input)."""
    _, client = service_and_client
    shapes = [sphere(f"s{k}", center=(0.1 * (k % 16), 0.1 * (k // 16), 5.0)) for k in range(256)]
    payload = codec(MSGPACK).encode(request(schema_version=2, obstacles=shapes))
    assert len(payload) <= 64 * 1024
    code, answer = answer_of(client.request("plan", payload, MSGPACK))
    assert code is None or code not in {codes.INVALID_INPUT, codes.INTERNAL}, answer


@pytest.mark.network
@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_fuzzed_world_fields_all_get_a_coded_answer(service_and_client):
    _, client = service_and_client
    answers = [
        answer_of(client.request("plan", payload, encoding))[0]
        for payload, encoding in fuzz_world_queries(WORLD_FUZZ_SEED, WORLD_FUZZ_COUNT)
    ]
    assert codes.INTERNAL not in answers
    assert set(answers) <= {None, *codes.CODES}
    assert codes.INVALID_INPUT in answers
    assert client.plan(request()["start"], request()["goal"], id="after").id == "after"
