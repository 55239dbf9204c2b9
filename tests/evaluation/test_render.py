"""``twinarm render``: a PNG from a reply file and from a logged reply; bad input exits 2."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from twinarm.cli.main import main
from twinarm.evaluation import baseline, checker, render
from twinarm.planner import preset

pytest.importorskip("matplotlib")

GOLDEN = Path(__file__).resolve().parents[1] / "cli" / "golden" / "golden.mcap"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
READY = [-0.4, 0.5, 0.0, -1.9, 0.0, -0.5, 0.0, 0.4, 0.5, 0.0, -1.9, 0.0, -0.5, 0.0]


@pytest.fixture(scope="module")
def reply_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A plan-reply-shaped JSON file: the naive motion from the ready posture, arms parting."""
    model = preset("default")
    goal = np.array(READY)
    goal[0], goal[7] = 0.2, -0.2
    motion = baseline.straight_line(
        np.array(READY), goal, model.velocity_limits, model.acceleration_limits
    )
    reply = {
        "id": "t",
        "trajectory": {
            "joint_names": list(model.joint_names),
            "time_from_start": motion.time_from_start.tolist(),
            "positions": motion.positions.tolist(),
        },
        "report": {
            "safety_distance": 0.14,
            "intermediate_points": [[{"wrist": [0.5, 0.2, 0.4]}], [{"wrist": [0.5, -0.2, 0.4]}]],
        },
    }
    path = tmp_path_factory.mktemp("render") / "plan.json"
    path.write_text(json.dumps(reply))
    return path


def test_render_a_reply_file(tmp_path: Path, reply_file: Path) -> None:
    out = tmp_path / "plan.png"
    assert main(["render", str(reply_file), "-o", str(out), "--instants", "3"]) == 0
    assert out.read_bytes()[:8] == PNG_MAGIC
    assert 5_000 < out.stat().st_size < 400_000


def test_render_a_logged_reply_with_the_logs_model(tmp_path: Path) -> None:
    out = tmp_path / "logged.png"
    assert main(["render", "--log", str(GOLDEN), "--index", "1", "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == PNG_MAGIC
    reply, model_doc = render.load_logged_reply(GOLDEN, 1)
    assert model_doc["name"] == "dual-iiwa14"
    assert len(reply["trajectory"]["positions"][0]) == 14


def test_clearance_series_is_the_checkers(reply_file: Path) -> None:
    reply = render.load_reply(reply_file)
    doc = preset("default").to_document()
    positions = np.asarray(reply["trajectory"]["positions"])
    series = render.clearance_series(doc, positions)
    assert series.shape == (len(positions),)
    k = len(positions) // 2
    assert series[k] == checker.link_distance(doc, positions[k])[0][0]


@pytest.mark.parametrize(
    "argv",
    [
        ["render"],  # neither a file nor a log
        ["render", "--log", str(GOLDEN), "--index", "999"],
        ["render", "missing.json"],
    ],
)
def test_bad_input_exits_2(
    tmp_path: Path, argv: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*argv, "-o", str(tmp_path / "x.png")]) == 2
    assert capsys.readouterr().err.startswith("twinarm render: ")
    assert not (tmp_path / "x.png").exists()


def test_a_non_reply_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text('{"trajectory": {"positions": []}}')
    with pytest.raises(ValueError, match="the trajectory has no time_from_start"):
        render.load_reply(bad)
