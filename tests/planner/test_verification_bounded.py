"""The verification's work is bounded whatever the safety distance.

Regression: a safety distance of exactly the 0.7 m between the two base columns of the default
model made the check between samples subdivide every interval of a slow motion to its deepest
level (24 GB for a 230-byte request): the columns never move, but their motion bound did not
say so, and the pairs that reach the shoulders keep exactly that distance too. In the collision
world the regression is replayed on that model's arms alone: links of radius 0.06 m, no table,
each arm's own pairs allowed to touch, so that the columns' surface gap, 0.58 m, is the
arms' least.
"""

from __future__ import annotations

import numpy as np
import pytest
from sample_requests import SAMPLE_GOAL, SAMPLE_START
from thin_arms import COLUMNS, arms_alone
from twinarm.evaluation import checker
from twinarm.planner import PlanningError, PlanOptions, plan, preset
from twinarm.planner._errors import IN_COLLISION, WORK_LIMIT
from twinarm.planner._layout import ARMS
from twinarm.planner._line_profile import line_samples
from twinarm.planner._scene import build_scene
from twinarm.planner._verification import (
    MAX_REFINED_ROWS,
    SUBDIVISIONS,
    closest_approach,
)

MODEL = arms_alone()
SLOW = {"velocity_scale": 0.01, "acceleration_scale": 0.01, "strategy": "direct"}
"""The reported request's options (besides the safety distance): 2344 samples."""
FIXED_GAP_MESSAGE = (
    "options.safety_distance = 0.58 m is too close to the fixed gap 0.58 m between "
    "left.upper_arm and right.upper_arm (the gap of their parts that no joint moves, which they "
    "never exceed): the check between samples cannot show that a motion from start to goal, "
    "which moves them, keeps it; choose a safety distance below 0.579998014 m (the farther "
    "below, the less the check subdivides)"
)
"""The refusal of the reported request on the thin arms, before any candidate."""


def refusal(options: PlanOptions) -> PlanningError:
    with pytest.raises(PlanningError) as caught:
        plan(MODEL, SAMPLE_START, SAMPLE_GOAL, options)
    return caught.value


def test_no_joint_moves_a_base_column() -> None:
    scene = build_scene(preset("dual-iiwa14"))
    reach = scene.body_reach
    for arm, own in enumerate(ARMS):
        name = MODEL.arms[arm].name
        assert not reach[own, scene.ids.index(f"{name}.column")].any()  # base to shoulder
        assert reach[own, scene.ids.index(f"{name}.upper_arm")].any()  # the upper arm moves


@pytest.mark.parametrize("name", ["paper", "dual-iiwa14"])
def test_the_columns_keep_their_distance_in_every_configuration(name: str) -> None:
    """The checker's kinematics: the column's ends do not move, so a zero bound is exact."""
    model = preset(name)
    document = model.to_document()
    limits = model.position_limits
    q = np.random.default_rng(3).uniform(limits[:, 0], limits[:, 1], (50, 14))
    for arm, own in enumerate(ARMS):
        p = checker.arm_points(document["arms"][arm], q[:, own])
        np.testing.assert_array_equal(p[:, :2], np.broadcast_to(p[:1, :2], p[:, :2].shape))


def test_the_reported_request_is_refused_before_any_candidate() -> None:
    """At the columns' gap, which the shoulders keep too, no motion that moves the upper arms
    can be verified (:mod:`twinarm.planner._fixed_gaps`): refused before the check below runs."""
    error = refusal(PlanOptions(safety_distance=COLUMNS, **SLOW))
    assert error.code == WORK_LIMIT
    assert error.message == FIXED_GAP_MESSAGE
    assert error.detail["field"] == "options.safety_distance"
    assert "tried" not in error.detail


def test_the_check_between_samples_refuses_the_reported_motion_with_bounded_work() -> None:
    """The reported request's straight line, checked as its direct candidate would check it."""
    limits = MODEL.velocity_limits * SLOW["velocity_scale"], MODEL.acceleration_limits * 0.01
    samples = line_samples(np.array(SAMPLE_START), np.array(SAMPLE_GOAL), *limits, 0.01)
    with pytest.raises(PlanningError) as caught:
        closest_approach(build_scene(MODEL), samples.positions, COLUMNS)
    assert caught.value.code == WORK_LIMIT
    assert caught.value.message == (
        f"the check between samples would need more than {MAX_REFINED_ROWS} configurations "
        "(18744 sample intervals still uncertain after 1 subdivisions): the bodies stay only "
        "just at options.safety_distance = 0.58 over much of the motion; choose a safety "
        "distance farther from it"
    )
    assert caught.value.detail["field"] == "options.safety_distance"


def test_a_safety_distance_just_below_the_columns_plans() -> None:
    options = PlanOptions(safety_distance=COLUMNS - 1e-4, **SLOW)
    result = plan(MODEL, SAMPLE_START, SAMPLE_GOAL, options)
    assert result.report.clearance.gap == pytest.approx(COLUMNS, abs=1e-12)
    assert result.report.clearance.bodies == ("left.column", "right.column")


def test_a_safety_distance_just_above_the_columns_is_refused_at_the_start() -> None:
    error = refusal(PlanOptions(safety_distance=COLUMNS + 1e-12, **SLOW))
    assert error.code == IN_COLLISION
    assert error.message == (
        "start: left.column against right.column: gap 0.580 m (least allowed 0.580 m)"
    )


def test_the_refinement_stops_at_its_bound() -> None:
    """A long straight line whose every interval is uncertain: the check adds at most
    MAX_REFINED_ROWS configurations before it refuses."""
    q = np.linspace(SAMPLE_START, SAMPLE_GOAL, MAX_REFINED_ROWS // SUBDIVISIONS)
    with pytest.raises(PlanningError) as caught:
        closest_approach(build_scene(MODEL), q, COLUMNS)
    assert caught.value.code == WORK_LIMIT


def test_a_checkpoint_stops_the_refinement() -> None:
    calls: list[int] = []

    class StopError(Exception):
        pass

    def checkpoint() -> None:
        calls.append(1)
        raise StopError

    q = np.linspace(SAMPLE_START, SAMPLE_GOAL, 300)
    with pytest.raises(StopError):
        closest_approach(build_scene(MODEL), q, COLUMNS - 1e-7, checkpoint=checkpoint)
    assert calls == [1]
