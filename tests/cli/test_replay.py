"""Replay: the comparison rules, local and remote replay of a service log, the golden log."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest
from twinarm.cli._replay import compare, load_cases, replay, replay_case_local
from twinarm.cli.replay_testing import RefusedLog, assert_replays, replay_params
from twinarm.log.reader import read_log, write_log
from twinarm.schemas._codec import JSON, MSGPACK, encode

GOLDEN = Path(__file__).parent / "golden" / "golden.mcap"


def reply(value: float, timing: float = 0.001, **extra: object) -> dict:
    return {
        "id": "a",
        "trajectory": {"positions": [[0.0, value]]},
        "report": {"timing": {"total": timing}, "pushes": 1},
        **extra,
    }


def test_identical_replies_are_equal_whatever_the_timing() -> None:
    assert compare(
        encode(reply(0.5, 0.001), JSON), JSON, encode(reply(0.5, 0.009), JSON), JSON
    ) == ([], 0.0)


def test_one_ulp_differs_bit_for_bit_but_not_within_a_tolerance() -> None:
    left, right = encode(reply(0.1), MSGPACK), encode(reply(math.nextafter(0.1, 1.0)), MSGPACK)
    differences, largest = compare(left, MSGPACK, right, MSGPACK)
    assert [d.path for d in differences] == ["$.trajectory.positions[0][1]"]
    assert largest == pytest.approx(1.3877787807814457e-17)
    assert compare(left, MSGPACK, right, MSGPACK, tolerance=1e-12)[0] == []


def test_the_sign_of_zero_counts_bit_for_bit() -> None:
    differences, _ = compare(encode(reply(0.0), JSON), JSON, encode(reply(-0.0), JSON), JSON)
    assert [str(d) for d in differences] == [
        "$.trajectory.positions[0][1]: logged 0.0, replayed -0.0"
    ]


def test_structural_differences_are_named() -> None:
    left = encode(reply(1.0), JSON)
    right = encode({**reply(1.0), "trajectory": {"positions": []}, "extra": True}, MSGPACK)
    differences, largest = compare(left, JSON, right, MSGPACK)
    assert [str(d) for d in differences] == [
        "encoding: logged 'application/json', replayed 'application/msgpack'",
        "$.extra: logged '<absent>', replayed True",
        "$.trajectory.positions (length): logged 1, replayed 0",
    ]
    assert largest == math.inf


def service_log(start_service, client_factory) -> Path:
    """A log of queries the handler answers without planning (errors and model queries)."""
    service = start_service()
    json_client, msgpack_client = client_factory(encoding=JSON), client_factory()
    json_client.request("plan", encode({"id": "short", "start": [0.0]}, JSON))
    msgpack_client.request(
        "plan", encode({"id": "nan", "start": [math.nan] * 14, "goal": [0.0] * 14}, MSGPACK)
    )
    json_client.request("plan", b"not json at all")
    msgpack_client.model()
    json_client.model()
    service.stop()
    return service.log_paths[0]


def test_a_service_log_replays_locally_and_remotely(
    start_service, client_factory, endpoint
) -> None:
    path = service_log(start_service, client_factory)
    (local,) = replay([path])
    assert local.ok and len(local.cases) == 5
    assert [c.name for c in local.cases] == [
        "plan-0001-short",
        "plan-0002-nan",
        "plan-0003",
        "model-0004",
        "model-0005",
    ]
    start_service(log=False)
    (remote,) = replay([path], client=client_factory())
    assert remote.ok and len(remote.cases) == 5
    assert remote.summary().endswith("5 replayed, 0 differ (report.timing excluded)")


def tampered_copy(path: Path, target: Path) -> Path:
    """``path`` rewritten into ``target`` with the message of its first error reply changed."""
    contents = read_log(path)
    for index, (channel, message) in enumerate(contents.messages):
        if channel.topic == "plan/error":
            data = bytes(message.data).replace(b"invalid plan request", b"bad plan request")
            contents.messages[index] = (channel, dataclasses.replace(message, data=data))
            break
    write_log(contents, target)
    return target


def test_a_changed_reply_is_reported(start_service, client_factory, tmp_path: Path) -> None:
    path = tampered_copy(service_log(start_service, client_factory), tmp_path / "tampered.mcap")
    (report,) = replay([path])
    assert not report.ok
    assert report.summary() == (
        "plan-0001-short: 1 difference(s), max |diff| 0\n"
        "    $.message: logged 'bad plan request: Expected `array` of length >= 14 - at "
        "`$.start`', replayed 'invalid plan request: Expected `array` of length >= 14 - at "
        "`$.start`'\n"
        "tampered.mcap: 5 replayed, 1 differ (report.timing excluded)"
    )
    cases, _ = load_cases(path)
    with pytest.raises(AssertionError, match=r"tampered.mcap: replay differs from the log"):
        assert_replays(cases[0])
    assert replay_case_local(cases[1]).ok


GOLDEN_CASES = replay_params(GOLDEN) if GOLDEN.exists() else []


@pytest.mark.parametrize("case", GOLDEN_CASES)
def test_the_golden_log_replays_bit_for_bit(case, planner) -> None:
    assert_replays(case)


def test_the_golden_log_is_there_and_has_plans(planner) -> None:
    assert GOLDEN.exists(), "make it with: python tests/cli/golden/make_golden.py"
    refused = [c.values[0].reason for c in GOLDEN_CASES if isinstance(c.values[0], RefusedLog)]
    assert refused == [], "remake it with: python tests/cli/golden/make_golden.py"
    kinds = [case.values[0].exchange for case in GOLDEN_CASES]
    assert sum(e.kind == "plan" and e.ok for e in kinds) >= 4
    assert sum(e.kind == "plan" and not e.ok for e in kinds) >= 3
