"""URDF import: the imported document's kinematics equal the URDF chain's, composed
independently (tests/urdf_robots.py), on robots these tests write; chains that are not S-R-S are
refused naming the joint and by how much; limits, capsules, tool and world carry over."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest
from twinarm.planner import PlanningError
from twinarm.planner._urdf_import import DEFAULT_ACCELERATION_PER_VELOCITY, ArmSpec, import_urdf
from twinarm.planner._urdf_shapes import covering_capsule
from urdf_robots import (
    dh_frames,
    homogeneous,
    kinematics_errors,
    rotation_rpy,
    two_arm_urdf,
    urdf_frames,
)

EXACT_M = 1e-9
"""m: the agreement the issue asks of the imported kinematics (positions)."""
EXACT_RAD = 1e-9
"""rad: likewise for angles."""
CONFIGURATIONS = 60
"""Random configurations per check here (bench/urdf_bench.py runs 10,000)."""
SPECS = [ArmSpec("left", "left_base", "left_tip"), ArmSpec("right", "right_base", "right_tip")]
TIPS = ["left_tip", "right_tip"]


def imported(text: str, **options):
    return import_urdf(text, SPECS, **options)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_a_two_arm_robot_on_tilted_bases_imports_with_the_urdfs_kinematics(seed: int) -> None:
    text, _ = two_arm_urdf(seed)
    result = imported(text)
    assert result.tool_frames == {}
    position, angle = kinematics_errors(result.document, text, "world", TIPS, CONFIGURATIONS, seed)
    assert position <= EXACT_M and angle <= EXACT_RAD
    dh = np.array([arm["dh"] for arm in result.document["arms"]])
    assert np.all(dh[:, :, 0] == 0.0)
    assert np.all(np.abs(dh[:, :6, 1]) == math.pi / 2)
    assert np.all(dh[:, [1, 3, 5], 2] == 0.0)
    # The right arm has its own lengths: upper arm, forearm and hand as written.
    assert dh[1, [2, 4, 6], 2] == pytest.approx([0.31, 0.52, 0.07], abs=1e-12)


def test_the_zero_pose_offsets_and_mirrored_axes_are_in_the_rows() -> None:
    # Random link frames make every theta offset non-zero and alpha signs of both kinds.
    text, _ = two_arm_urdf(5)
    dh = np.array([arm["dh"] for arm in imported(text).document["arms"]])
    assert np.all(np.abs(dh[:, :, 3]) > 1e-6)
    assert set(np.sign(dh[:, :6, 1]).ravel()) == {-1.0, 1.0}


def test_a_tip_that_no_dh_frame_can_be_gives_the_flange_and_a_tool_frame() -> None:
    turn = rotation_rpy(np.array([0.0, -math.pi / 2, 0.0]))  # like a tool frame along x
    text, _ = two_arm_urdf(6, tip_turn=turn)
    result = imported(text)
    assert set(result.tool_frames) == {"left", "right"}
    assert any("tip link 'left_tip' is not a DH frame" in w for w in result.warnings)
    position, angle = kinematics_errors(
        result.document, text, "world", TIPS, CONFIGURATIONS, tool_frames=result.tool_frames
    )
    assert position <= EXACT_M and angle <= EXACT_RAD
    for frame in result.tool_frames.values():  # the tip sits on the flange, turned
        assert np.linalg.norm(frame["xyz"]) <= EXACT_M


@pytest.mark.parametrize("joint", [0, 1, 3, 5])
def test_flipped_axes_of_joints_1_2_4_6_import_exactly(joint: int) -> None:
    text, _ = two_arm_urdf(7, flip=(joint,))
    position, angle = kinematics_errors(imported(text).document, text, "world", TIPS, 30)
    assert position <= EXACT_M and angle <= EXACT_RAD


@pytest.mark.parametrize(
    ("joint", "part", "length"), [(2, "upper arm", 0.4), (4, "forearm", 0.39), (6, "hand", 0.11)]
)
def test_flipped_axes_of_joints_3_5_7_are_refused_naming_the_joint(
    joint: int, part: str, length: float
) -> None:
    text, _ = two_arm_urdf(7, flip=(joint,))
    with pytest.raises(PlanningError) as error:
        imported(text)
    message = error.value.message
    assert message.startswith(f"arm 'left': joint {joint + 1} ('left_j{joint + 1}'): ")
    assert f"points back along the {part}" in message
    assert f"(d = {-length:.6g} m)" in message
    assert "theta = q + offset cannot express" in message
    assert error.value.code == "INVALID_MODEL"


def _tilt_joint_4(arm) -> None:
    arm.axes[3] = (arm.axes[3] + 0.05 * arm.axes[2]) / math.hypot(1.0, 0.05)


def _miss_joint(index: int, first: int, second: int, by: float):
    def edit(arm):
        normal = np.cross(arm.axes[first], arm.axes[second])
        return {index: by * normal / np.linalg.norm(normal)}

    return edit


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (
            _tilt_joint_4,
            "arm 'left': joint 4 ('left_j4'): its axis is at "
            f"{math.degrees(math.pi / 2 - math.atan(0.05)):.6g} deg to joint 3's; an S-R-S arm "
            f"needs 90 deg (off by {math.atan(0.05):.3g} rad)",
        ),
        (
            _miss_joint(1, 0, 1, 0.01),
            "arm 'left': joint 2 ('left_j2'): its axis misses joint 1's by 0.01 m (the shoulder "
            "axes must meet in one point)",
        ),
        (
            _miss_joint(2, 1, 2, 0.02),
            "arm 'left': joint 3 ('left_j3'): its axis misses the shoulder (where joints 1 and 2 "
            "meet) by 0.02 m",
        ),
        (
            _miss_joint(4, 3, 4, 0.003),
            "arm 'left': joint 5 ('left_j5'): its axis misses the elbow (where joints 3 and 4 "
            "meet) by 0.003 m",
        ),
        (
            _miss_joint(5, 4, 5, 0.004),
            "arm 'left': joint 6 ('left_j6'): its axis misses joint 5's by 0.004 m (the wrist "
            "axes must meet in one point)",
        ),
    ],
    ids=[
        "joint4-not-perpendicular",
        "joint2-misses",
        "joint3-misses",
        "joint5-misses",
        "joint6-misses",
    ],
)
def test_chains_that_are_not_srs_are_refused_with_the_joint_and_the_miss(edit, expected) -> None:
    text, _ = two_arm_urdf(8, edit=edit)
    with pytest.raises(PlanningError) as error:
        imported(text)
    assert error.value.message == expected


def test_a_chain_of_six_revolute_joints_is_refused() -> None:
    text, _ = two_arm_urdf(9)
    with pytest.raises(PlanningError) as error:
        import_urdf(text, [ArmSpec("left", "left_base", "left_l6"), SPECS[1]])
    assert error.value.message == (
        "arm 'left': the chain from 'left_base' to 'left_l6' has 6 revolute joints "
        "(['left_j1', 'left_j2', 'left_j3', 'left_j4', 'left_j5', 'left_j6']); an S-R-S arm has 7"
    )


@pytest.mark.parametrize("kind", ["prismatic", "continuous"])
def test_a_chain_with_another_joint_type_is_refused_naming_it(kind: str) -> None:
    text, _ = two_arm_urdf(9)
    text = text.replace('name="right_j4" type="revolute"', f'name="right_j4" type="{kind}"')
    with pytest.raises(PlanningError) as error:
        imported(text)
    assert error.value.message.startswith(
        f"arm 'right': joint 'right_j4' is {kind}; an S-R-S arm has 7 revolute joints"
    )


def test_links_that_do_not_connect_are_refused() -> None:
    text, _ = two_arm_urdf(9)
    with pytest.raises(PlanningError, match="link 'left_tip' is not below link 'right_base'"):
        import_urdf(text, [ArmSpec("left", "right_base", "left_tip"), SPECS[1]])
    with pytest.raises(PlanningError, match="has no link 'nowhere'"):
        import_urdf(text, [ArmSpec("left", "nowhere", "left_tip"), SPECS[1]])


def test_malformed_urdf_is_refused_saying_where() -> None:
    with pytest.raises(PlanningError, match="not well-formed XML"):
        import_urdf("<robot><link", SPECS)
    text, _ = two_arm_urdf(9)
    broken = text.replace('<axis xyz="', '<axis xyz="0 0 ', 1)
    with pytest.raises(PlanningError, match=r"joint 'left_j1' <axis xyz> = '0 0 .*' is not 3"):
        imported(broken)


def test_limits_carry_over_and_accelerations_default_with_a_warning() -> None:
    text, arms = two_arm_urdf(10)
    result = imported(text)
    for arm, geometry in zip(result.document["arms"], arms, strict=True):
        assert arm["position_limits"] == [list(pair) for pair in geometry.limits]
        assert arm["velocity_limits"] == geometry.velocities
        assert arm["acceleration_limits"] == [
            DEFAULT_ACCELERATION_PER_VELOCITY * v for v in geometry.velocities
        ]
    assert any("no acceleration limits" in warning for warning in result.warnings)
    given = imported(text, acceleration_limits=5.0)
    assert all(arm["acceleration_limits"] == [5.0] * 7 for arm in given.document["arms"])
    assert not any("acceleration" in warning for warning in given.warnings)
    with pytest.raises(PlanningError, match="one or 7 positive numbers"):
        imported(text, acceleration_limits=[1.0, 2.0])
    document = result.document
    assert document["joint_names"] == [f"{a}_j{i}" for a in ("left", "right") for i in range(1, 8)]
    assert document["units"] == "m" and document["safety_distance"] == 0.02


def primitive_points(geometry: ElementTree.Element) -> tuple[np.ndarray, float]:
    """Points (N, 3) in the collision element's frame whose cover covers the primitive, and the
    extra radius to add: box corners; cylinder rims (the exact capsule meets them at its radius);
    a sphere's centre with its radius."""
    shape = geometry.find("geometry")[0]
    if shape.tag == "box":
        half = np.array([float(v) for v in shape.get("size").split()]) / 2
        return np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half, 0
    if shape.tag == "sphere":
        return np.zeros((1, 3)), float(shape.get("radius"))
    r, half = float(shape.get("radius")), float(shape.get("length")) / 2
    angles = np.linspace(0, 2 * math.pi, 48, endpoint=False)
    rim = np.column_stack([r * np.cos(angles), r * np.sin(angles), np.zeros(48)])
    lift = np.array([0.0, 0.0, half])
    return np.vstack([rim + lift, rim - lift]), 0.0


def test_every_collision_primitive_is_inside_its_links_capsule_at_random_joints() -> None:
    text, _ = two_arm_urdf(11)
    document = imported(text).document
    links = {link.get("name"): link for link in ElementTree.fromstring(text).iter("link")}
    rng = np.random.default_rng(3)
    for arm, tip in zip(document["arms"], TIPS, strict=True):
        for q in rng.uniform(-math.pi, math.pi, (20, 7)):
            frames, urdf = dh_frames(arm, q), urdf_frames(text, "world", tip, q)
            for capsule in arm["links"]:
                a = frames[capsule["start"]["frame"]] @ [*capsule["start"]["xyz"], 1]
                b = frames[capsule["end"]["frame"]] @ [*capsule["end"]["xyz"], 1]
                (element,) = links[capsule["name"]].findall("collision")
                origin = element.find("origin")
                local = homogeneous(
                    rotation_rpy(np.array([float(v) for v in origin.get("rpy").split()])),
                    np.array([float(v) for v in origin.get("xyz").split()]),
                )
                points, extra = primitive_points(element)
                world = (urdf.links[capsule["name"]] @ local)[:3] @ np.column_stack(
                    [points, np.ones(len(points))]
                ).T
                for point in world.T:
                    assert segment_gap(point, a[:3], b[:3]) + extra <= capsule["radius"] + EXACT_M


def segment_gap(point: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance (m) from ``point`` to the segment a-b, by clamped projection."""
    direction = b - a
    length2 = float(direction @ direction)
    t = 0.0 if length2 == 0 else min(1.0, max(0.0, float((point - a) @ direction) / length2))
    return float(np.linalg.norm(point - a - t * direction))


def test_the_world_and_its_allowed_contacts_come_from_links_fixed_to_the_world() -> None:
    text, _ = two_arm_urdf(12)
    document = imported(text).document
    (table,) = document["world"]
    assert table["type"] == "box" and table["name"] == "table"
    assert table["center"] == pytest.approx([0.5, 0.0, -0.05], abs=1e-15)
    assert table["half_sizes"] == pytest.approx([0.6, 0.8, 0.05], abs=1e-15)
    assert table["rpy"] == pytest.approx([0.0, 0.0, 0.1], abs=1e-15)
    allowed = document["allowed_contacts"]
    assert ["left.left_base", "world.table"] in allowed
    assert ["right.right_base", "world.table"] in allowed
    assert ["left.left_base", "right.right_base"] in allowed
    bodies = {f"{arm['name']}.{link['name']}" for arm in document["arms"] for link in arm["links"]}
    assert {body for pair in allowed for body in pair} <= bodies | {"world.table"}


def test_tool_links_give_tool_shapes_in_the_flange_frame() -> None:
    text, _ = two_arm_urdf(13)
    finger = (
        '<link name="finger"><collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry>'
        '<box size="0.02 0.04 0.1"/></geometry></collision><collision><geometry>'
        '<sphere radius="0.01"/></geometry></collision></link><joint name="finger_mount" '
        'type="fixed"><parent link="left_tip"/><child link="finger"/>'
        '<origin xyz="0 0 0.03"/></joint>'
    )
    text = text.replace("</robot>", finger + "</robot>")
    specs = [ArmSpec("left", "left_base", "left_tip", ("finger",)), SPECS[1]]
    document = import_urdf(text, specs).document
    box, sphere = document["arms"][0]["tool"]
    assert (box["type"], box["name"], sphere["type"], sphere["name"]) == (
        "box",
        "finger",
        "sphere",
        "finger_2",
    )
    # The tip is frame 7 here, so the shapes sit in it as written.
    assert box["center"] == pytest.approx([0, 0, 0.08], abs=1e-12)
    assert box["half_sizes"] == pytest.approx([0.01, 0.02, 0.05], abs=1e-15)
    assert sphere["center"] == pytest.approx([0, 0, 0.03], abs=1e-12)
    assert document["arms"][1]["tool"] == []
    assert "left.finger" not in {b for pair in document["allowed_contacts"] for b in pair}


def test_a_tool_link_must_be_fixed_below_the_tip() -> None:
    text, _ = two_arm_urdf(13)
    above = [ArmSpec("left", "left_base", "left_tip", ("left_l6",)), SPECS[1]]
    with pytest.raises(PlanningError, match="link 'left_l6' is not below link 'left_tip'"):
        import_urdf(text, above)
    jaw = (
        '<link name="jaw"><collision><geometry><sphere radius="0.01"/></geometry></collision>'
        '</link><joint name="grip" type="revolute"><parent link="left_tip"/><child link="jaw"/>'
        '<limit lower="0" upper="1" velocity="1"/></joint>'
    )
    text = text.replace("</robot>", jaw + "</robot>")
    with pytest.raises(PlanningError) as error:
        import_urdf(text, [ArmSpec("left", "left_base", "left_tip", ("jaw",)), SPECS[1]])
    assert error.value.message == (
        "arm 'left' tool: link 'jaw' is not fixed to the tip link 'left_tip': joint 'grip' "
        "between them is revolute"
    )


def test_meshes_need_their_vertices_and_get_a_capsule_covering_every_vertex() -> None:
    text, _ = two_arm_urdf(14)
    mesh = (
        '<collision><geometry><mesh filename="package://arm/l3.stl" scale="2 2 2"/>'
        "</geometry></collision>"
    )
    text = text.replace('<link name="left_l3">', f'<link name="left_l3">{mesh}', 1)
    with pytest.raises(
        PlanningError, match=r"link 'left_l3' collision\[0\] is a mesh .*'mesh' extra"
    ):
        imported(text)
    rng = np.random.default_rng(0)
    vertices = rng.normal(size=(500, 3)) * [0.02, 0.03, 0.1]
    document = imported(text, mesh_vertices={"package://arm/l3.stl": vertices}).document
    capsule = document["arms"][0]["links"][3]  # base, l1, l2, then l3's mesh
    assert capsule["name"] == "left_l3"
    q = rng.uniform(-1, 1, 7)
    frames = dh_frames(document["arms"][0], q)
    a = (frames[3] @ [*capsule["start"]["xyz"], 1])[:3]
    b = (frames[3] @ [*capsule["end"]["xyz"], 1])[:3]
    link = urdf_frames(text, "world", "left_tip", q).links["left_l3"]
    world = (link[:3, :3] @ (2 * vertices).T).T + link[:3, 3]
    gaps = [segment_gap(point, a, b) for point in world]
    assert max(gaps) <= capsule["radius"] + EXACT_M
    assert max(gaps) >= capsule["radius"] - 2 * EXACT_M  # the least radius about its axis


def test_covering_capsule_covers_points_and_is_a_sphere_for_a_blob() -> None:
    rng = np.random.default_rng(1)
    for scale in ([0.1, 0.1, 1.0], [1.0, 1.0, 1.0], [0.0, 0.0, 1.0]):
        points = rng.normal(size=(300, 3)) * scale
        a, b, radius = covering_capsule(points)
        assert max(segment_gap(p, a, b) for p in points) <= radius
        assert radius > 0
    a, b, radius = covering_capsule(np.array([[0.0, 0, 1], [0, 0, -1], [1, 0, 0], [-1, 0, 0]]))
    assert radius == pytest.approx(1.0, abs=2e-9) and np.linalg.norm(b - a) <= 1e-12


def test_an_imported_document_loads_in_the_planner() -> None:
    from twinarm.planner import RobotModel

    text, _ = two_arm_urdf(1)
    document = imported(text).document
    back = RobotModel.from_document(document).to_document()
    assert back["joint_names"] == document["joint_names"]
    assert back["allowed_contacts"] == document["allowed_contacts"]
    assert back["safety_distance"] == document["safety_distance"]
    for got, want in zip(back["arms"], document["arms"], strict=True):
        assert got["links"] == want["links"] and got["dh"] == want["dh"]
    ((table, kept),) = zip(document["world"], back["world"], strict=True)
    assert kept["name"] == table["name"] == "table" and kept["type"] == "box"
    for key in ("center", "half_sizes", "rpy"):
        np.testing.assert_allclose(kept[key], table[key], rtol=0, atol=1e-15)


def test_allowed_contacts_are_bodies_fixed_together_or_overlapping_at_the_zero_pose() -> None:
    from twinarm.planner import preset
    from twinarm.planner._urdf_export import export_urdf

    text = export_urdf(preset("dual-iiwa14").to_document())
    specs = [ArmSpec(n, f"{n}_link_0", f"{n}_link_7") for n in ("left", "right")]
    # Straight up at q = 0 the preset's capsules lie on z: column 0-0.36 m (radius 0.150),
    # upper arm 0.36-0.78 (0.132), forearm 0.78-1.18 (0.114), hand 1.18-1.306 (0.092). Column
    # and forearm are 0.42 - 0.150 - 0.114 = 0.156 m apart, upper arm and hand
    # 0.40 - 0.132 - 0.092 = 0.176 m, column and hand 0.82 - 0.242 = 0.578 m.
    bases = [["left.column", "right.column"]]
    assert import_urdf(text, specs).document["allowed_contacts"] == bases
    narrow = import_urdf(text, specs, safety_distance=0.15).document["allowed_contacts"]
    assert narrow == bases
    between = import_urdf(text, specs, safety_distance=0.16).document["allowed_contacts"]
    assert between == [
        ["left.column", "left.forearm"],
        ["right.column", "right.forearm"],
        *bases,
    ]
    wide = import_urdf(text, specs, safety_distance=0.18).document["allowed_contacts"]
    assert wide == [
        ["left.column", "left.forearm"],
        ["left.upper_arm", "left.hand"],
        ["right.column", "right.forearm"],
        ["right.upper_arm", "right.hand"],
        *bases,
    ]
    widest = import_urdf(text, specs, safety_distance=0.6).document["allowed_contacts"]
    assert widest[:3] == [
        ["left.column", "left.forearm"],
        ["left.column", "left.hand"],
        ["left.upper_arm", "left.hand"],
    ]


LINK_NAME = re.compile(r"^[A-Za-z0-9_]+$")
SHAPE_NAME = re.compile(r"^[A-Za-z0-9_.-]{1,64}$")
SHAPE_FIELDS = {
    "sphere": {"type", "name", "center", "radius"},
    "capsule": {"type", "name", "a", "b", "radius"},
    "box": {"type", "name", "center", "half_sizes", "rpy"},
}


def check_shapes(shapes: list[dict], prefix: str) -> set[str]:
    """Contract version 2 shape lists: fields, names, sizes; returns their body ids."""
    names = [shape["name"] for shape in shapes]
    assert len(set(names)) == len(names)
    for shape in shapes:
        assert set(shape) == SHAPE_FIELDS[shape["type"]]
        assert SHAPE_NAME.match(shape["name"])
        sizes = [shape["radius"]] if "radius" in shape else shape["half_sizes"]
        assert all(0 < size <= 1e4 for size in sizes)
        assert all(type(size) is float for size in sizes)  # plain JSON numbers, no numpy
    return {f"{prefix}{name}" for name in names}


@pytest.mark.parametrize("seed", [1, 13, 21])
def test_imported_documents_follow_the_version_2_format(seed: int) -> None:
    text, _ = two_arm_urdf(seed)
    finger = (
        '<link name="finger"><collision><geometry><cylinder radius="0.01" length="0.05"/>'
        '</geometry></collision></link><joint name="finger_mount" type="fixed">'
        '<parent link="left_tip"/><child link="finger"/></joint>'
    )
    text = text.replace("</robot>", finger + "</robot>")
    specs = [ArmSpec("left", "left_base", "left_tip", ("finger",)), SPECS[1]]
    document = import_urdf(text, specs).document
    assert set(document) == {
        "name", "units", "safety_distance", "joint_names", "arms", "world", "allowed_contacts"
    }  # fmt: skip
    assert len(document["joint_names"]) == len(set(document["joint_names"])) == 14
    bodies = check_shapes(document["world"], "world.")
    for arm in document["arms"]:
        assert set(arm) == {
            "name", "base", "dh", "position_limits", "velocity_limits", "acceleration_limits",
            "links", "tool",
        }  # fmt: skip
        assert "link_radius" not in arm
        assert 1 <= len(arm["links"]) <= 16
        names = [link["name"] for link in arm["links"]]
        assert len(set(names)) == len(names) and all(LINK_NAME.match(n) for n in names)
        for link in arm["links"]:
            assert set(link) == {"name", "start", "end", "radius"} and link["radius"] > 0
            for end in (link["start"], link["end"]):
                assert set(end) == {"frame", "xyz"} and 0 <= end["frame"] <= 7
                assert len(end["xyz"]) == 3
        bodies |= {f"{arm['name']}.{name}" for name in names}
        bodies |= check_shapes(arm["tool"], f"{arm['name']}.tool.")
    assert document["arms"][0]["tool"][0]["type"] == "capsule"
    for pair in document["allowed_contacts"]:
        assert len(pair) == 2 and pair[0] != pair[1] and set(pair) <= bodies
    assert len({tuple(sorted(pair)) for pair in document["allowed_contacts"]}) == len(
        document["allowed_contacts"]
    )
