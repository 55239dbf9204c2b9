"""A log written by another contract version is refused by replay with the reason, rather than
replayed into a list of differences. The logs are real MCAP files written here: a version 1
model document (``link_radius``), a version 1 request and its version 1 reply (axis distances),
and the run's metadata naming its versions."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from twinarm.cli._replay import load_cases, replay
from twinarm.cli.main import main
from twinarm.log.reader import read_log, write_log
from twinarm.log.recorder import Exchange, Recorder, run_info
from twinarm.schemas._codec import JSON, encode
from twinarm.schemas.messages import SCHEMA_VERSION

ZEROS = [0.0] * 14
VERSION_1_ARM = {
    "base": {"xyz": [0.0, 0.35, 0.0], "rpy": [0.0, 0.0, 0.0]},
    "dh": [[0.0, 0.0, 0.3, 0.0]] * 7,
    "position_limits": [[-2.9, 2.9]] * 7,
    "velocity_limits": [1.5] * 7,
    "acceleration_limits": [3.0] * 7,
    "link_radius": 0.06,
}
VERSION_1_MODEL = {
    "name": "old-pair",
    "units": "m",
    "safety_distance": 0.14,
    "joint_names": [f"j{k}" for k in range(14)],
    "arms": [{"name": "left", **VERSION_1_ARM}, {"name": "right", **VERSION_1_ARM}],
}
VERSION_1_REPLY = {
    "schema_version": 1,
    "id": "old",
    "trajectory": {"joint_names": VERSION_1_MODEL["joint_names"], "time_from_start": [0.0]},
    "report": {
        "clearance": {"distance": 0.2, "time": 0.0, "links": ["forearm", "hand"]},
        "safety_distance": 0.14,
    },
}


def logged_run(folder: Path, schema_version: str) -> Path:
    """A log of one plan exchange of contract ``schema_version`` (its metadata says so)."""
    run = run_info(VERSION_1_MODEL, "twinarm", "0.1.0", "0.2.0", 64 * 1024)
    with Recorder(folder / f"written-{schema_version}", run) as recorder:
        request = encode({"schema_version": 1, "id": "old", "start": ZEROS, "goal": ZEROS}, JSON)
        recorder.record(
            Exchange("plan", 1, request, JSON, 1, encode(VERSION_1_REPLY, JSON), JSON, True, 2)
        )
        written = recorder.path
    contents = read_log(written)
    name = next(n for n, values in contents.metadata.items() if "schema_version" in values)
    contents.metadata[name] = {**contents.metadata[name], "schema_version": schema_version}
    target = folder / f"version-{schema_version}.mcap"
    write_log(dataclasses.replace(contents, path=target), target)
    return target


def test_a_version_1_log_is_refused_saying_what_changed(tmp_path: Path, capsys) -> None:
    """Needs the version 2 contract (``SCHEMA_VERSION`` 2)."""
    path = logged_run(tmp_path, "1")
    with pytest.raises(ValueError) as error:
        load_cases(path)
    message = str(error.value)
    assert message.startswith(
        f"version-1.mcap was written by contract version 1 (planner 0.2.0); this twinarm "
        f"speaks version {SCHEMA_VERSION} (planner "
    )
    assert "version 1's safety_distance was the least distance between the axes of links" in message
    assert "version 2's is the least surface gap between any two bodies" in message
    assert message.endswith(
        "so its replies cannot be reproduced and it is not replayed. Replay it with the twinarm "
        "version that wrote it, or record the run again"
    )
    assert main(["replay", str(path)]) == 2
    assert capsys.readouterr().err.startswith("twinarm replay: version-1.mcap was written by ")


def test_a_log_of_a_later_version_is_refused_too(tmp_path: Path) -> None:
    later = str(SCHEMA_VERSION + 1)
    path = logged_run(tmp_path, later)
    with pytest.raises(
        ValueError, match=rf"written by contract version {later} \(planner 0\.2\.0\)"
    ):
        next(replay([path]))


def test_a_log_of_this_version_is_replayed_not_refused(tmp_path: Path) -> None:
    """The refusal can fail to happen: the same log stamped with this version loads, and its
    case (a made-up reply) is then compared, not refused."""
    cases, skipped = load_cases(logged_run(tmp_path, str(SCHEMA_VERSION)))
    assert [case.name for case in cases] == ["plan-0001-old"] and skipped == {}


def test_log_info_says_a_log_of_another_version_is_not_replayed(tmp_path: Path, capsys) -> None:
    later = SCHEMA_VERSION + 1
    assert main(["log", "info", str(logged_run(tmp_path, str(later)))]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == (
        f"VERSION   written by contract version {later}, this twinarm speaks "
        f"{SCHEMA_VERSION}: readable, but not replayed (twinarm replay says why)"
    )
    assert main(["log", "info", str(logged_run(tmp_path, str(SCHEMA_VERSION)))]) == 0
    assert "VERSION" not in capsys.readouterr().out


def test_a_refused_log_is_one_failing_pytest_case_with_the_reason(tmp_path: Path) -> None:
    from twinarm.cli.replay_testing import RefusedLog, assert_replays, replay_params

    [param] = replay_params(logged_run(tmp_path, str(SCHEMA_VERSION + 1)))
    assert param.id == f"version-{SCHEMA_VERSION + 1}-refused"
    [case] = param.values
    assert isinstance(case, RefusedLog)
    with pytest.raises(AssertionError, match=r"^version-\d+\.mcap was written by contract"):
        assert_replays(case)
