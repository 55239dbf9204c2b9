"""The embedded models: they load, and their figures are the paper's and KUKA's.

Expected figures are typed in from the sources (the paper's Table I; KUKA's LBR iiwa 14 R820
specification and the DH lengths of Faria et al. 2018), not from the code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import world_checker
from twinarm.evaluation import checker
from twinarm.planner import PRESETS, PlanningError, RobotModel, preset
from twinarm.planner._errors import INVALID_MODEL
from twinarm.planner._presets import dual_iiwa14_document, paper_document

EXACT = 1e-12
"""Model units / rad: agreement expected up to floating-point rounding."""


@pytest.mark.parametrize("name", PRESETS)
def test_every_preset_loads(name: str) -> None:
    model = preset(name)
    assert isinstance(model, RobotModel)
    RobotModel.from_document(model.to_document())


def test_preset_names_and_default() -> None:
    assert PRESETS == ("default", "paper", "dual-iiwa14")
    assert preset().to_document() == preset("dual-iiwa14").to_document()
    assert preset("default").to_document() == preset("dual-iiwa14").to_document()


def test_unknown_preset_is_refused() -> None:
    with pytest.raises(PlanningError) as caught:
        preset("pr2")
    assert caught.value.code == INVALID_MODEL
    assert caught.value.message == (
        "unknown model preset 'pr2'; choose one of ['default', 'paper', 'dual-iiwa14']"
    )


def test_preset_documents_are_fresh_each_time() -> None:
    # Editing one returned document (e.g. to derive a variant) must not change the preset.
    document = paper_document()
    document["arms"][0]["dh"][2][2] = 1.0
    document["arms"][1]["velocity_limits"][0] = 9.0
    assert paper_document()["arms"][0]["dh"][2][2] == 80.0
    assert preset("paper").arms[1].velocity_limits[0] == 2.0
    assert dual_iiwa14_document() is not dual_iiwa14_document()


@pytest.mark.parametrize("make", [paper_document, dual_iiwa14_document])
def test_the_arms_of_a_preset_document_do_not_share_lists(make) -> None:
    # Both arms have the same figures, but editing one arm must leave the other alone.
    document = make()
    first, second = document["arms"]
    for key in ("dh", "position_limits", "velocity_limits", "acceleration_limits"):
        before = [x[:] if isinstance(x, list) else x for x in second[key]]
        first[key][0] = [7.0] * len(first[key][0]) if isinstance(first[key][0], list) else 7.0
        if isinstance(first[key][1], list):
            first[key][1][0] = 7.0
        assert second[key] == before, key
    first["base"]["xyz"][0] = 7.0
    assert second["base"]["xyz"][0] != 7.0


def test_paper_geometry_is_table_i() -> None:
    model = preset("paper")
    first, second = model.arms
    assert model.units == "paper"
    # Shoulders at (0, 0, 0) and (100, 0, 0).
    np.testing.assert_allclose(first.shoulder, [0, 0, 0], atol=EXACT)
    np.testing.assert_allclose(second.shoulder, [100, 0, 0], atol=EXACT)
    for arm in model.arms:
        assert (arm.upper_arm, arm.forearm, arm.hand) == (80.0, 75.0, 20.0)  # s, f, h
        assert arm.shoulder_offset == 0.0
        # r = 5 on the chain (r_t = 2 r = 10 between wrist axes is two radii and a gap of 0).
        assert [
            (link.name, link.start_frame, link.end_frame, link.radius) for link in arm.links
        ] == [
            ("upper_arm", 1, 3, 5.0),
            ("forearm", 3, 5, 5.0),
            ("hand", 5, 7, 5.0),
        ]
        assert arm.tool == ()
    assert model.safety_distance == 0.0
    # The assumed humanoid: torso, neck and head between the shoulders.
    assert [shape.name for shape in model.world] == ["torso", "neck", "head"]
    # The wrist's second joint (joint 6) allows +-100 deg, enough for the +-90 deg the hand
    # strategy needs.
    np.testing.assert_allclose(first.position_limits[5], np.radians([-100, 100]), atol=EXACT)
    # The paper's hand-forearm rule (a human wrist's): at least 90 deg on both arms.
    assert [arm.min_hand_forearm_angle for arm in model.arms] == [math.pi / 2] * 2


def test_paper_first_joint_axes_point_outward_along_the_shoulder_line() -> None:
    # The first arm's z axis is -x (away from the second shoulder), the second's +x; the straight
    # arms reach 80 + 75 + 20 = 175 outward (checked with the independent checker's kinematics).
    document = preset("paper").to_document()
    first = checker.arm_points(document["arms"][0], np.zeros(7))[0]
    second = checker.arm_points(document["arms"][1], np.zeros(7))[0]
    np.testing.assert_allclose(first[-1], [-175, 0, 0], atol=1e-9)
    np.testing.assert_allclose(second[-1], [275, 0, 0], atol=1e-9)


def test_dual_iiwa14_figures() -> None:
    model = preset("dual-iiwa14")
    assert model.units == "m"
    assert model.joint_names == tuple(
        f"{arm}_joint_{i}" for arm in ("left", "right") for i in range(1, 8)
    )
    left, right = model.arms
    # 0.70 m apart on the table, both facing +x (identity base rotation).
    np.testing.assert_allclose(left.base_xyz - right.base_xyz, [0, 0.70, 0], atol=EXACT)
    for arm in model.arms:
        np.testing.assert_allclose(arm.base_rotation, np.eye(3), atol=EXACT)
        # Faria et al. 2018: d_bs 0.36, d_se 0.42, d_ew 0.40, d_wf 0.126 m.
        assert (arm.shoulder_offset, arm.upper_arm, arm.forearm, arm.hand) == (
            0.36,
            0.42,
            0.40,
            0.126,
        )
        # KUKA LBR iiwa 14 R820 axis ranges and speeds (deg, deg/s).
        np.testing.assert_allclose(
            arm.position_limits[:, 1], np.radians([170, 120, 170, 120, 170, 120, 175]), atol=EXACT
        )
        np.testing.assert_allclose(arm.position_limits[:, 0], -arm.position_limits[:, 1])
        np.testing.assert_allclose(
            arm.velocity_limits, np.radians([85, 85, 100, 75, 130, 135, 135]), atol=EXACT
        )
        # Assumed accelerations: twice the speed limit per second.
        np.testing.assert_allclose(arm.acceleration_limits, 2 * arm.velocity_limits, atol=EXACT)
        # The iiwa 14's collision meshes: how far each housing reaches from its axis.
        assert [
            (link.name, link.start_frame, link.end_frame, link.radius) for link in arm.links
        ] == [
            ("column", 0, 1, 0.150),
            ("upper_arm", 1, 3, 0.132),
            ("forearm", 3, 5, 0.114),
            ("hand", 5, 7, 0.092),
        ]
        assert arm.tool == ()  # no tool by default
        # No hand-forearm limit beyond joint 6's +-120 deg.
        assert arm.min_hand_forearm_angle is None
    assert model.safety_distance == 0.02  # the least surface gap
    # The table top: the half-space below z = 0, on which both base columns stand by design.
    (table,) = model.world
    assert table.name == "table"
    np.testing.assert_array_equal(table.point, [0, 0, 0])
    np.testing.assert_array_equal(table.normal, [0, 0, 1])
    assert model.allowed_contacts == (
        ("left.column", "world.table"),
        ("right.column", "world.table"),
    )


def test_dual_iiwa14_arms_are_apart_at_rest() -> None:
    # Upright arms on vertical lines 0.70 apart: the columns (r 0.150) are 0.40 apart, and the
    # rest of each arm is clear of the table and of itself (the independent world checker).
    document = preset("dual-iiwa14").to_document()
    gaps, _, pairs = world_checker.world_gaps(document, np.zeros((1, 14)))
    by_pair = {(u, v): g for (u, v, _), g in zip(pairs, gaps[0], strict=True)}
    assert by_pair[("left.column", "right.column")] == pytest.approx(0.70 - 0.30, abs=EXACT)
    assert gaps.min() > document["safety_distance"]
    assert by_pair[("left.upper_arm", "world.table")] == pytest.approx(0.36 - 0.132, abs=EXACT)


def test_the_paper_body_keeps_clear_of_the_arms_at_table_i() -> None:
    """Table I's start (elbows out, wrists in front at y = 80) is clear of the assumed torso,
    neck and head (the planner's scene; the independent checker checks the same gaps)."""
    from twinarm.evaluation.scenarios import READY_POSTURES

    document = preset("paper").to_document()
    q = np.array(READY_POSTURES["paper"])[None]
    gaps, _, pairs = world_checker.world_gaps(document, q)
    world = [g for (_, _, kind), g in zip(pairs, gaps[0], strict=True) if kind == "world"]
    assert min(world) > 0
