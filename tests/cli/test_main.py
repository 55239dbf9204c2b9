"""The ``twinarm`` command line, run in-process against real services and real log files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from mcap.reader import make_reader
from twinarm.cli.main import main
from twinarm.planner import PlanningError
from twinarm.planner._errors import UNREACHABLE
from twinarm.schemas._codec import JSON, encode

ZEROS = ["0"] * 14


def unreachable_planner(*_args: object, **_kwargs: object) -> None:
    raise PlanningError(UNREACHABLE, "left wrist target (1.9, 0.4, 0.3) is 0.6 m beyond reach")


def run(capsys, *argv: str) -> tuple[int, str, str]:
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture
def log_file(start_service, client_factory) -> Path:
    service = start_service()
    client = client_factory(encoding=JSON)
    client.request("plan", encode({"start": [0.0]}, JSON))
    client.model()
    service.stop()
    return service.log_paths[0]


def test_no_command_prints_help_and_exits_2(capsys) -> None:
    status, _, err = run(capsys)
    assert status == 2 and "usage: twinarm" in err


def test_plan_needs_a_request(capsys) -> None:
    assert run(capsys, "plan") == (
        2,
        "",
        "twinarm plan: give --request FILE, or --start and one of --goal (14 values) and "
        "--goal-pose (twice, once per arm)\n",
    )


def test_plan_reports_the_services_error_and_exits_1(capsys, start_service, endpoint) -> None:
    start_service(planner=unreachable_planner)
    status, out, err = run(capsys, "plan", "-e", endpoint, "--start", *ZEROS, "--goal", *ZEROS)
    assert (status, out, err) == (
        1,
        "",
        "twinarm plan: error UNREACHABLE: left wrist target (1.9, 0.4, 0.3) is 0.6 m "
        "beyond reach\n",
    )


def test_plan_from_a_request_file_with_a_bad_field(
    capsys, start_service, endpoint, tmp_path: Path
) -> None:
    start_service()
    request = tmp_path / "request.json"
    request.write_text(
        json.dumps({"start": [0.0] * 14, "goal": [0.0] * 14, "options": {"velocity_scale": 2}})
    )
    status, _, err = run(
        capsys, "plan", "-e", endpoint, "--request", str(request), "--encoding", "msgpack"
    )
    assert (status, err) == (
        1,
        "twinarm plan: error INVALID_INPUT: invalid plan request: "
        "Expected `float` <= 1.0 - at `$.options.velocity_scale`\n",
    )


def test_plan_prints_a_summary_or_json(capsys, start_service, endpoint, planner) -> None:
    from sample_requests import SAMPLE_GOAL, SAMPLE_START

    start_service()
    args = [
        "plan",
        "-e",
        endpoint,
        "--start",
        *map(str, SAMPLE_START),
        "--goal",
        *map(str, SAMPLE_GOAL),
        "--id",
        "cli",
    ]
    status, out, _ = run(capsys, *args)
    assert status == 0 and out.startswith("plan 'cli': ")
    status, out, _ = run(capsys, *args, "--json")
    reply = json.loads(out)
    assert status == 0 and reply["id"] == "cli" and len(reply["trajectory"]["positions"][0]) == 14


def test_model_prints_the_served_model(capsys, start_service, endpoint) -> None:
    """Needs the version 2 model document (links, world, allowed contacts)."""
    start_service()
    status, out, _ = run(capsys, "model", "-e", endpoint)
    lines = out.splitlines()
    assert status == 0
    assert lines[0] == "model 'dual-iiwa14' (units m), safety distance (least surface gap) 0.02"
    assert lines[1] == "arm 'left': base xyz [0.0, 0.35, 0.0], rpy [0.0, 0.0, 0.0]"
    assert lines[9] == (
        "    links: column r 0.15, upper_arm r 0.132, forearm r 0.114, hand r 0.092"
    )
    assert lines[-3:] == [
        "world: table (plane)",
        "allowed contact: left.column / world.table",
        "allowed contact: right.column / world.table",
    ]
    status, out, _ = run(capsys, "model", "-e", endpoint, "--json")
    assert json.loads(out)["name"] == "dual-iiwa14"


def test_a_plan_summary_gives_the_gap_of_each_kind_with_its_bodies() -> None:
    """Needs the version 2 contract (``Clearance`` with kind, gap and bodies)."""
    import msgspec
    from twinarm.cli.main import format_plan
    from twinarm.schemas import messages

    def clearance(kind: str, gap: float, time: float, bodies: list[str]) -> dict:
        return {"kind": kind, "gap": gap, "time": time, "bodies": bodies, "points": [[0.0] * 3] * 2}

    kinds = [
        clearance("arm_arm", 0.31, 0.5, ["left.hand", "right.hand"]),
        clearance("world", 0.025, 1.25, ["left.tool.palm", "obstacle.crate"]),
        clearance("self", 0.2, 0.0, ["right.column", "right.hand"]),
    ]
    reply = msgspec.convert(
        {
            "id": "k",
            "trajectory": {
                "joint_names": [f"j{k}" for k in range(14)],
                "time_from_start": [0.0, 1.5],
                "positions": [[0.0] * 14] * 2,
                "velocities": [[0.0] * 14] * 2,
                "accelerations": [[0.0] * 14] * 2,
            },
            "report": {
                "clearance": kinds[1],
                "clearances": kinds,
                "safety_distance": 0.02,
                "intermediate_points": [[], []],
                "pushes": 0,
                "push_distance": 0.0,
                "duration": 1.5,
                "goal_transition": [False, False],
                "arm_angle_adjusted": [False, False],
                "planner_version": "x",
                "timing": {"total": 0.001},
                "method": "fallback",
                "tried": [{"method": "direct", "outcome": "NO_COLLISION_FREE_PATH"}],
            },
        },
        messages.PlanReply,
    )
    assert format_plan(reply).splitlines()[1:5] == [
        "least gap 0.025 (safety distance 0.02)",
        "  arm_arm  gap 0.31 at t = 0.500 s, left.hand / right.hand",
        "  world    gap 0.025 at t = 1.250 s, left.tool.palm / obstacle.crate",
        "  self     gap 0.2 at t = 0.000 s, right.column / right.hand",
    ]


def test_model_without_a_service_exits_3(capsys, endpoint) -> None:
    status, _, err = run(capsys, "model", "-e", endpoint)
    assert status == 3
    assert err.startswith("twinarm model: service unavailable: cannot reach a Zenoh peer")


def test_a_malformed_endpoint_exits_2_naming_it(capsys) -> None:
    status, _, err = run(capsys, "model", "-e", "localhost:7447")
    assert (status, err) == (
        2,
        "twinarm model: invalid endpoint 'localhost:7447': an endpoint is "
        "<protocol>/<host>:<port>, e.g. tcp/127.0.0.1:7447\n",
    )


def test_log_info(capsys, log_file: Path) -> None:
    status, out, _ = run(capsys, "log", "info", str(log_file))
    assert status == 0
    assert "plan      1 queries (errors 1)" in out and "model     1 queries (replies 1)" in out
    status, out, _ = run(capsys, "log", "info", "--json", str(log_file))
    summary = json.loads(out)
    assert (summary["complete"], summary["error_codes"]) == (True, {"INVALID_INPUT": 1})


def test_log_recover(capsys, log_file: Path, tmp_path: Path) -> None:
    broken = tmp_path / "broken.mcap"
    data = log_file.read_bytes()
    broken.write_bytes(data[: len(data) // 2])
    fixed = tmp_path / "fixed.mcap"
    status, out, _ = run(capsys, "log", "recover", str(broken), str(fixed))
    assert status == 0
    assert out.startswith(f"wrote {fixed}: ") and "broken.mcap was cut short" in out
    with open(fixed, "rb") as stream:
        make_reader(stream).get_summary()
    assert run(capsys, "log", "recover", str(broken), str(fixed)) == (
        2,
        "",
        f"twinarm log: {fixed} exists; give a new file name\n",
    )
    assert run(capsys, "log", "info", str(tmp_path / "none.mcap")) == (
        2,
        "",
        f"twinarm log: {tmp_path / 'none.mcap'}: no such file\n",
    )


def test_replay_exits_0_when_equal_and_1_on_a_difference(
    capsys, log_file: Path, tmp_path: Path
) -> None:
    from test_replay import tampered_copy

    status, out, _ = run(capsys, "replay", str(log_file))
    assert status == 0
    assert out.strip().endswith("2 replayed, 0 differ (report.timing excluded)")
    changed = tampered_copy(log_file, tmp_path / "tampered.mcap")
    status, out, _ = run(capsys, "replay", str(changed), "--tolerance", "1e-9")
    assert status == 1 and "plan-0001: 1 difference(s)" in out


def test_replay_remote_without_a_service_exits_3(capsys, log_file: Path, endpoint) -> None:
    status, _, err = run(capsys, "replay", "--remote", "-e", endpoint, str(log_file))
    assert status == 3 and "service unavailable" in err


HOSTILE = "\x1b]0;owned\x07\x1b[2J"
"""A terminal title change and a screen wipe (the probe's encoding string)."""
ESCAPED = "\\x1b]0;owned\\x07\\x1b[2J"


def terminal_safe(text: str) -> bool:
    return all(char.isprintable() or char == "\n" for char in text)


@pytest.fixture
def hostile_log(start_service, endpoint, tmp_path: Path) -> Path:
    """A service's log of a query declaring :data:`HOSTILE` as its encoding and of a plan
    request whose id holds it, under a file name that holds it too."""
    import zenoh
    from twinarm.clients._session import client_config

    service = start_service()
    with zenoh.open(client_config(connect=[endpoint])) as session:
        for payload, encoding in (("{}", HOSTILE), (json.dumps({"id": HOSTILE}), JSON)):
            replies = list(
                session.get(
                    "twinarm/plan", payload=payload, encoding=zenoh.Encoding(encoding), timeout=5
                )
            )
            assert len(replies) == 1 and replies[0].err is not None
    service.stop()
    path = tmp_path / f"log{HOSTILE}.mcap"
    service.log_paths[0].rename(path)
    return path


def test_log_commands_escape_every_text_of_a_log(capsys, hostile_log: Path, tmp_path) -> None:
    status, out, _ = run(capsys, "log", "info", str(hostile_log))
    assert status == 0 and terminal_safe(out)
    assert f"log{ESCAPED}.mcap" in out and f"encodings {ESCAPED} 1, application/json 1" in out
    status, out, _ = run(capsys, "log", "info", "--json", str(hostile_log))
    assert status == 0 and terminal_safe(out)
    assert json.loads(out)["request_encodings"] == {HOSTILE: 1, JSON: 1}
    status, out, _ = run(capsys, "replay", "-v", str(hostile_log))
    assert status == 0 and terminal_safe(out)
    assert f"plan-0002-{ESCAPED}: equal" in out
    broken = tmp_path / f"cut{HOSTILE}.mcap"
    broken.write_bytes(hostile_log.read_bytes()[:-100])
    status, out, _ = run(capsys, "log", "recover", str(broken), str(tmp_path / "fixed.mcap"))
    assert status == 0 and terminal_safe(out) and f"cut{ESCAPED}.mcap was cut short" in out
