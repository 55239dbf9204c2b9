"""Hostile queries through a real Zenoh session: each reported input gets its coded answer and
one logged request record, oversized payloads are logged as digests, long motions are refused
before their reply is built, and a seeded fuzz run gets a coded answer for every query."""

from __future__ import annotations

import base64
import hashlib
from pathlib import Path

import pytest
from hostile_queries import (
    DEGENERATE,
    JSON,
    MSGPACK,
    REPORTED,
    degenerate_queries,
    degenerate_request,
    fuzz_queries,
    request,
)
from twinarm.log.reader import error_code, exchanges, read_log, summarize
from twinarm.schemas import codes, messages
from twinarm.schemas._codec import codec, decode, encode, resolve_encoding
from twinarm.service.handler import REPLY_OVERHEAD_BYTES, REPLY_SAMPLE_BYTES

FUZZ_SEED = 20261216
FUZZ_COUNT = 2500
"""Fuzzed queries per run (about 10 s here, most of it planning the ones that stay valid)."""
MIB = 1024 * 1024


def answer_of(raw) -> tuple[str | None, dict]:
    """The code (``None`` for a plan reply) and the decoded answer."""
    encoding = resolve_encoding(raw.encoding, raw.payload)
    value = codec(encoding).decode_untyped(raw.payload)
    return (None if raw.ok else value["code"]), value


@pytest.mark.parametrize("query", REPORTED, ids=[q.name for q in REPORTED])
def test_a_reported_input_gets_its_coded_answer_and_one_log_record(
    start_service, client_factory, query
) -> None:
    service = start_service()
    client = client_factory()
    raw = client.request("plan", query.payload, query.declared)
    code, answer = answer_of(raw)
    assert (code, answer["message"]) == (query.code, query.message)
    assert client.model().name == "dual-iiwa14"  # still serving
    service.stop()
    logged = exchanges(read_log(service.log_paths[0]))
    assert [(e.kind, e.request, error_code(e)) for e in logged] == [
        ("plan", query.payload, query.code),
        ("model", b"", None),
    ]


def test_an_escape_in_a_field_name_does_not_reach_the_terminal(
    start_service, endpoint, tmp_path: Path, capsys
) -> None:
    from twinarm.cli.main import main

    start_service()
    path = tmp_path / "request.json"
    path.write_bytes(encode(request(**{"\x1b[31mred": 1}), JSON))
    assert main(["plan", "--request", str(path), "-e", endpoint]) == 1
    err = capsys.readouterr().err
    assert "\x1b" not in err
    assert err == (
        "twinarm plan: error INVALID_INPUT: invalid plan request: Object contains "
        "unknown field `\\x1b[31mred`\n"
    )


@pytest.mark.parametrize("size", [10 * MIB, 100 * MIB])
def test_an_oversized_payload_is_refused_and_logged_as_its_digest(
    start_service, client_factory, size
) -> None:
    service = start_service()
    client = client_factory(timeout=30.0)
    payload = b'{"start": [' + b"0," * (size // 2 - 12) + b"0]}"
    raw = client.request("plan", payload, JSON)
    code, answer = answer_of(raw)
    assert (code, answer["message"]) == (
        "PAYLOAD_TOO_LARGE",
        f"payload of {len(payload)} bytes exceeds the limit of 65536 bytes",
    )
    service.stop()
    (path,) = service.log_paths
    (logged,) = exchanges(read_log(path))
    assert (logged.request, error_code(logged)) == (b"", "PAYLOAD_TOO_LARGE")
    assert logged.request_digest == {
        "size": len(payload),
        "sha256": hashlib.sha256(payload).hexdigest(),
        "head": base64.b64encode(payload[:256]).decode(),
        "encoding": JSON,
    }
    assert path.stat().st_size < 32 * 1024
    assert summarize(read_log(path))["requests_logged_as_digest"] == 1


# --- the reply-size bound -----------------------------------------------------------------------


SLOW = 0.05
"""Velocity and acceleration scale of the long motion that the reply bound refuses."""
SLOW_OPTIONS = {"velocity_scale": SLOW, "acceleration_scale": SLOW}


def sampled_motion(period: float) -> tuple[int, float]:
    """Samples and duration, s, of the sample request's slowed plan at ``period``."""
    from twinarm.planner import plan, preset
    from twinarm.planner._result import PlanOptions

    result = plan(
        preset(),
        request()["start"],
        request()["goal"],
        PlanOptions(sample_period=period, velocity_scale=SLOW, acceleration_scale=SLOW),
    )
    return len(result.trajectory.time_from_start), float(result.report.duration)


@pytest.mark.parametrize("encoding", [JSON, MSGPACK])
def test_a_reply_over_the_limit_is_refused_saying_what_to_change(
    start_service, client_factory, planner, encoding
) -> None:
    service = start_service(max_reply_mb=1.0)
    samples, duration = sampled_motion(0.001)
    client = client_factory()
    raw = client.request(
        "plan",
        encode(request(id="long", options={"sample_period": 0.001, **SLOW_OPTIONS}), encoding),
        encoding,
    )
    code, answer = answer_of(raw)
    size = samples * REPLY_SAMPLE_BYTES[encoding] + REPLY_OVERHEAD_BYTES
    allowed = (MIB - REPLY_OVERHEAD_BYTES) // REPLY_SAMPLE_BYTES[encoding]
    assert size > MIB and samples > allowed
    needed = answer["detail"]["min_sample_period"]  # rounded up to 2 significant digits
    assert duration / needed + 1 <= allowed < duration / (0.9 * needed) + 1
    label, more = (
        (
            "JSON",
            f", or send MessagePack (up to "
            f"{(MIB - REPLY_OVERHEAD_BYTES) // REPLY_SAMPLE_BYTES[MSGPACK]} "
            f"samples)",
        )
        if encoding == JSON
        else ("MessagePack", "")
    )
    assert (code, answer["id"], answer["message"]) == (
        codes.REPLY_TOO_LARGE,
        "long",
        f"the motion needs {samples} samples ({duration:.6g} s at sample_period 0.001 s), a "
        f"reply of up to {size / MIB:.1f} MiB in {label}: over the service's reply limit of 1 "
        f"MiB ({allowed} samples); set options.sample_period to at least {needed:g} s{more}, "
        f"or raise options.velocity_scale or options.acceleration_scale",
    )
    assert answer["detail"]["path"] == "$.options.sample_period"
    raw = client.request(  # the advice works
        "plan",
        encode(request(options={"sample_period": needed, **SLOW_OPTIONS}), encoding),
        encoding,
    )
    assert raw.ok
    service.stop()
    assert [error_code(e) for e in exchanges(read_log(service.log_paths[0]))] == [
        codes.REPLY_TOO_LARGE,
        None,
    ]


@pytest.mark.parametrize("encoding", [JSON, MSGPACK])
def test_the_reply_bound_is_an_upper_bound_of_the_reply(
    start_service, client_factory, planner, encoding
) -> None:
    start_service()  # the default limit, 8 MiB
    samples, _ = sampled_motion(0.001)
    raw = client_factory().request(
        "plan",
        encode(request(options={"sample_period": 0.001, **SLOW_OPTIONS}), encoding),
        encoding,
    )
    assert raw.ok
    reply = decode(raw.payload, messages.PlanReply, encoding)
    assert len(reply.trajectory.time_from_start) == samples
    assert len(raw.payload) <= samples * REPLY_SAMPLE_BYTES[encoding] + REPLY_OVERHEAD_BYTES


# --- fuzz ---------------------------------------------------------------------------------------


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the time law overflows on odd joints
def test_fuzzed_queries_all_get_a_coded_answer_and_are_all_logged(
    start_service, client_factory, planner
) -> None:
    service = start_service()
    client = client_factory(timeout=30.0)
    sent = list(fuzz_queries(FUZZ_SEED, FUZZ_COUNT))
    answers = []
    for payload, declared in sent:
        raw = client.request("plan", payload, declared)
        answers.append(answer_of(raw)[0])
    assert codes.INTERNAL not in answers
    assert set(answers) <= {None, *codes.CODES}
    assert {
        codes.MALFORMED,
        codes.INVALID_INPUT,
        codes.UNSUPPORTED_ENCODING,
        codes.OUT_OF_LIMITS,
        None,
    } <= set(answers)  # the classes were reached
    planned = client.plan(request()["start"], request()["goal"], id="after")
    assert planned.id == "after"
    service.stop()
    logged = [e for path in service.log_paths for e in exchanges(read_log(path))]
    assert len(logged) == len(sent) + 1
    assert [e.request for e in logged[:-1]] == [payload for payload, _ in sent]
    assert [error_code(e) for e in logged[:-1]] == answers


DEGENERATE_SEED = 20261219
DEGENERATE_COUNT = 12
DEGENERATE_TIMEOUT_S = 2.0
"""s: ``options.timeout`` of each drawn degenerate query (bounds a search that cannot succeed)."""


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_degenerate_options_get_their_codes_and_drawn_ones_a_coded_answer(
    start_service, client_factory
) -> None:
    """The degenerate class (safety distances equal to fixed distances of the model, options
    at their bounds, combined): each listed query gets its code, each drawn one a coded
    answer, none INTERNAL; the service serves on."""
    start_service()
    client = client_factory(timeout=60.0)
    listed = []
    for query in DEGENERATE:
        payload = encode(degenerate_request(id=query.name, options=query.options), MSGPACK)
        listed.append(answer_of(client.request("plan", payload, MSGPACK))[0])
    assert listed == [
        answer if answer in query.allowed() else f"{query.name}: {answer}"
        for query, answer in zip(DEGENERATE, listed, strict=True)
    ]
    drawn = [
        answer_of(client.request("plan", encode(fields, JSON), JSON))[0]
        for fields in degenerate_queries(DEGENERATE_SEED, DEGENERATE_COUNT, DEGENERATE_TIMEOUT_S)
    ]
    assert codes.INTERNAL not in drawn
    assert set(drawn) <= {None, *codes.CODES}
    planned = client.plan(request()["start"], request()["goal"], id="after")
    assert planned.id == "after"
