"""The collision world: shapes and their errors, the model's links, tool, surroundings and
allowed contacts, version 1 documents, the checked pairs, and the planner's gaps against the
independent world checker (all four shapes, tools, held objects), end to end through plan()."""

from __future__ import annotations

import math

import numpy as np
import pytest
import world_checker
from sample_requests import SAMPLE_GOAL, SAMPLE_START
from twinarm.planner import PlanningError, PlanOptions, RobotModel, plan, preset
from twinarm.planner._errors import INVALID_INPUT, INVALID_MODEL, NO_COLLISION_FREE_PATH
from twinarm.planner._presets import example_gripper
from twinarm.planner._scene import build_scene
from twinarm.planner._world import Box, Capsule, Plane, Sphere, shapes_from_documents
from twinarm.planner.kernels import _pairs as compiled

EXACT = 1e-9
"""Model units: agreement of exact gaps (rounding)."""
OBSTACLES = [
    {"type": "box", "name": "crate", "center": [0.6, 0.0, 0.25], "half_sizes": [0.1, 0.2, 0.15]},
    {"type": "sphere", "name": "ball", "center": [0.4, 0.35, 0.7], "radius": 0.1},
    {
        "type": "capsule",
        "name": "bar",
        "a": [0.3, -0.4, 0.2],
        "b": [0.6, -0.2, 0.7],
        "radius": 0.05,
    },
    {"type": "plane", "name": "wall", "point": [1.1, 0, 0], "normal": [-1, 0, 0.1]},
    {
        "type": "box",
        "name": "tilted",
        "center": [0.2, 0.8, 0.3],
        "half_sizes": [0.05, 0.1, 0.2],
        "rpy": [0.3, -0.2, 0.7],
    },
]
HELD = (
    [{"type": "box", "name": "cup", "center": [0, 0, 0.1], "half_sizes": [0.03, 0.03, 0.05]}],
    [{"type": "sphere", "name": "ball", "center": [0, 0, 0.08], "radius": 0.04}],
)


def gripper_document() -> dict:
    document = preset("dual-iiwa14").to_document()
    for arm in document["arms"]:
        arm["tool"] = example_gripper()
    return document


# --- shapes -------------------------------------------------------------------------------------


def test_shapes_parse_to_their_types_with_unit_normals() -> None:
    shapes = shapes_from_documents(OBSTACLES, "$.obstacles", True)
    assert [type(s) for s in shapes] == [Box, Sphere, Capsule, Plane, Box]
    assert np.linalg.norm(shapes[3].normal) == pytest.approx(1.0, abs=1e-15)
    rotation = shapes[4].rotation
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
    np.testing.assert_array_equal(shapes[0].rotation, np.eye(3))  # rpy defaults to none


@pytest.mark.parametrize(
    ("edit", "path"),
    [
        ({"radius": 0.0}, "$.obstacles[1].radius"),
        ({"radius": -1.0}, "$.obstacles[1].radius"),
        ({"radius": math.nan}, "$.obstacles[1].radius"),
        ({"radius": 2e4}, "$.obstacles[1].radius"),
        ({"center": [0.0, math.inf, 0.0]}, "$.obstacles[1].center[1]"),
        ({"center": [0.0, 0.0]}, "$.obstacles[1].center"),
        ({"center": [0.0, 0.0, 2e6]}, "$.obstacles[1].center[2]"),
        ({"type": "cone"}, "$.obstacles[1].type"),
        ({"name": "bad name"}, "$.obstacles[1].name"),
        ({"name": "crate"}, "$.obstacles[1].name"),  # used twice
        ({"colour": "red"}, "$.obstacles[1]"),
    ],
)
def test_a_malformed_shape_is_refused_at_its_path(edit: dict, path: str) -> None:
    documents = [dict(shape) for shape in OBSTACLES]
    documents[1] = {**documents[1], **edit}
    with pytest.raises(PlanningError) as caught:
        shapes_from_documents(documents, "$.obstacles", True)
    assert caught.value.code == INVALID_INPUT
    assert caught.value.detail["path"] == path
    assert caught.value.message.startswith(path)


def test_zero_normals_and_planes_in_hands_are_refused() -> None:
    plane = {"type": "plane", "name": "p", "point": [0, 0, 0], "normal": [0, 0, 1e-12]}
    with pytest.raises(PlanningError) as caught:
        shapes_from_documents([plane], "$.obstacles", True)
    assert caught.value.detail["path"] == "$.obstacles[0].normal"
    plane["normal"] = [0, 0, 1]
    with pytest.raises(PlanningError) as caught:
        shapes_from_documents([plane], "$.held[0]", False)
    assert "not allowed" in caught.value.message


def test_too_many_obstacles_are_refused_by_plan() -> None:
    many = [
        {"type": "sphere", "name": f"s{k}", "center": [5.0, 5.0, k], "radius": 0.1}
        for k in range(257)
    ]
    with pytest.raises(PlanningError) as caught:
        plan(preset(), SAMPLE_START, SAMPLE_GOAL, obstacles=many)
    assert caught.value.code == INVALID_INPUT and caught.value.detail["path"] == "$.obstacles"


# --- exact primitives against brute force -------------------------------------------------------


def sampled_box_distance(p: np.ndarray, d: np.ndarray, half: np.ndarray) -> float:
    """Least signed distance of 20001 points of the segment to the box (the textbook formula)."""
    x = p + np.linspace(0.0, 1.0, 20001)[:, None] * d
    q = np.abs(x) - half
    return float((np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)).min())


def pair_gaps(
    group: int,
    cap_a: np.ndarray,
    cap_d: np.ndarray,
    box_c: np.ndarray,
    box_r: np.ndarray,
    box_half: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The compiled gaps and closest points of K pairs of one group, pair k between capsule
    (radius 0) or box k and box K + k (primitives coordinate first, one configuration)."""
    count = box_half.shape[1] // 2
    pairs = np.array([[group, k, count + k, k] for k in range(count)], dtype=np.int64)
    shapes = (np.zeros(cap_a.shape[1]), box_half, np.zeros((3, 0)), np.zeros(0))
    geometry = (cap_a[..., None], cap_d[..., None], box_c[..., None], box_r[..., None])
    gaps, points = np.empty((count, 1)), np.empty((count, 1, 2, 3))
    compiled.pair_gaps(pairs, *geometry, *shapes, gaps, points)
    return gaps[:, 0], points[:, 0]


def test_segment_box_is_exact_inside_and_out() -> None:
    rng = np.random.default_rng(4)
    p, d = rng.normal(size=(400, 3)) * 1.5, rng.normal(size=(400, 3)) * 2
    d[:50, 0] = 0.0  # parallel to slabs
    half = rng.uniform(0.1, 1.0, (400, 3))
    pair_half = np.concatenate([np.zeros((400, 3)), half]).T  # pair k: box 400 + k
    box_r = np.broadcast_to(np.eye(3)[:, :, None], (3, 3, 800)).copy()
    got, points = pair_gaps(
        compiled.CX, p.T.copy(), d.T.copy(), np.zeros((3, 800)), box_r, pair_half
    )
    brute = np.array([sampled_box_distance(p[k], d[k], half[k]) for k in range(400)])
    resolution = np.linalg.norm(d, axis=1) / 20000
    assert (got <= brute + EXACT).all() and (got >= brute - resolution - EXACT).all()
    assert (got < 0).any() and (got > 0).any()
    outside = got > 0
    on_segment, on_box = points[:, 0], points[:, 1]
    np.testing.assert_allclose(np.linalg.norm(on_segment - on_box, axis=1)[outside], got[outside])


def test_box_box_is_the_least_edge_distance_or_negative_when_overlapping() -> None:
    eye = np.eye(3)
    turn = np.array([[1, -1, 0], [1, 1, 0], [0, 0, math.sqrt(2)]]) / math.sqrt(2)
    centres = np.array([[0.0, 0, 0]] * 3 + [[2.0, 0.3, 0.0], [2.0, 0.0, 0.0], [0.8, 0.0, 0.0]])
    rotations = np.stack([eye, eye, eye, eye, turn, eye], axis=-1)
    half = np.full((3, 6), 0.5)
    got, _ = pair_gaps(compiled.XX, np.zeros((3, 0)), np.zeros((3, 0)), centres.T, rotations, half)
    assert float(got[0]) == pytest.approx(1.0, abs=EXACT)  # faces 1.0 apart
    assert float(got[1]) == pytest.approx(1.5 - 0.5 * math.sqrt(2), abs=EXACT)  # an edge
    assert float(got[2]) == pytest.approx(-0.2, abs=EXACT)


# --- the scene against the independent checker ---------------------------------------------------


@pytest.mark.parametrize("name", ["dual-iiwa14", "paper"])
def test_every_pair_and_gap_is_the_checkers(name: str) -> None:
    """All pairs (ids and kinds) and all gaps of random configurations with every shape kind,
    the example gripper and held objects (dual-iiwa14), the torso and head (paper)."""
    if name == "dual-iiwa14":
        document, obstacles, held = gripper_document(), OBSTACLES, HELD
    else:
        document, obstacles, held = preset("paper").to_document(), [], ([], [])
    model = RobotModel.from_document(document)
    scene = build_scene(
        model,
        shapes_from_documents(obstacles, "o", True),
        tuple(shapes_from_documents(h, "h", False) for h in held),  # type: ignore[arg-type]
    )
    limits = model.position_limits
    q = np.random.default_rng(6).uniform(limits[:, 0], limits[:, 1], (400, 14))
    expected, slack, pairs = world_checker.world_gaps(document, q, obstacles, held)
    kinds = ("arm_arm", "world", "self")
    ours = {
        (scene.ids[u], scene.ids[v]): (k, kinds[scene.pair_kind[k]])
        for k, (u, v) in enumerate(scene.pair_bodies)
    }
    assert set(ours) == {(u, v) for u, v, _ in pairs}
    assert all(ours[u, v][1] == kind for u, v, kind in pairs)
    got = scene.gaps(scene.geometry(q))
    for column, (u, v, _) in enumerate(pairs):
        mine, theirs = got[ours[u, v][0]], expected[:, column]
        clear = theirs > 0  # overlapping boxes: the depths are defined differently
        assert (mine <= theirs + EXACT).all(), (u, v)
        assert (mine[clear] >= theirs[clear] - slack[clear, column] - EXACT).all(), (u, v)


def test_the_same_obstacles_get_the_scene_built_for_them_and_others_a_new_one() -> None:
    model = preset("dual-iiwa14")
    first = build_scene(model, shapes_from_documents(OBSTACLES, "o", True))
    assert build_scene(model, shapes_from_documents(OBSTACLES, "o", True)) is first
    moved = [{**OBSTACLES[0], "center": [0.6, 0.0, 0.26]}, *OBSTACLES[1:]]
    other = build_scene(model, shapes_from_documents(moved, "o", True))
    assert other is not first and other.box_pose[0, :, 3].tolist() == [0.6, 0.0, 0.26]
    renamed = [{**OBSTACLES[0], "name": "other"}, *OBSTACLES[1:]]
    other = build_scene(model, shapes_from_documents(renamed, "o", True))
    assert other is not first and "obstacle.other" in other.ids


def test_the_pair_rules() -> None:
    """Self pairs skip consecutive links, the last link against the tool and held objects, and
    tool and held against each other; the allowed contacts are never checked."""
    model = RobotModel.from_document(gripper_document())
    scene = build_scene(model, (), (shapes_from_documents(HELD[0], "h", False), ()))
    pairs = {(scene.ids[u], scene.ids[v]) for u, v in scene.pair_bodies}
    assert ("left.column", "left.forearm") in pairs and ("left.upper_arm", "left.hand") in pairs
    assert ("left.column", "left.upper_arm") not in pairs  # consecutive
    assert ("left.tool.palm", "left.hand") not in pairs and (
        "left.hand",
        "left.tool.palm",
    ) not in pairs
    assert ("left.forearm", "left.tool.palm") in pairs
    assert ("left.held.cup", "left.tool.palm") not in pairs
    assert ("left.tool.palm", "left.held.cup") not in pairs
    assert ("left.column", "world.table") not in pairs  # allowed contact
    assert ("left.upper_arm", "world.table") in pairs
    assert ("left.held.cup", "right.tool.finger_a") in pairs  # arm against arm


# --- model documents ----------------------------------------------------------------------------


def version_1_document() -> dict:
    document = preset("dual-iiwa14").to_document()
    document["safety_distance"] = 0.14
    del document["world"], document["allowed_contacts"]
    for arm in document["arms"]:
        del arm["links"]
        arm["link_radius"] = 0.06
    return document


def test_a_version_1_document_loads_as_four_capsules_and_a_gap() -> None:
    model = RobotModel.from_document(version_1_document())
    assert model.safety_distance == pytest.approx(0.14 - 2 * 0.06, abs=1e-15)
    assert model.world == () and model.allowed_contacts == ()
    for arm in model.arms:
        assert [(x.name, x.start_frame, x.end_frame, x.radius) for x in arm.links] == [
            ("column", 0, 1, 0.06),
            ("upper_arm", 2, 3, 0.06),
            ("forearm", 3, 5, 0.06),
            ("hand", 5, 7, 0.06),
        ]
    # Written back as version 2, it loads to the same model.
    again = RobotModel.from_document(model.to_document())
    assert again.to_document() == model.to_document()


@pytest.mark.parametrize(
    ("edit", "path"),
    [
        (lambda d: d["arms"][0].update(link_radius=0.06), "$.arms[0].link_radius"),
        (
            lambda d: d["arms"][1]["links"][0]["start"].update(frame=8),
            "$.arms[1].links[0].start.frame",
        ),
        (lambda d: d["arms"][0]["links"][1].update(name="column"), "$.arms[0].links[1].name"),
        (lambda d: d["arms"][0].update(links=[]), "$.arms[0].links"),
        (lambda d: d["world"][0].update(radius=1.0), "$.world[0]"),
        (
            lambda d: d["allowed_contacts"].append(["left.column", "left.nose"]),
            "$.allowed_contacts[2][1]",
        ),
        (
            lambda d: d["arms"][0].update(
                tool=[{"type": "plane", "name": "p", "point": [0, 0, 0], "normal": [0, 0, 1]}]
            ),
            "$.arms[0].tool[0]",
        ),
    ],
)
def test_bad_world_fields_of_a_model_are_refused_at_their_path(edit, path: str) -> None:
    document = preset("dual-iiwa14").to_document()
    edit(document)
    with pytest.raises(PlanningError) as caught:
        RobotModel.from_document(document)
    assert caught.value.code == INVALID_MODEL
    assert caught.value.detail["path"] == path, caught.value.message


# --- planning in the world ----------------------------------------------------------------------


def world_clear(document: dict, q: np.ndarray, obstacles=(), held=([], [])) -> float:
    gaps, slack = world_checker.least_gap(document, q, list(obstacles), held)
    return float((gaps - slack).min())


BLOCK = {
    "type": "box",
    "name": "block",
    "center": [0.75, 0.0, 0.55],
    "half_sizes": [0.06, 0.12, 0.06],
}
"""A box between the hands' straight paths of the sample request."""


def test_a_plan_around_an_obstacle_keeps_the_gap_on_the_checker() -> None:
    model = preset("dual-iiwa14")
    document = model.to_document()
    result = plan(model, SAMPLE_START, SAMPLE_GOAL, obstacles=[BLOCK])
    assert world_clear(document, result.trajectory.positions, [BLOCK]) >= model.safety_distance
    kinds = [c.kind for c in result.report.clearances]
    assert kinds == ["arm_arm", "world", "self"]
    assert result.report.clearances[1].gap >= model.safety_distance


def test_a_held_object_is_checked_and_moves_with_the_hand() -> None:
    """A long bar in the left hand reaches the right arm on the straight line that is clear
    without it."""
    model = preset("dual-iiwa14")
    bar = [
        {
            "type": "capsule",
            "name": "bar",
            "a": [0, -0.5, 0.05],
            "b": [0, 0.5, 0.05],
            "radius": 0.03,
        }
    ]
    start = np.array(SAMPLE_START)
    with_bar = [
        g for g in world_checker.world_gaps(model.to_document(), start[None], [], (bar, []))[0][0]
    ]
    if min(with_bar) < model.safety_distance:
        with pytest.raises(PlanningError) as caught:
            plan(model, SAMPLE_START, SAMPLE_GOAL, PlanOptions(strategy="direct"), held=(bar, []))
        assert "left.held.bar" in caught.value.message
    else:
        result = plan(model, SAMPLE_START, SAMPLE_GOAL, held=(bar, []))
        q = result.trajectory.positions
        assert world_clear(model.to_document(), q, [], (bar, [])) >= model.safety_distance


def test_coordinated_refuses_an_arm_whose_own_line_hits_an_obstacle() -> None:
    """The left arm swings outward over a box at its wrist's halfway point: no timing helps,
    and the refusal says which arm."""
    from twinarm.planner._kinematics import pair_points

    model = preset("dual-iiwa14")
    start = np.array(SAMPLE_START)
    goal = start.copy()
    goal[0] = 1.0
    middle = pair_points(model, ((start + goal) / 2)[None])[0, 0]
    box = {"type": "box", "name": "box", "center": middle[3].tolist(), "half_sizes": [0.04] * 3}
    ends = world_checker.world_gaps(model.to_document(), np.stack([start, goal]), [box])[0]
    assert ends.min() >= model.safety_distance, "the ends must be clear of the box"
    with pytest.raises(PlanningError) as caught:
        plan(model, start, goal, PlanOptions(strategy="coordinated"), obstacles=[box])
    assert caught.value.code == NO_COLLISION_FREE_PATH
    assert caught.value.message.startswith(
        "coordinated: the own straight joint line of arm 'left' is not clear"
    )
    assert caught.value.detail["arm"] == "left"


def test_the_same_request_with_obstacles_gives_the_same_bits() -> None:
    model = preset("dual-iiwa14")
    first = plan(model, SAMPLE_START, SAMPLE_GOAL, obstacles=[BLOCK])
    again = plan(model, SAMPLE_START, SAMPLE_GOAL, obstacles=[BLOCK])
    assert first.trajectory.positions.tobytes() == again.trajectory.positions.tobytes()
    assert first.report.clearances == again.report.clearances
