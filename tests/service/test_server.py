"""The Zenoh service end to end: real sessions on loopback, in-process and as `twinarm serve`."""

from __future__ import annotations

import base64
import hashlib
import json
import logging
import signal
import threading
import time
from pathlib import Path

import msgspec
import pytest
import zenoh
from twinarm.clients import PlannerClient, PlannerError
from twinarm.log.reader import error_code, exchanges, read_log
from twinarm.planner import PlanningError, preset
from twinarm.planner._errors import NO_COLLISION_FREE_PATH
from twinarm.schemas import messages
from twinarm.schemas._codec import JSON, MSGPACK, decode, encode

pytestmark = pytest.mark.network

ZEROS = [0.0] * 14
SLOW_PLAN_S = 0.8


def slow_planner(*_args: object, **_kwargs: object) -> None:
    """Stands in for a plan that takes long (the real one takes about a millisecond)."""
    time.sleep(SLOW_PLAN_S)
    raise PlanningError(NO_COLLISION_FREE_PATH, "took long and found nothing")


def zenoh_session(endpoint: str) -> zenoh.Session:
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    return zenoh.open(config)


def plan_error(client: PlannerClient, errors: list[PlannerError]) -> None:
    """Ask for a plan that is expected to fail; append the error."""
    try:
        client.plan(ZEROS, ZEROS)
    except PlannerError as error:
        errors.append(error)


BAD_QUERIES = [  # payload, declared encoding, code, message
    (
        b"",
        JSON,
        "MALFORMED",
        "empty payload: a plan query carries a PlanRequest in JSON or MessagePack",
    ),
    (
        b"\x00\x01binary",
        "application/octet-stream",
        "MALFORMED",
        "payload is not valid JSON: JSON is malformed: invalid character (byte 0)",
    ),
    (
        b"\x93\x01\x02",
        MSGPACK,
        "INVALID_INPUT",
        "invalid plan request: Expected `object`, got `array`",
    ),
    (
        encode({"start": ZEROS, "goal": "home"}, JSON),
        JSON,
        "INVALID_INPUT",
        "invalid plan request: Expected `array`, got `str` - at `$.goal`",
    ),
    (
        encode({"start": ZEROS[:7], "goal": ZEROS}, MSGPACK),
        MSGPACK,
        "INVALID_INPUT",
        "invalid plan request: Expected `array` of length >= 14 - at `$.start`",
    ),
    (
        encode({"start": [*ZEROS[:13], float("nan")], "goal": ZEROS}, MSGPACK),
        MSGPACK,
        "INVALID_INPUT",
        "invalid plan request: Expected `float` >= -100.0 - at `$.start[13]`",
    ),
    (
        b'{"start": [0,0,0,0,0,0,0,0,0,0,0,0,0,NaN], "goal": []}',
        JSON,
        "MALFORMED",
        "payload is not valid JSON: JSON is malformed: invalid character (byte 37)",
    ),
    (
        encode({"start": ZEROS, "goal": ZEROS, "speed": 2}, JSON),
        JSON,
        "INVALID_INPUT",
        "invalid plan request: Object contains unknown field `speed`",
    ),
    (
        b"{" + b" " * 70_000 + b"}",
        JSON,
        "PAYLOAD_TOO_LARGE",
        "payload of 70002 bytes exceeds the limit of 65536 bytes",
    ),
    (
        b"{}",
        "application/cbor",
        "UNSUPPORTED_ENCODING",
        "unsupported encoding 'application/cbor': send application/json or application/msgpack",
    ),
]


def test_every_bad_query_gets_its_error_is_logged_and_the_service_keeps_serving(
    start_service, client_factory
) -> None:
    service = start_service()
    client = client_factory()
    for payload, declared, code, message in BAD_QUERIES:
        raw = client.request("plan", payload, declared)
        assert not raw.ok
        encoding = MSGPACK if declared == MSGPACK else JSON
        assert raw.encoding == encoding
        error = decode(raw.payload, messages.ErrorReply, encoding)
        assert (error.code, error.message) == (code, message)
        assert client.model().name == "dual-iiwa14"  # still serving
    service.stop()
    logged = [e for e in exchanges(read_log(service.log_paths[0])) if e.kind == "plan"]
    limit = service.config.max_payload
    assert [(e.request, error_code(e)) for e in logged] == [
        (payload if len(payload) <= limit else b"", code) for payload, _, code, _ in BAD_QUERIES
    ]
    (oversized,) = [payload for payload, _, _, _ in BAD_QUERIES if len(payload) > limit]
    assert [e.request_digest for e in logged if e.request_digest] == [
        {
            "size": len(oversized),
            "sha256": hashlib.sha256(oversized).hexdigest(),
            "head": base64.b64encode(oversized[:256]).decode(),
            "encoding": JSON,
        }
    ]


def test_model_query_returns_the_served_model(start_service, client_factory) -> None:
    start_service(model="paper")
    document = client_factory().model()
    assert msgspec.to_builtins(document) == preset("paper").to_document()


def test_a_query_without_encoding_like_z_get_is_answered_in_json(start_service, endpoint) -> None:
    start_service()
    with zenoh_session(endpoint) as session:
        replies = list(
            session.get("twinarm/plan", payload='{"id": "z", "start": [1]}', timeout=5.0)
        )
    assert len(replies) == 1 and replies[0].err is not None
    assert str(replies[0].err.encoding) == JSON
    assert json.loads(replies[0].err.payload.to_string()) == {
        "schema_version": 2,
        "id": "z",
        "code": "INVALID_INPUT",
        "message": "invalid plan request: Expected `array` of length >= 14 - at `$.start`",
        "detail": {"path": "$.start"},
    }


def test_the_namespace_and_liveliness_token(start_service, endpoint) -> None:
    service = start_service(namespace="robots/r1/twinarm")
    with zenoh_session(endpoint) as session:
        tokens = [
            str(r.ok.key_expr)
            for r in session.liveliness().get("robots/r1/twinarm/instances/*", timeout=5.0)
        ]
        assert tokens == [service.token_key]
        assert list(session.get("twinarm/model", timeout=1.0)) == []
        assert len(list(session.get("robots/r1/twinarm/model", timeout=5.0))) == 1


def test_a_slow_plan_does_not_block_other_queries(start_service, client_factory) -> None:
    start_service(planner=slow_planner, workers=2)
    slow_client, fast_client = client_factory(), client_factory()
    outcome: list[PlannerError] = []
    thread = threading.Thread(target=plan_error, args=(slow_client, outcome))
    thread.start()
    time.sleep(0.1)
    began = time.monotonic()
    fast_client.model()
    took = time.monotonic() - began
    thread.join(timeout=10)
    assert took < SLOW_PLAN_S / 2
    assert [e.code for e in outcome] == [NO_COLLISION_FREE_PATH]


@pytest.mark.parametrize("workers", [0, 1])
@pytest.mark.parametrize("encoding", [JSON, MSGPACK])
def test_busy_counts_the_waiting_queries_only_and_answers_in_the_requests_encoding(
    start_service, client_factory, workers, encoding
) -> None:
    start_service(planner=slow_planner, workers=workers, express_ms=0, max_pending=1)
    data = encode({"start": ZEROS, "goal": ZEROS}, encoding)
    first, second, third = (client_factory() for _ in range(3))
    threads = [
        threading.Thread(target=client.request, args=("plan", data, encoding))
        for client in (first, second)
    ]
    for thread in threads:  # the first is being planned, the second waits
        thread.start()
        time.sleep(0.2)
    busy = third.request("plan", data, encoding)
    model = third.model()  # answered on the spot: it never waits for a planner
    for thread in threads:
        thread.join(timeout=10)
    assert (busy.ok, busy.encoding) == (False, encoding)
    error = decode(busy.payload, messages.ErrorReply, encoding)
    assert (error.code, error.message, error.detail) == (
        "BUSY",
        "1 queries are already waiting for a planner (those being planned not counted); "
        "retry later",
        {"max_pending": 1},
    )
    assert model.name == "dual-iiwa14"


def counting_planner(calls: list[object]):
    """:func:`slow_planner` that appends each call's start to ``calls``."""

    def plan(_model: object, start: list[float], *_args: object, **_kwargs: object) -> None:
        calls.append(start)
        slow_planner()

    return plan


@pytest.mark.parametrize(
    "settings, options, bound",
    [
        (
            {"deadline_s": SLOW_PLAN_S / 2},
            {},
            f"the service's deadline of {SLOW_PLAN_S / 2:g} s for a request without "
            "options.timeout",
        ),
        ({}, {"timeout": SLOW_PLAN_S / 2}, f"its options.timeout of {SLOW_PLAN_S / 2:g} s"),
    ],
)
def test_a_query_whose_deadline_passed_while_waiting_is_not_planned_and_is_logged(
    start_service, client_factory, settings, options, bound
) -> None:
    calls: list[object] = []
    service = start_service(planner=counting_planner(calls), **settings)
    first, second = client_factory(), client_factory()
    thread = threading.Thread(target=plan_error, args=(first, []))
    thread.start()
    time.sleep(0.1)
    late = encode({"start": [1.0, *ZEROS[1:]], "goal": ZEROS, "options": options}, MSGPACK)
    answer = second.request("plan", late, MSGPACK)  # waits behind the first past its deadline
    thread.join(timeout=10)
    error = decode(answer.payload, messages.ErrorReply, MSGPACK)
    assert error.code == "DEADLINE_EXCEEDED"
    assert error.message.startswith("not planned: the query waited ")
    assert error.message.endswith(f"past {bound}")
    assert calls == [ZEROS]  # only the first was planned
    service.stop()
    logged = [error_code(e) for e in exchanges(read_log(service.log_paths[0]))]
    assert logged == [NO_COLLISION_FREE_PATH, "DEADLINE_EXCEEDED"]


@pytest.mark.parametrize("workers", [0, 1])
def test_stop_finishes_queries_in_flight_and_closes_the_log(
    start_service, client_factory, workers
) -> None:
    service = start_service(planner=slow_planner, workers=workers)
    client = client_factory()
    errors: list[PlannerError] = []
    thread = threading.Thread(target=plan_error, args=(client, errors))
    thread.start()
    time.sleep(0.2)
    service.stop()  # waits for the worker
    thread.join(timeout=10)
    assert [e.code for e in errors] == [NO_COLLISION_FREE_PATH]
    contents = read_log(service.log_paths[0])
    assert contents.complete
    assert [error_code(e) for e in exchanges(contents)] == [NO_COLLISION_FREE_PATH]


def test_an_answer_that_cannot_be_logged_is_still_sent_and_the_stop_reported(
    start_service, client_factory, caplog
) -> None:
    service = start_service()
    service.journal.recorder.close()  # as if the disk had gone away
    client = client_factory()
    with caplog.at_level(logging.ERROR, logger="twinarm.service"):
        assert client.model().name == "dual-iiwa14"
        assert client.model().name == "dual-iiwa14"
    assert service.unlogged == 2
    assert [r.getMessage() for r in caplog.records if "LOG STOPPED" in r.getMessage()] == [
        f"LOG STOPPED, STILL SERVING: the recorder is closed; later queries are answered but "
        f"not logged. Free space in or move files out of {service.config.log_dir} (or raise "
        f"--log-max-mb): logging resumes by itself when space comes back."
    ]


def test_no_log_writes_no_file(start_service, client_factory, tmp_path: Path) -> None:
    service = start_service(log=False, log_dir=tmp_path / "none")
    client_factory().model()
    assert service.log_paths == [] and not (tmp_path / "none").exists()


# --- `twinarm serve` in a subprocess ------------------------------------------------------------


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_serve_exits_0_promptly_on_a_signal_with_a_complete_log(
    service_process, endpoint, tmp_path: Path, sig
) -> None:
    service = service_process("--listen", endpoint, "--log-dir", str(tmp_path / "logs"))
    assert f"listening on {endpoint}" in service.ready_line
    with PlannerClient(connect=[endpoint], timeout=5) as client:
        client.model()
    status, took, _ = service.stop(sig)
    assert status == 0 and took < 2.0
    (path,) = (tmp_path / "logs").glob("*.mcap")
    contents = read_log(path)
    assert contents.complete
    assert [e.kind for e in exchanges(contents)] == ["model"]


def test_the_default_session_listens_on_loopback_only_without_scouting() -> None:
    """What ``twinarm serve`` without flags opens, read from its Zenoh configuration rather than
    by binding the fixed default port, which another program may hold."""
    from twinarm.clients._session import DEFAULT_ENDPOINT, service_config
    from twinarm.service.config import ServiceConfig

    defaults = ServiceConfig().validated()
    assert (defaults.listen, defaults.zenoh_config, defaults.multicast_scouting) == (
        None,
        None,
        False,
    )
    config = service_config(defaults.zenoh_config, defaults.listen, (), False)
    assert DEFAULT_ENDPOINT.startswith("tcp/127.0.0.1:")
    assert json.loads(config.get_json("listen/endpoints")) == [DEFAULT_ENDPOINT]
    assert json.loads(config.get_json("scouting/multicast/enabled")) is False


def test_serve_with_only_an_endpoint_serves_the_default_model_and_logs(
    service_process, endpoint, tmp_path: Path
) -> None:
    service = service_process("--listen", endpoint)
    assert "serving model 'dual-iiwa14'" in service.ready_line
    assert f"listening on {endpoint}" in service.ready_line
    with PlannerClient(connect=[endpoint], timeout=5) as client:
        assert client.model().name == "dual-iiwa14"
    status, _, err = service.stop()
    assert status == 0, err
    assert len(list((tmp_path / "twinarm-logs").glob("*.mcap"))) == 1


def test_serve_reads_a_config_file_and_flags_override_it(
    service_process, endpoint, tmp_path: Path
) -> None:
    config = tmp_path / "twinarm.toml"
    config.write_text(
        f'model = "paper"\nnamespace = "lab/twinarm"\nlisten = ["{endpoint}"]\n'
        'log_dir = "from-file"\nworkers = 2\nlog_max_mb = 0.0001\n'
    )
    service = service_process("--config", str(config), "--namespace", "lab/b")
    assert "serving model 'paper' on lab/b/plan" in service.ready_line
    folder = str(tmp_path / "from-file")
    assert (
        f"log STOPPED (the log folder {folder!r} is at its cap of 104 bytes" in service.ready_line
    )
    with PlannerClient(connect=[endpoint], namespace="lab/b", timeout=5) as client:
        assert client.model().name == "paper"
    assert service.stop()[0] == 0
    assert list((tmp_path / "from-file").glob("*.mcap")) == []


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["--model", "nonesuch"],
            "twinarm serve: model 'nonesuch' is neither a preset "
            "(default, paper, dual-iiwa14) nor an existing .json/.toml "
            "model file",
        ),
        (
            ["--namespace", "a/*/b"],
            "twinarm serve: namespace 'a/*/b' must be '/'-separated chunks "
            "of letters, digits, '_', '-' or '.', without wildcards, e.g. "
            "'robots/r1/twinarm'",
        ),
        (["--workers", "-1"], "twinarm serve: workers must be in [0, 256], got -1"),
        (
            ["--log-compression", "xz"],
            "twinarm serve: log_compression must be one of none, lz4, zstd, got 'xz'",
        ),
        (
            ["--log-keep-mb", "16"],
            "twinarm serve: log_keep_mb must be at least rotate_mb (64), got 16: retention "
            "would delete each file as soon as it is finished",
        ),
        (
            ["--max-reply-mb", "0.01"],
            "twinarm serve: max_reply_mb 0.01 is too small to hold any plan: a reply of 2 "
            "samples (the shortest motion) takes up to 67698 bytes in JSON; give at least 0.065",
        ),
        (
            ["--express-ms", "2000"],
            "twinarm serve: express_ms must be in [0, 1000], got 2000.0",
        ),
        (
            ["--worker-max-vm-mb", "100"],
            "twinarm serve: worker_max_vm_mb must be 0 (no ceiling) or at least 512 (a planner "
            "process maps ~200 MiB idle), got 100.0",
        ),
        (["--deadline-s", "0"], "twinarm serve: deadline_s must be in (0, 1000000], got 0.0"),
    ],
)
def test_serve_refuses_bad_settings_with_exit_2(args, message, tmp_path: Path) -> None:
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-m", "twinarm.cli.main", "serve", *args],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert (done.returncode, done.stderr.strip()) == (2, message)


def test_after_sigkill_every_answered_query_is_in_the_log(
    service_process, endpoint, tmp_path: Path
) -> None:
    service = service_process("--listen", endpoint, "--log-dir", str(tmp_path / "logs"))
    answered = 0
    with PlannerClient(connect=[endpoint], timeout=5, encoding=JSON) as client:
        for index in range(40):
            raw = client.request("plan", encode({"id": f"k{index}", "start": [1]}, JSON))
            answered += not raw.ok
    service.process.kill()
    service.process.communicate(timeout=5)
    (path,) = (tmp_path / "logs").glob("*.mcap")
    contents = read_log(path)
    assert not contents.complete
    logged = [json.loads(e.reply)["id"] for e in exchanges(contents) if e.reply is not None]
    assert answered == 40
    assert logged == [f"k{index}" for index in range(40)]


# --- with the real planner ------------------------------------------------------------------


def sample_request(**fields: object) -> dict[str, object]:
    from sample_requests import SAMPLE_GOAL, SAMPLE_START

    return {"start": SAMPLE_START, "goal": SAMPLE_GOAL, **fields}


@pytest.mark.parametrize("encoding", [JSON, MSGPACK])
def test_a_plan_in_each_encoding_is_bit_identical_to_the_local_one(
    start_service, client_factory, planner, encoding
) -> None:
    from twinarm.cli._replay import compare
    from twinarm.service.handler import Handler

    start_service()
    client = client_factory()
    data = encode(sample_request(id="e"), encoding)
    first = client.request("plan", data, encoding)
    second = client.request("plan", data, encoding)
    assert first.ok and first.encoding == encoding
    reply = decode(first.payload, messages.PlanReply, encoding)
    assert reply.id == "e" and len(reply.trajectory.positions[0]) == 14
    local = Handler(preset()).plan(data, encoding)
    assert compare(first.payload, encoding, second.payload, encoding) == ([], 0.0)
    assert compare(first.payload, encoding, local.payload, local.encoding) == ([], 0.0)


def test_out_of_limit_joints_are_refused_naming_the_joint(
    start_service, client_factory, planner
) -> None:
    start_service()
    request = sample_request()
    request["goal"] = list(request["goal"])
    request["goal"][8] = 3.0  # right_joint_2, limit +-120 deg
    with pytest.raises(PlannerError) as error:
        client_factory().plan(request["start"], request["goal"])
    assert error.value.code == "OUT_OF_LIMITS"
    assert "right_joint_2" in error.value.message


def test_concurrent_clients_all_get_their_plans(start_service, client_factory, planner) -> None:
    service = start_service(workers=4)
    clients = [client_factory() for _ in range(4)]
    request = sample_request()
    failures: list[BaseException] = []
    ids: list[str | None] = []

    def ask(client: PlannerClient, name: str) -> None:
        try:
            for index in range(10):
                ids.append(client.plan(request["start"], request["goal"], id=f"{name}-{index}").id)
        except BaseException as error:
            failures.append(error)

    threads = [threading.Thread(target=ask, args=(c, f"c{i}")) for i, c in enumerate(clients)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=60)
    assert failures == []
    assert sorted(ids) == sorted(f"c{i}-{k}" for i in range(4) for k in range(10))
    service.stop()
    assert len(exchanges(read_log(service.log_paths[0]))) == 40


# --- `twinarm serve` refuses what it cannot serve on, without a traceback ----------------------


def run_serve(*args: str, cwd: Path) -> tuple[int, str]:
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-m", "twinarm.cli.main", "serve", "--no-log", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=30,
    )
    return done.returncode, done.stderr.strip()


def test_serve_on_a_port_in_use_exits_2_with_a_hint(
    service_process, endpoint, tmp_path: Path
) -> None:
    service_process("--listen", endpoint, "--no-log")
    assert run_serve("--listen", endpoint, cwd=tmp_path) == (
        2,
        f"twinarm serve: cannot listen on {endpoint}: the address is in use (another twinarm "
        f"serve or Zenoh router there?); choose a free port, e.g. --listen "
        f"tcp/127.0.0.1:7448",
    )


@pytest.mark.parametrize(
    "listen, reason",
    [
        ("tcp/127.0.0.1:notaport", "invalid port value"),
        (
            "bogus",
            "Endpoints must be of the form <protocol>/<address>[?<metadata>][#<config>]: bogus",
        ),
    ],
)
def test_serve_on_a_malformed_endpoint_exits_2_naming_it(listen, reason, tmp_path: Path) -> None:
    assert run_serve("--listen", listen, cwd=tmp_path) == (
        2,
        f"twinarm serve: invalid endpoint in {listen}: {reason}; an endpoint is "
        f"<protocol>/<host>:<port>, e.g. tcp/127.0.0.1:7447",
    )


def test_numpy_warnings_stay_off_the_services_stderr(service_process, endpoint, planner) -> None:
    from hostile_queries import with_goal

    service = service_process("--listen", endpoint, "--no-log")
    with PlannerClient(connect=[endpoint], timeout=10) as client:
        # a goal 1e-300 rad away from the start's joint: the time law's divisions overflow
        raw = client.request("plan", encode(with_goal(13, 1e-300), JSON), JSON)
    assert raw.ok
    status, _, err = service.stop()
    assert (status, err) == (0, "")


def test_at_the_smallest_reply_limit_a_rest_plans_and_the_hint_of_a_refusal_helps(
    start_service, client_factory, planner
) -> None:
    start_service(max_reply_mb=0.065)  # 2 samples in JSON
    client = client_factory(encoding=JSON)
    request = sample_request()
    rest = client.plan(request["start"], request["start"])
    assert len(rest.time_from_start) == 1
    with pytest.raises(PlannerError) as refused:
        client.plan(request["start"], request["goal"])
    assert refused.value.code == "REPLY_TOO_LARGE"
    hinted = refused.value.detail["min_sample_period"]
    assert f"set options.sample_period to at least {hinted:g} s" in refused.value.message
    fits = client.plan(request["start"], request["goal"], sample_period=hinted)
    assert len(fits.time_from_start) == 2
