"""The client SDK against a real service on loopback."""

from __future__ import annotations

import json
import subprocess
import sys

import msgspec
import numpy as np
import pytest
import zenoh
from twinarm.clients import PlannerClient, PlannerError, ServiceUnavailable
from twinarm.planner import PlanningError, preset
from twinarm.planner._errors import OUT_OF_LIMITS
from twinarm.schemas import messages

pytestmark = pytest.mark.network

ZEROS = [0.0] * 14


def refusing_planner(model, start, goal, options, deadline=None, **world) -> None:
    raise PlanningError(
        OUT_OF_LIMITS,
        f"goal: {model.joint_names[3]} = {goal[3]} rad is below its lower limit",
        {"field": "goal", "joint": 3},
    )


def test_nothing_listening_raises_service_unavailable_at_once(endpoint) -> None:
    with pytest.raises(ServiceUnavailable) as error:
        PlannerClient(connect=[endpoint], timeout=5)
    assert error.value.code == "UNAVAILABLE"
    assert error.value.message.startswith(
        "cannot reach a Zenoh peer for the planning service: Unable to connect to any of"
    )
    assert " at /" not in error.value.message


def test_no_service_on_the_namespace_raises_service_unavailable(
    start_service, client_factory
) -> None:
    start_service()
    client = client_factory(namespace="elsewhere", timeout=2)
    with pytest.raises(ServiceUnavailable) as error:
        client.model()
    assert str(error.value) == (
        "UNAVAILABLE: no reply from elsewhere/model: no twinarm service serves this namespace "
        "at the configured endpoints, or access control denies the query (timeout 2 s)"
    )


def test_an_error_reply_raises_with_the_services_code(start_service, client_factory) -> None:
    start_service(planner=refusing_planner)
    with pytest.raises(PlannerError) as error:
        client_factory().plan(ZEROS, [-9.0] * 14, id="g1", velocity_scale=0.5)
    assert (error.value.code, error.value.message, error.value.detail, error.value.request_id) == (
        "OUT_OF_LIMITS",
        "goal: left_joint_4 = -9.0 rad is below its lower limit",
        {"field": "goal", "joint": 3},
        "g1",
    )


def test_a_bad_request_is_refused_by_the_service_naming_the_field(
    start_service, client_factory
) -> None:
    start_service()
    with pytest.raises(PlannerError) as error:
        client_factory().plan(ZEROS, ZEROS[:12])
    assert str(error.value) == (
        "INVALID_INPUT: invalid plan request: Expected `array` of length >= 14 - at `$.goal`"
    )


@pytest.mark.parametrize("encoding", ["application/json", "application/msgpack"])
def test_model_returns_the_document(start_service, client_factory, encoding) -> None:
    start_service()
    document = client_factory(encoding=encoding).model()
    assert isinstance(document, messages.ModelDocument)
    assert msgspec.to_builtins(document) == preset().to_document()


def test_a_client_on_an_open_session_leaves_it_open(start_service, endpoint) -> None:
    start_service()
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    with zenoh.open(config) as session:
        with PlannerClient(session=session, timeout=5) as client:
            assert client.model().name == "dual-iiwa14"
        assert not session.is_closed()


def test_bad_client_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="encoding must be one of"):
        PlannerClient(encoding="text/csv")
    with pytest.raises(ValueError, match="timeout must be positive, got 0"):
        PlannerClient(timeout=0)


def test_importing_the_client_imports_neither_numpy_nor_the_planner() -> None:
    code = (
        "import sys, twinarm.clients, twinarm.cli.main; "
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('numpy', 'mcap') "
        "or m.startswith('twinarm.planner')))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert (done.returncode, done.stdout.strip()) == (0, "[]"), done.stderr


@pytest.mark.parametrize("encoding", ["application/json", "application/msgpack"])
def test_plan_returns_numpy_arrays_equal_to_the_local_plan(
    start_service, client_factory, planner, encoding
) -> None:
    from sample_requests import SAMPLE_GOAL, SAMPLE_START

    start_service()
    client = client_factory(encoding=encoding)
    result = client.plan(SAMPLE_START, SAMPLE_GOAL, id="e2e", sample_period=0.02)
    from twinarm.planner._result import PlanOptions

    local = planner(preset(), SAMPLE_START, SAMPLE_GOAL, PlanOptions(sample_period=0.02))
    assert result.id == "e2e"
    assert result.positions.shape == (len(result.time_from_start), 14)
    for name in ("time_from_start", "positions", "velocities", "accelerations"):
        assert np.array_equal(getattr(result, name), getattr(local.trajectory, name)), name
    assert result.gap == local.report.clearance.gap
    assert result.duration == pytest.approx(local.trajectory.duration)


def test_a_stalled_service_raises_service_unavailable_after_the_timeout(
    service_process, endpoint
) -> None:
    import os
    import signal

    service = service_process("--listen", endpoint, "--no-log")
    with PlannerClient(connect=[endpoint], timeout=1.0) as client:
        assert client.model().name == "dual-iiwa14"
        os.kill(service.process.pid, signal.SIGSTOP)
        try:
            with pytest.raises(ServiceUnavailable) as error:
                client.plan(ZEROS, ZEROS)
        finally:
            os.kill(service.process.pid, signal.SIGCONT)
        assert client.model().name == "dual-iiwa14"  # answers again once resumed
    assert str(error.value) == (
        "UNAVAILABLE: no reply from twinarm/plan within the timeout of 1 s: a service serves "
        "this key but did not answer in time (it is stalled, overloaded, or planning for longer "
        "than the timeout)"
    )


UNKNOWN_TYPE = "application/x-twinarm-"
"""An encoding Zenoh does not know: it carries all of its text as the schema."""


def test_an_encoding_over_255_bytes_is_refused_before_zenoh_sees_it(
    start_service, client_factory
) -> None:
    start_service()
    client = client_factory()
    request = json.dumps({"start": ZEROS, "goal": ZEROS}).encode()
    longest = UNKNOWN_TYPE + "y" * (255 - len(UNKNOWN_TYPE))
    raw = client.request("plan", request, encoding=longest)  # goes out; the service refuses it
    assert not raw.ok and json.loads(raw.payload)["code"] == "UNSUPPORTED_ENCODING"
    too_long = longest + "y"  # zenoh-python panics (DidntWrite) on this one
    with pytest.raises(ValueError) as error:
        client.request("plan", request, encoding=too_long)
    assert str(error.value) == (
        f"encoding is 256 bytes long ({too_long[:40]!r}...): Zenoh carries at most 255 bytes "
        "of an encoding, so the query is not sent; use a MIME type such as "
        "'application/json' or 'application/msgpack'"
    )
    assert client.model().name == "dual-iiwa14"  # the session is unharmed


def test_a_malformed_endpoint_is_named_with_the_form_it_needs(endpoint) -> None:
    from twinarm.clients import InvalidEndpoint

    for endpoints in (["localhost:7447"], [endpoint, "localhost:7447"]):
        with pytest.raises(InvalidEndpoint) as error:
            PlannerClient(connect=endpoints)
        assert str(error.value) == (
            "invalid endpoint 'localhost:7447': an endpoint is <protocol>/<host>:<port>, "
            "e.g. tcp/127.0.0.1:7447"
        )
        assert isinstance(error.value, ValueError)


def test_the_sdk_speaks_the_contracts_version() -> None:
    from twinarm.clients._client import SDK_SCHEMA_VERSION

    assert SDK_SCHEMA_VERSION == messages.SCHEMA_VERSION == 2


@pytest.mark.parametrize("encoding", ["application/json", "application/msgpack"])
def test_a_plan_with_an_obstacle_reports_the_gap_of_each_kind(
    start_service, client_factory, encoding
) -> None:
    from sample_requests import SAMPLE_GOAL, SAMPLE_START
    from twinarm.clients import Sphere

    start_service()
    far = Sphere("far", center=[0.0, 0.0, 5.0], radius=0.1)  # 5 m above the bases
    result = client_factory(encoding=encoding).plan(SAMPLE_START, SAMPLE_GOAL, obstacles=[far])
    assert list(result.clearances)[:2] == ["arm_arm", "world"]
    world = result.clearances["world"]
    assert world.bodies[0].startswith(("left.", "right."))
    assert world.bodies[1] in {"world.table", "obstacle.far"}
    assert result.gap == min(c.gap for c in result.report.clearances)
    assert result.gap >= result.report.safety_distance


def test_a_start_inside_an_obstacle_is_refused_naming_both_bodies(
    start_service, client_factory
) -> None:
    from sample_requests import SAMPLE_GOAL, SAMPLE_START
    from twinarm.clients import Sphere

    start_service()
    everything = Sphere("everything", center=[0.0, 0.0, 0.5], radius=5.0)
    with pytest.raises(PlannerError) as error:
        client_factory().plan(SAMPLE_START, SAMPLE_GOAL, obstacles=[everything])
    assert error.value.code == "IN_COLLISION"
    assert error.value.detail["which"] == "start"
    assert "obstacle.everything" in error.value.detail["bodies"]
    assert error.value.detail["gap"] < 0
    assert "obstacle 'everything'" in error.value.message
