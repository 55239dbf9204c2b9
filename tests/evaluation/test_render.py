"""``twinarm render``: a PNG from a reply file and from a logged reply, with the arms' bodies,
the surroundings and the request's obstacles; the gap series against gaps computed in the test;
bad input exits 2. The model documents are version 2 ones built in the tests."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from picture_documents import dual_arm_document, frames, in_frame
from twinarm.cli.main import main
from twinarm.evaluation import baseline, render
from twinarm.log import _bodies as bodies

pytest.importorskip("matplotlib")

GOLDEN = Path(__file__).resolve().parents[1] / "cli" / "golden" / "golden.mcap"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
READY = [-0.4, 0.5, 0.0, -1.9, 0.0, -0.5, 0.0, 0.4, 0.5, 0.0, -1.9, 0.0, -0.5, 0.0]


OBSTACLES = [
    {
        "type": "box",
        "name": "crate",
        "center": [0.7, 0, 0.3],
        "half_sizes": [0.1, 0.2, 0.05],
        "rpy": [0, 0, 0.4],
    },
    {"type": "sphere", "name": "ball", "center": [0.5, 0.4, 1.2], "radius": 0.07},
]


@pytest.fixture(scope="module")
def reply_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A plan-reply-shaped JSON file: the naive motion from the ready posture, arms parting."""
    goal = np.array(READY)
    goal[0], goal[7] = 0.2, -0.2
    motion = baseline.straight_line(np.array(READY), goal, np.full(14, 1.5), np.full(14, 3.0))
    reply = {
        "id": "t",
        "trajectory": {
            "joint_names": dual_arm_document()["joint_names"],
            "time_from_start": motion.time_from_start.tolist(),
            "positions": motion.positions.tolist(),
        },
        "report": {
            "safety_distance": 0.02,
            "intermediate_points": [[{"wrist": [0.5, 0.2, 0.4]}], [{"wrist": [0.5, -0.2, 0.4]}]],
        },
    }
    path = tmp_path_factory.mktemp("render") / "plan.json"
    path.write_text(json.dumps(reply))
    return path


def test_render_a_reply_file_with_its_model_and_scene(tmp_path: Path, reply_file: Path) -> None:
    """Needs the version 2 planner (to read the model file) and checker."""
    model = tmp_path / "model.json"
    model.write_text(json.dumps(dual_arm_document(tool=True)))
    scene = tmp_path / "scene.json"
    cup = {"type": "sphere", "name": "cup", "center": [0, 0, 0.2], "radius": 0.04}
    scene.write_text(json.dumps({"obstacles": OBSTACLES, "held": [[cup], []]}))
    out = tmp_path / "plan.png"
    argv = ["render", str(reply_file), "-m", str(model), "--scene", str(scene), "-o", str(out)]
    assert main([*argv, "--instants", "3"]) == 0
    assert out.read_bytes()[:8] == PNG_MAGIC
    assert 5_000 < out.stat().st_size < 400_000


def test_draw_a_version_2_document_with_obstacles(tmp_path: Path, reply_file: Path) -> None:
    """Needs the version 2 checker."""
    reply = render.load_reply(reply_file)
    out = render.draw(
        dual_arm_document(tool=True), reply, tmp_path / "p.png", 2, scene={"obstacles": OBSTACLES}
    )
    assert out.read_bytes()[:8] == PNG_MAGIC


def test_render_a_logged_reply_with_the_logs_model(tmp_path: Path) -> None:
    out = tmp_path / "logged.png"
    assert main(["render", "--log", str(GOLDEN), "--index", "1", "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == PNG_MAGIC
    reply, model_doc, scene = render.load_logged_reply(GOLDEN, 1)
    assert model_doc["name"] == "dual-iiwa14"
    assert len(reply["trajectory"]["positions"][0]) == 14
    assert scene == {}  # the golden requests have no obstacles


def test_the_world_gap_series_against_the_table(reply_file: Path) -> None:
    """The world series is the least height of the link capsules above the table plane
    (columns excluded: they stand on it by design), computed here from the test's own forward
    kinematics. Needs the version 2 checker."""
    doc = dual_arm_document()
    positions = np.asarray(render.load_reply(reply_file)["trajectory"]["positions"])
    series = render.gap_series(doc, positions)
    assert list(series) == ["arm_arm", "world", "self"]
    assert all(gaps.shape == (len(positions),) for gaps in series.values())
    for k in (0, len(positions) // 2, len(positions) - 1):
        heights = []
        for m, arm in enumerate(doc["arms"]):
            F = frames(arm, positions[k, 7 * m : 7 * m + 7])
            for link in arm["links"][1:]:
                ends = [
                    in_frame(F[e["frame"]], e.get("xyz", [0, 0, 0]))
                    for e in (link["start"], link["end"])
                ]
                heights.append(min(p[2] for p in ends) - link["radius"])
        assert series["world"][k] == pytest.approx(min(heights), abs=1e-9)
    no_world = render.gap_series(dual_arm_document(world=False), positions)
    assert list(no_world) == ["arm_arm", "self"]


def test_box_corners_follow_the_rotation() -> None:
    c, s = np.cos(0.4), np.sin(0.4)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    box = bodies.PlacedBox(
        "obstacle.crate", np.array([0.7, 0.0, 0.3]), rotation, np.array([0.1, 0.2, 0.05])
    )
    corners = render.box_corners(box)
    local = (corners - box.center) @ rotation  # back in the box's own axes
    assert sorted(map(tuple, np.round(np.abs(local), 12))) == [(0.1, 0.2, 0.05)] * 8
    assert len({tuple(np.sign(v)) for v in local}) == 8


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


def test_a_logged_reply_comes_with_its_requests_obstacles(tmp_path: Path, reply_file: Path) -> None:
    """The scene drawn for a logged plan is the one its request carried."""
    from twinarm.log.recorder import Exchange, Recorder, run_info
    from twinarm.schemas._codec import JSON, MSGPACK, encode

    document = dual_arm_document()
    reply = render.load_reply(reply_file)
    held = [[], [{"type": "sphere", "name": "cup", "center": [0, 0, 0.1], "radius": 0.04}]]
    request = {"start": READY, "goal": READY, "obstacles": OBSTACLES, "held": held}
    with Recorder(tmp_path / "logs", run_info(document, "twinarm", "x", "y", 65536)) as recorder:
        recorder.record(
            Exchange(
                "plan", 1, encode(request, MSGPACK), MSGPACK, 1, encode(reply, JSON), JSON, True, 2
            )
        )
    logged, model_doc, scene = render.load_logged_reply(recorder.path, 0)
    assert model_doc == document
    assert scene == {"obstacles": OBSTACLES, "held": held}
    assert logged["trajectory"]["positions"] == reply["trajectory"]["positions"]
