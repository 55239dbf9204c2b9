"""The checker's collision world: reading the documents, the pairs of each kind, the gaps, the
verdicts and the bodies they name. Expected values are derived by hand in the comments or
computed by brute force (dense points on the capsules' axes), never copied from a run."""

from __future__ import annotations

import copy
import itertools
import math
from typing import Any

import numpy as np
import pytest
from twinarm.evaluation import checker
from twinarm.evaluation._world_model import World, WorldError
from twinarm.planner import preset
from world_documents import dual_iiwa14_v2, gripper, paper_v2, version_1

PERIOD = 0.01


def upright() -> np.ndarray:
    """Both dual-iiwa14 arms straight up (every z axis of frames 0-7 points up at q = 0)."""
    return np.zeros(14)


def still(q: np.ndarray) -> tuple[np.ndarray, ...]:
    """A one-sample trajectory at q (14,): times, positions, velocities, accelerations."""
    zero = np.zeros((1, 14))
    return np.zeros(1), q[None], zero, zero


def clearances(doc, q, **world) -> dict[str, checker.Clearance]:
    found = checker.trajectory_clearances(doc, [0.0], np.asarray(q)[None], **world)
    return {c.kind: c for c in found}


def sphere(name: str, center, radius: float) -> dict[str, Any]:
    return {"type": "sphere", "name": name, "center": list(center), "radius": radius}


def box(name: str, center, half, rpy=(0.0, 0.0, 0.0)) -> dict[str, Any]:
    return {
        "type": "box",
        "name": name,
        "center": list(center),
        "half_sizes": list(half),
        "rpy": list(rpy),
    }


# --- reading the documents ----------------------------------------------------------------------


def test_a_version_1_document_gets_four_capsules_and_the_mapped_gap() -> None:
    doc = version_1(preset("dual-iiwa14").to_document())  # link radius 0.06, axis 0.14
    world = World(doc)
    ids = [body.id for body in world.bodies]
    assert ids == [f"{arm}.{link}" for arm in ("left", "right") for link in checker.LINK_NAMES]
    assert checker.surface_gap(doc) == pytest.approx(0.14 - 0.12)
    assert checker.surface_gap(doc, 0.05) == 0.0  # below two radii: no overlap allowed, no more
    # The arm-arm gap is the legacy axis distance less both radii, at any configuration.
    q = np.random.default_rng(3).uniform(-1.5, 1.5, (50, 14))
    axis, _ = checker.link_distance(doc, q)
    gap, _ = checker.least_gaps(world, q, "arm_arm")
    np.testing.assert_allclose(gap, axis - 0.12, atol=1e-12)


def test_the_version_2_dual_iiwa14_pairs() -> None:
    world = World(dual_iiwa14_v2())
    # 4 x 4 links across the arms; 8 links against the table but both columns (allowed); per
    # arm the non-consecutive link pairs column-forearm, column-hand, upper_arm-hand.
    assert len(world.pairs["arm_arm"]) == 16
    assert len(world.pairs["world"]) == 6
    names = {tuple(world.bodies[k].id for k in pair) for pair in world.pairs["self"]}
    assert names == {
        (f"{arm}.{a}", f"{arm}.{b}")
        for arm in ("left", "right")
        for a, b in (("column", "forearm"), ("column", "hand"), ("upper_arm", "hand"))
    }
    assert world.kinds() == ["arm_arm", "world", "self"]


def test_tool_and_held_pairs_follow_the_exclusions() -> None:
    doc = dual_iiwa14_v2()
    doc["arms"][0]["tool"] = gripper()
    held = ([sphere("cup", [0.0, 0.0, 0.3], 0.05)], [])
    world = World(doc, held=held)
    self_pairs = {frozenset(world.bodies[k].id for k in pair) for pair in world.pairs["self"]}
    left = [f"left.tool.{n}" for n in ("palm", "finger_a", "finger_b")] + ["left.held.cup"]
    # The hand (last link) never against the tool or the held cup; tool shapes never against
    # each other nor against the cup; every other link against all of them.
    for body in left:
        assert frozenset(("left.hand", body)) not in self_pairs
        for link in ("column", "upper_arm", "forearm"):
            assert frozenset((f"left.{link}", body)) in self_pairs
    for a, b in itertools.combinations(left, 2):
        assert frozenset((a, b)) not in self_pairs
    # Arm-arm: every left body against every right link.
    assert len(world.pairs["arm_arm"]) == (4 + 4) * 4


def test_allowed_contacts_are_never_checked() -> None:
    doc = dual_iiwa14_v2()
    doc["allowed_contacts"].append(["left.column", "right.column"])
    world = World(doc)
    pairs = {frozenset(world.bodies[k].id for k in pair) for pair in world.pairs["arm_arm"]}
    assert frozenset(("left.column", "right.column")) not in pairs
    assert len(pairs) == 15


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d, o: o.append({"type": "cone", "name": "x"}), "obstacles[0].type: unknown"),
        (lambda d, o: o.append(sphere("x", [0, 0, 0], 0.0)), "obstacles[0].radius: expected"),
        (lambda d, o: o.append(sphere("x", [0, 0, math.nan], 1.0)), "obstacles[0].center"),
        (
            lambda d, o: o.extend([sphere("x", [0, 0, 0], 1.0), sphere("x", [1, 0, 0], 1.0)]),
            "obstacles[1].name: duplicate name 'x'",
        ),
        (
            lambda d, o: o.append(box("b", [0, 0, 0], [1.0, -1.0, 1.0])),
            "obstacles[0].half_sizes",
        ),
        (
            lambda d, o: o.append(
                {"type": "plane", "name": "p", "point": [0, 0, 0], "normal": [0, 0, 0]}
            ),
            "obstacles[0].normal: must not be zero",
        ),
        (
            lambda d, o: d["arms"][0]["tool"].append(
                {"type": "plane", "name": "p", "point": [0, 0, 0], "normal": [0, 0, 1]}
            ),
            "$.arms[0].tool[0].type: a plane cannot be carried",
        ),
        (
            lambda d, o: d["arms"][1].__setitem__("link_radius", 0.1),
            "$.arms[1]: has both link_radius",
        ),
        (
            lambda d, o: d["arms"][0]["links"][2]["end"].__setitem__("frame", 8),
            "$.arms[0].links[2].end.frame",
        ),
    ],
)
def test_unreadable_documents_name_the_field(change, message: str) -> None:
    doc = dual_iiwa14_v2()
    doc["arms"][0]["tool"] = []
    obstacles: list[dict[str, Any]] = []
    change(doc, obstacles)
    with pytest.raises(WorldError) as caught:
        World(doc, obstacles)
    assert message in str(caught.value)


# --- gaps by hand -------------------------------------------------------------------------------


def test_the_table_below_an_arm_that_points_down() -> None:
    # Left arm: joint 2 at 2.0 rad tilts the straight upper arm, forearm and hand 2.0 rad from
    # vertical, so the hand end is at z = 0.36 + 0.946 cos(2.0) = -0.0337; the hand's capsule
    # (radius 0.092) reaches 0.126 below the table. The right arm stands upright.
    q = upright()
    q[1] = 2.0
    found = clearances(dual_iiwa14_v2(), q)
    world = found["world"]
    assert world.bodies == ("left.hand", "world.table")
    assert world.gap == pytest.approx(0.36 + 0.946 * math.cos(2.0) - 0.092, abs=1e-12)
    violations = checker.check_trajectory(dual_iiwa14_v2(), q, q, *still(q))
    message = next(m for m in violations if m.startswith("clearance:"))
    assert "world: sample 0 (t = 0.0 s): left.hand against world.table, gap -0.12" in message


def test_upright_arms_keep_the_table_and_each_other() -> None:
    # Upright: the columns stand on the table (allowed); the nearest other body to the table is
    # the upper arm's capsule, 0.36 - 0.132 above it. The arms' axes are 0.70 apart: the
    # columns' surfaces are 0.70 - 0.30 apart.
    found = clearances(dual_iiwa14_v2(), upright())
    assert found["world"].gap == pytest.approx(0.36 - 0.132, abs=1e-12)
    assert found["arm_arm"].gap == pytest.approx(0.70 - 0.30, abs=1e-12)
    assert found["arm_arm"].bodies == ("left.column", "right.column")
    assert checker.check_trajectory(dual_iiwa14_v2(), upright(), upright(), *still(upright())) == []


def test_a_sphere_and_a_box_obstacle() -> None:
    # Upright left arm on the line x = 0, y = 0.35: upper arm z 0.36-0.78 (r 0.132), forearm
    # 0.78-1.18 (r 0.114). A ball of radius 0.1 at (0.5, 0.35, 0.8) is 0.5004 from the upper
    # arm's end (0.78) and 0.5 from the forearm: gaps 0.2684 and 0.286 (no table here: the
    # upper arm is 0.228 above it).
    doc = dual_iiwa14_v2()
    doc["world"], doc["allowed_contacts"] = [], []
    ball = sphere("ball", [0.5, 0.35, 0.8], 0.1)
    found = clearances(doc, upright(), obstacles=[ball])
    assert found["world"].bodies == ("left.upper_arm", "obstacle.ball")
    assert found["world"].gap == pytest.approx(math.hypot(0.5, 0.02) - 0.1 - 0.132, abs=1e-12)
    # A box of half size 0.05 around the forearm's axis at z = 1.0: the axis runs through its
    # centre, 0.05 deep, so the gap is -0.05 - 0.114.
    crate = box("crate", [0.0, 0.35, 1.0], [0.05, 0.05, 0.05], [0.3, 0.2, 0.1])
    found = clearances(doc, upright(), obstacles=[ball, crate])
    assert found["world"].bodies == ("left.forearm", "obstacle.crate")
    assert found["world"].gap == pytest.approx(-0.05 - 0.114, abs=1e-12)
    violations = checker.check_trajectory(
        doc, upright(), upright(), *still(upright()), obstacles=[ball, crate]
    )
    assert any("left.forearm against obstacle.crate, gap -0.16" in m for m in violations)


def test_held_objects_and_tools_move_with_the_flange() -> None:
    # Upright, the flange frame is the world frame moved to (0, 0.35, 1.306). A held cup of
    # radius 0.05 at 0.3 above the flange and a lamp of radius 0.1 at 0.6 above it: gap 0.15.
    doc = dual_iiwa14_v2()
    lamp = sphere("lamp", [0.0, 0.35, 1.906], 0.1)
    held = ([sphere("cup", [0.0, 0.0, 0.3], 0.05)], [])
    found = clearances(doc, upright(), obstacles=[lamp], held=held)
    assert found["world"].bodies == ("left.held.cup", "obstacle.lamp")
    assert found["world"].gap == pytest.approx(0.15, abs=1e-12)
    # A palm box (top at 1.306 + 0.10) below a ceiling half-space at z = 1.5 (solid above):
    # gap 0.094; a box obstacle above it, bottom at 1.456: gap 0.05 (box to box, face to face).
    doc["arms"][0]["tool"] = [gripper()[0]]
    ceiling = {"type": "plane", "name": "ceiling", "point": [0, 0, 1.5], "normal": [0, 0, -2]}
    found = clearances(doc, upright(), obstacles=[ceiling])
    assert found["world"].bodies == ("left.tool.palm", "obstacle.ceiling")
    assert found["world"].gap == pytest.approx(0.094, abs=1e-12)
    lid = box("lid", [0.0, 0.35, 1.506], [0.2, 0.2, 0.05], [0.0, 0.0, 0.4])
    found = clearances(doc, upright(), obstacles=[lid])
    assert found["world"].bodies == ("left.tool.palm", "obstacle.lid")
    assert found["world"].gap == pytest.approx(0.05, abs=1e-12)


def test_the_paper_torso_is_in_the_world() -> None:
    doc = paper_v2()
    world = World(doc)
    assert {b.id for b in world.bodies if b.arm is None} == {"world.torso", "world.head"}
    assert checker.surface_gap(doc) == 0.0


# --- gaps against brute force -------------------------------------------------------------------


def brute_capsule_gap(a0, a1, ra, b0, b1, rb, n: int = 400) -> tuple[float, float]:
    """Least surface gap of two capsules by dense points on their axes, and its error bound."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    pa, pb = a0 + s * (a1 - a0), b0 + s * (b1 - b0)
    d = np.linalg.norm(pa[:, None] - pb[None], axis=-1).min()
    return float(d - ra - rb), (np.linalg.norm(a1 - a0) + np.linalg.norm(b1 - b0)) / (2 * (n - 1))


@pytest.mark.parametrize("seed", range(3))
def test_capsule_gaps_match_dense_sampling(seed: int) -> None:
    doc = dual_iiwa14_v2()
    world = World(doc)
    rng = np.random.default_rng(seed)
    limits = np.vstack([np.array(arm["position_limits"]) for arm in doc["arms"]])
    q = rng.uniform(limits[:, 0], limits[:, 1], (4, 14))
    placed = world.place(q)
    slot = {b.id: k for k, b in enumerate(b for b in world.bodies if b.shape == "capsule")}
    for kind in ("arm_arm", "self"):
        gaps = world.gaps(placed, kind)
        for p, (i, j) in enumerate(world.pairs[kind]):
            bi, bj = world.bodies[i], world.bodies[j]
            si, sj = slot[bi.id], slot[bj.id]
            for n in range(len(q)):
                expected, bound = brute_capsule_gap(
                    placed.capsule_a[n, si], placed.capsule_b[n, si], bi.radius,
                    placed.capsule_a[n, sj], placed.capsule_b[n, sj], bj.radius,
                )  # fmt: skip
                assert expected - bound - 1e-12 <= gaps[n, p] <= expected + 1e-12


def test_link_ends_are_the_frames_points() -> None:
    # Capsule ends sit at their frames' origins plus the offset turned into the world frame.
    doc = dual_iiwa14_v2()
    doc["arms"][1]["links"][3]["end"]["xyz"] = [0.0, 0.0, 0.05]
    world = World(doc)
    q = np.random.default_rng(4).uniform(-1.0, 1.0, (3, 14))
    placed = world.place(q)
    chain = checker.frames(doc["arms"][1], q[:, 7:])
    hand = [b.id for b in world.bodies if b.shape == "capsule"].index("right.hand")
    np.testing.assert_allclose(placed.capsule_a[:, hand], chain[:, 5, :3, 3], atol=1e-12)
    expected = chain[:, 7, :3, 3] + 0.05 * chain[:, 7, :3, 2]
    np.testing.assert_allclose(placed.capsule_b[:, hand], expected, atol=1e-12)


def test_body_reach_bounds_the_motion_of_every_point() -> None:
    # For a small joint step dq, every defining point of a body moves at most
    # sum_j |dq_j| reach_j (to first order; the step here is small enough to see it).
    doc = dual_iiwa14_v2()
    doc["arms"][0]["tool"] = gripper()
    world = World(doc)
    rng = np.random.default_rng(8)
    for _ in range(20):
        q = rng.uniform(-1.5, 1.5, 14)
        dq = rng.normal(size=14) * 1e-6
        a, b = world.place(q[None]), world.place((q + dq)[None])
        moved = np.linalg.norm(b.capsule_a - a.capsule_a, axis=-1)[0]
        moved = np.maximum(moved, np.linalg.norm(b.capsule_b - a.capsule_b, axis=-1)[0])
        capsules = [body for body in world.bodies if body.shape == "capsule"]
        for k, body in enumerate(capsules):
            own = dq[7 * body.arm : 7 * body.arm + 7]
            assert moved[k] <= np.abs(own) @ body.reach * (1 + 1e-6) + 1e-15, body.id


# --- between samples ----------------------------------------------------------------------------


def test_an_obstacle_passed_through_between_samples_is_found() -> None:
    # The left arm, horizontal (q2 = pi/2) at z = 0.36, swings from heading +0.6 to -0.6 about
    # its column in one sample interval: at heading 0 its forearm lies along +x through the box
    # at (0.6, 0.35, 0.36); at the samples it is 0.6 rad away, clear of it.
    q = np.zeros((2, 14))
    q[:, 0] = 0.6, -0.6
    q[:, 1] = math.pi / 2
    crate = box("crate", [0.6, 0.35, 0.36], [0.03, 0.03, 0.03])
    zero = np.zeros((2, 14))
    trajectory = (np.array([0.0, PERIOD]), q, zero, zero)
    found = checker.check_trajectory(dual_iiwa14_v2(), q[0], q[1], *trajectory, obstacles=[crate])
    kinds = {m.split(":", 1)[0] for m in found}
    assert "clearance between samples" in kinds and "clearance" not in kinds
    message = next(m for m in found if m.startswith("clearance between samples"))
    assert "world:" in message and "obstacle.crate" in message
    least = checker.trajectory_clearances(dual_iiwa14_v2(), trajectory[0], q, obstacles=[crate])
    world = next(c for c in least if c.kind == "world")
    assert world.gap < 0 and 0 < world.time < PERIOD and world.bodies[1] == "obstacle.crate"


def test_the_between_samples_verdict_agrees_with_dense_sampling() -> None:
    # Swings that pass near a ball: a gap 1 % above the dense minimum is reported, 1 % below not.
    # The arm, raised 0.35 rad above horizontal, points at (0.75, 0.35, 0.63) at heading 0,
    # 0.8 from the shoulder; the ball is 0.3 above that. No table here (its gap is constant).
    doc = copy.deepcopy(dual_iiwa14_v2())
    doc["world"], doc["allowed_contacts"] = [], []
    world_ball = sphere("ball", [0.75, 0.35, 0.95], 0.05)
    q = np.zeros((2, 14))
    q[:, 0] = 0.5, -0.5
    q[:, 1] = math.pi / 2 - 0.35
    lam = np.linspace(0.0, 1.0, 4001)[:, None]
    dense_q = q[0] + lam * (q[1] - q[0])
    world = World(doc, [world_ball])
    dense, _ = checker.least_gaps(world, dense_q, "world")
    least = float(dense.min())
    ends, _ = checker.least_gaps(world, q, "world")
    assert least > 0 and ends.min() > least + 0.01
    zero = np.zeros((2, 14))
    for factor, reported in ((1.01, True), (0.99, False)):
        doc["safety_distance"] = factor * least
        found = checker.check_trajectory(
            doc, q[0], q[1], np.array([0.0, PERIOD]), q, zero, zero, obstacles=[world_ball]
        )
        assert any(m.startswith("clearance between samples: world") for m in found) is reported


def test_fast_configuration_verdicts_agree_with_the_exact_gaps() -> None:
    # first_collisions (closed-form capsule pairs, far capsule-box pairs bounded) decides every
    # configuration as the golden-section gaps do, with boxes near and far.
    from twinarm.evaluation.scenarios import READY_POSTURES, _clutter, layout

    doc = dual_iiwa14_v2()
    rng = np.random.default_rng(12)
    obstacles = [*_clutter(rng, layout(doc)), box("slab", [0.6, 0.0, 0.1], [0.2, 0.4, 0.02])]
    world = World(doc, obstacles)
    ready = np.array(READY_POSTURES["dual-iiwa14"])
    q = ready + rng.uniform(-0.6, 0.6, (300, 14))
    valid = []
    for gap in (0.02, 0.06):
        fast = checker.first_collisions(world, q, gap)
        exact = np.ones(len(q), dtype=bool)
        for kind in world.kinds():
            least, _ = checker.least_gaps(world, q, kind)
            exact &= least >= gap - 1e-9
        assert [f is None for f in fast] == exact.tolist()
        valid.append(int(exact.sum()))
    assert valid[0] > valid[1] and valid[0] < len(q)
