"""The scene's per-body motion bounds (:attr:`~twinarm.planner._scene.Scene.body_reach`) against
the independent checker's kinematics: along straight joint-space lines, no point of a link or a
tool shape moves farther than its bound, the bound is not vacuous, and static bodies do not
move."""

from __future__ import annotations

import numpy as np
import pytest
from twinarm.evaluation import checker
from twinarm.planner import preset
from twinarm.planner._layout import ARMS
from twinarm.planner._model import RobotModel
from twinarm.planner._presets import example_gripper
from twinarm.planner._scene import build_scene

LINES = 120
"""Random straight joint-space lines per preset."""
ALONG = np.linspace(0.0, 1.0, 41)
"""Instants checked along each line (fraction of the line)."""
ON_BODY = np.linspace(0.0, 1.0, 5)
"""Points checked on each link (fraction of the link from its first end)."""
ROUNDING = 1e-12
"""Relative to the bound: rounding of the checker's kinematics."""
CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)


def with_gripper(name: str) -> RobotModel:
    """The preset with the example gripper on both arms (offsets from the flange)."""
    document = preset(name).to_document()
    scale = 1.0 if name == "dual-iiwa14" else 100.0
    for arm in document["arms"]:
        tool = example_gripper()
        for shape in tool:
            for key in ("center", "half_sizes", "a", "b"):
                if key in shape:
                    shape[key] = [scale * v for v in shape[key]]
            if "radius" in shape:
                shape["radius"] *= scale
        arm["tool"] = tool
    return RobotModel.from_document(document)


def body_points(document: dict, arm: int, q: np.ndarray, scene, body: int) -> np.ndarray:
    """Points (N, K, 3) of body ``body`` of the scene at arm configurations q (N, 7), from the
    checker's frames."""
    f = checker.frames(document["arms"][arm], q)  # (N, 8, 4, 4)
    caps = scene.cap_radius.size
    if body < caps:
        ends = []
        for e in range(2):
            frame = int(scene.cap_frames[body, e])
            offset = scene.cap_offsets[body, e]
            ends.append(f[:, frame, :3, 3] + f[:, frame, :3, :3] @ offset)
        return ends[0][:, None] + ON_BODY[None, :, None] * (ends[1] - ends[0])[:, None]
    x = body - caps
    pose = scene.box_pose[x]
    local = pose[:, 3] + (CORNERS * scene.box_half[:, x]) @ pose[:, :3].T  # (8, 3)
    return f[:, 7, None, :3, 3] + np.einsum("nij,kj->nki", f[:, 7, :3, :3], local)


@pytest.mark.parametrize("name", ["paper", "dual-iiwa14"])
@pytest.mark.parametrize("step", [0.05, 0.6])
def test_no_point_of_a_body_moves_farther_than_its_bound(name: str, step: float) -> None:
    model = with_gripper(name)
    document = model.to_document()
    scene = build_scene(model)
    reach = scene.body_reach  # (14, B)
    limits = model.position_limits
    rng = np.random.default_rng(17)
    start = rng.uniform(limits[:, 0], limits[:, 1], (LINES, 14))
    delta = rng.uniform(-step, step, (LINES, 14))
    bound = np.abs(delta) @ reach  # (LINES, B)
    moving = np.flatnonzero(scene.body_arm >= 0)
    assert moving.size == sum(len(a.links) + len(a.tool) for a in model.arms)
    for body in moving:
        arm = int(scene.body_arm[body])
        own = ARMS[arm]
        q = start[:, None, own] + ALONG[None, :, None] * delta[:, None, own]  # (L, T, 7)
        p = body_points(document, arm, q.reshape(-1, 7), scene, body)
        p = p.reshape(LINES, len(ALONG), -1, 3)
        moved = np.linalg.norm(p - p[:, :1], axis=-1).max(axis=(1, 2))
        allowed = bound[:, body]
        assert np.all(moved <= allowed * (1 + ROUNDING) + ROUNDING), scene.ids[body]
        if not scene.ids[body].endswith(".column"):  # a column never moves (bound 0)
            assert (moved > 0.3 * allowed).any(), scene.ids[body]  # the bound is not vacuous
        other = reach[ARMS[1 - arm], body]
        assert not other.any()  # an arm's joints move none of the other arm's bodies


def test_static_bodies_have_no_motion_bound() -> None:
    scene = build_scene(preset("dual-iiwa14"))
    static = scene.body_arm < 0
    assert static.any()
    assert not scene.body_reach[:, static].any()


@pytest.mark.parametrize("name", ["paper", "dual-iiwa14"])
def test_the_fixed_capsule_ends_do_not_move_and_the_columns_and_shoulders_are_fixed(
    name: str,
) -> None:
    """:attr:`~twinarm.planner._scene.Scene.fixed_ends` against the checker's kinematics: an end
    flagged fixed is in one place at random configurations; both ends of each base column and
    the shoulder end of each upper arm are flagged, no hand end is."""
    model = with_gripper(name)
    document = model.to_document()
    scene = build_scene(model)
    fixed = scene.fixed_ends  # (C, 2)
    limits = model.position_limits
    q = np.random.default_rng(5).uniform(limits[:, 0], limits[:, 1], (LINES, 14))
    length = max(float(checker.joint_reach(arm)[0]) for arm in document["arms"])
    for body in np.flatnonzero(scene.cap_arm >= 0):
        arm = int(scene.cap_arm[body])
        f = checker.frames(document["arms"][arm], q[:, ARMS[arm]])  # (N, 8, 4, 4)
        for e in range(2):
            frame = int(scene.cap_frames[body, e])
            point = f[:, frame, :3, 3] + f[:, frame, :3, :3] @ scene.cap_offsets[body, e]
            spread = float(np.linalg.norm(point - point[:1], axis=1).max())
            if fixed[body, e]:
                assert spread <= ROUNDING * length, (scene.ids[body], e)
            else:
                assert spread > 0.01 * length, (scene.ids[body], e)  # none is missed here
    flagged = {(scene.ids[c], e) for c, e in zip(*np.nonzero(fixed), strict=True)}
    for arm in model.arms:
        first, last = (f"{arm.name}.{arm.links[k].name}" for k in (0, -1))
        if first.endswith(".column"):
            assert {(first, 0), (first, 1), (f"{arm.name}.{arm.links[1].name}", 0)} <= flagged
        else:
            assert (first, 0) in flagged  # a shoulder
        assert (last, 1) not in flagged
