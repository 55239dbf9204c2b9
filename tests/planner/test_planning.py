"""plan(): input validation with exact messages, and every returned plan against the checker."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import world_checker
from sample_requests import SAMPLE_GOAL, SAMPLE_START
from twinarm.evaluation import checker
from twinarm.evaluation.scenarios import READY_POSTURES
from twinarm.planner import Plan, PlanningError, PlanOptions, plan, preset
from twinarm.planner._errors import IN_COLLISION, INVALID_INPUT, OUT_OF_LIMITS

ENDPOINT = 1e-9
"""rad: first and last samples vs start and goal."""
CLEARANCE = 1e-9
"""Model units: the report's clearance vs the checker's link distance at the same samples."""
SUBPROCESS_TIMEOUT_S = 60.0
"""s: a single plan in a child process (normally ~0.1 s)."""
SUBPROCESS_MEMORY_BYTES = 3 * 2**30
"""Address-space limit of the child process, so a runaway allocation fails there, not here."""
MODEL = preset("dual-iiwa14")
DOCUMENT = MODEL.to_document()
START = np.array(SAMPLE_START)
GOAL = np.array(SAMPLE_GOAL)


def refusal(
    start: object = START, goal: object = GOAL, options: PlanOptions | None = None
) -> PlanningError:
    with pytest.raises(PlanningError) as caught:
        plan(MODEL, start, goal, options)  # type: ignore[arg-type]  # wrong types on purpose
    return caught.value


def perturbed(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Start and goal within +-0.3 rad of the sample request (seeded)."""
    rng = np.random.default_rng(seed)
    return START + rng.uniform(-0.3, 0.3, 14), GOAL + rng.uniform(-0.3, 0.3, 14)


def checker_violations(
    result: Plan, start: np.ndarray, goal: np.ndarray, options: PlanOptions | None = None
) -> list[str]:
    options = options or PlanOptions()
    return checker.plan_violations(
        DOCUMENT,
        start,
        goal,
        result,
        safety_distance=options.safety_distance,
        velocity_scale=options.velocity_scale,
        acceleration_scale=options.acceleration_scale,
        sample_period=options.sample_period,
    )


# --- input errors -------------------------------------------------------------------------------


def test_wrong_length() -> None:
    error = refusal(start=START[:13])
    assert (error.code, error.message) == (
        INVALID_INPUT,
        "start must have 14 joint positions (rad, in the model's joint_names order), "
        "got shape [13]",
    )
    assert error.detail == {"field": "start"}


def test_not_numbers() -> None:
    error = refusal(goal=["a"] * 14)
    assert (error.code, error.message) == (INVALID_INPUT, "goal must be 14 numbers (rad)")


def test_nan_names_the_joint() -> None:
    start = START.copy()
    start[3] = math.nan
    error = refusal(start=start)
    assert (error.code, error.message) == (
        INVALID_INPUT,
        "start[3] (left_joint_4) must be finite, got nan",
    )


def test_out_of_limit_joint_is_named() -> None:
    goal = GOAL.copy()
    goal[8] = 2.5  # right_joint_2, limit +-120 deg = +-2.0944 rad
    error = refusal(goal=goal)
    assert (error.code, error.message) == (
        OUT_OF_LIMITS,
        "goal[8] (right_joint_2) = 2.5 rad is outside its limits [-2.0944, 2.0944]",
    )
    assert error.detail["joint"] == "right_joint_2"


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"velocity_scale": 0.0}, "options.velocity_scale must be in [0.001, 1], got 0.0"),
        ({"velocity_scale": 0.0009}, "options.velocity_scale must be in [0.001, 1], got 0.0009"),
        ({"acceleration_scale": 1.5}, "options.acceleration_scale must be in [0.001, 1], got 1.5"),
        ({"sample_period": math.inf}, "options.sample_period must be in [0.001, 1] s, got inf"),
        (
            {"safety_distance": -0.1},
            "options.safety_distance must be in [0, 1 000 000] model units, got -0.1",
        ),
        (
            {"safety_distance": math.nan},
            "options.safety_distance must be in [0, 1 000 000] model units, got nan",
        ),
        ({"timeout": 0.0}, "options.timeout must be in (0, 600] s, got 0.0"),
        ({"timeout": 600.5}, "options.timeout must be in (0, 600] s, got 600.5"),
        ({"timeout": math.nan}, "options.timeout must be in (0, 600] s, got nan"),
        ({"budget": 0.0}, "options.budget must be in (0, 60] s, got 0.0"),
        ({"velocity_scale": None}, "options.velocity_scale must be in [0.001, 1], got None"),
    ],
)
def test_bad_options_are_refused_by_the_type(options: dict[str, Any], message: str) -> None:
    """Options are checked once, where they are made (the bounds of planner._options)."""
    with pytest.raises(PlanningError) as caught:
        PlanOptions(**options)
    assert (caught.value.code, caught.value.message) == (INVALID_INPUT, message)


def test_start_in_collision_names_the_links() -> None:
    start = START.copy()
    start[[0, 1, 3]] = [-math.pi / 2, 1.2, 0.0]  # left arm leans over the right one
    gaps, _, pairs = world_checker.world_gaps(DOCUMENT, start[None])
    k = int(gaps[0].argmin())
    assert gaps[0, k] < MODEL.safety_distance
    error = refusal(start=start)
    assert (error.code, error.message) == (
        IN_COLLISION,
        f"start: {pairs[k][0]} against {pairs[k][1]}: gap {gaps[0, k]:.3f} m "
        "(least allowed 0.020 m)",
    )


def test_start_with_the_hand_bent_below_the_paper_limit() -> None:
    """Joint 6 turns the hand from the forearm direction by |q_6| (alpha_5 alpha_6 = -+pi/2), so
    q_6 = 100 deg leaves 80 deg between hand and forearm: below the paper preset's 90 deg."""
    model = preset("paper")
    ready = np.array(READY_POSTURES["paper"])
    start = ready.copy()
    start[5] = math.radians(100.0)
    angle = checker.hand_forearm_angle(model.to_document()["arms"][0], start[None, :7])[0]
    assert math.degrees(angle) == pytest.approx(80.0, abs=1e-9)
    with pytest.raises(PlanningError) as caught:
        plan(model, start, ready)
    assert (caught.value.code, caught.value.message) == (
        OUT_OF_LIMITS,
        "start: arm 'first': hand-forearm angle 80.000 deg is below 90 deg",
    )
    assert caught.value.detail["limit"] == 90.0


def test_dual_iiwa14_plans_a_hand_bent_below_ninety_degrees() -> None:
    """The iiwa sets no hand-forearm limit: q_6 = 100 deg (hand-forearm angle 80 deg, within
    joint 6's +-120 deg) at start and goal is planned, and the checker accepts the plan."""
    assert all(arm.min_hand_forearm_angle is None for arm in MODEL.arms)
    start, goal = START.copy(), GOAL.copy()
    start[5] = goal[12] = math.radians(100.0)
    angles = [
        checker.hand_forearm_angle(DOCUMENT["arms"][0], start[None, :7])[0],
        checker.hand_forearm_angle(DOCUMENT["arms"][1], goal[None, 7:])[0],
    ]
    assert np.degrees(angles) == pytest.approx([80.0, 80.0], abs=1e-9)
    result = plan(MODEL, start, goal)
    assert checker_violations(result, start, goal) == []


# --- plans --------------------------------------------------------------------------------------


def test_start_equal_to_goal_is_a_rest_trajectory() -> None:
    """Regression: the path fades the elbows and hands to the strategy's and back, so without
    a special case start == goal made the arms swing away (up to ~1.9 rad per joint) and back
    over ~70 s instead of staying put."""
    result = plan(MODEL, START, START)
    t = result.trajectory
    assert checker_violations(result, START, START) == []
    still = np.broadcast_to(START, t.positions.shape)
    np.testing.assert_allclose(t.positions, still, atol=ENDPOINT)
    assert np.all(t.velocities == 0.0) and np.all(t.accelerations == 0.0)
    assert result.report.duration == t.duration == pytest.approx(0.0, abs=1e-9)


SEEDS = (0, 1, 3, 4)
"""Perturbed requests that plan (the rest of 0-7 too, except seed 2: see below)."""


@pytest.fixture(scope="module", params=SEEDS)
def planned(request: pytest.FixtureRequest) -> tuple[Plan, np.ndarray, np.ndarray]:
    start, goal = perturbed(request.param)
    return plan(MODEL, start, goal), start, goal


def test_plan_passes_the_checker(planned: tuple[Plan, np.ndarray, np.ndarray]) -> None:
    result, start, goal = planned
    assert checker_violations(result, start, goal) == []


def test_plan_starts_and_ends_exactly(planned: tuple[Plan, np.ndarray, np.ndarray]) -> None:
    result, start, goal = planned
    t = result.trajectory
    np.testing.assert_allclose(t.positions[0], start, atol=ENDPOINT, rtol=0)
    np.testing.assert_allclose(t.positions[-1], goal, atol=ENDPOINT, rtol=0)
    assert t.joint_names == MODEL.joint_names
    assert result.report.duration == t.duration


def test_reported_clearance_against_the_checker(
    planned: tuple[Plan, np.ndarray, np.ndarray],
) -> None:
    """The planner checks the samples and, where it cannot certify an interval, points between
    them; so its minimum is at most the checker's minimum over the samples, equal to it when it
    lies on a sample, and never below min_sample - K / 2 for the interval it lies in (K: the
    checker's Lipschitz bound sum_j |dq_j| reach_j of both arms over that interval)."""
    result, _, _ = planned
    c = result.report.clearance
    q = result.trajectory.positions
    gaps, _, pairs = world_checker.world_gaps(DOCUMENT, q)
    at_samples = gaps.min(axis=1)
    assert c.gap <= at_samples.min() + CLEARANCE
    assert c.gap >= MODEL.safety_distance
    assert math.dist(*c.points) == pytest.approx(c.gap, abs=CLEARANCE)
    k = int(np.argmin(np.abs(result.trajectory.time_from_start - c.time)))
    if abs(result.trajectory.time_from_start[k] - c.time) < 1e-12:
        assert c.gap == pytest.approx(at_samples[k], abs=CLEARANCE)
    else:
        reach = np.concatenate([checker.joint_reach(arm) for arm in DOCUMENT["arms"]])
        low = int(np.searchsorted(result.trajectory.time_from_start, c.time)) - 1
        lipschitz = float(np.abs(q[low + 1] - q[low]) @ reach)
        assert c.gap >= min(at_samples[low], at_samples[low + 1]) - lipschitz / 2 - CLEARANCE
    # One clearance per kind, in order, each at most the checker's least of its kind.
    kinds = [kind for kind in ("arm_arm", "world", "self") if any(p[2] == kind for p in pairs)]
    assert [each.kind for each in result.report.clearances] == kinds
    for each in result.report.clearances:
        of_kind = gaps[:, [p[2] == each.kind for p in pairs]].min()
        assert MODEL.safety_distance <= each.gap <= of_kind + CLEARANCE
    assert min(each.gap for each in result.report.clearances) == c.gap
    assert 0.0 <= c.time <= result.trajectory.duration


def test_options_scale_the_limits_and_the_period() -> None:
    options = PlanOptions(
        velocity_scale=0.5, acceleration_scale=0.25, sample_period=0.02, safety_distance=0.03
    )
    start, goal = perturbed(0)
    result = plan(MODEL, start, goal, options)
    assert checker_violations(result, start, goal, options) == []
    assert result.report.safety_distance == 0.03
    assert result.report.duration > plan(MODEL, start, goal).report.duration


def test_plannable_request_is_not_refused_by_the_time_laws_own_rounding() -> None:
    """Regression: seed 2 was refused OUT_OF_LIMITS ("acceleration -3.49067 rad/s^2 ...
    outside [-3.49066, 3.49066]", 3.7e-6 over) because an earlier time law returned its last
    time scaling unchecked."""
    start, goal = perturbed(2)
    result = plan(MODEL, start, goal)
    assert checker_violations(result, start, goal) == []


def test_straight_wrist_start_plans_in_bounded_time_and_memory(tmp_path: Path) -> None:
    """Regression: joint 6 = 0 (straight hand, the iiwa's usual home wrist) in the start.

    When the IK missed the exact singularity, joint 5 came out of atan2 of rounding noise at
    t = 0, the path jumped at its start and the time law tried to allocate ~5.6 GiB. Run in a
    child process with an address-space limit."""
    start = START.copy()
    start[[2, 5]] = [0.3, 0.0]
    code = (
        "import resource, sys, json\n"
        f"resource.setrlimit(resource.RLIMIT_AS, ({SUBPROCESS_MEMORY_BYTES}, "
        f"{SUBPROCESS_MEMORY_BYTES}))\n"
        "import numpy as np\n"
        "from twinarm.planner import plan, preset, PlanningError\n"
        f"start = np.array({start.tolist()!r}); goal = np.array({GOAL.tolist()!r})\n"
        "try:\n"
        "    t = plan(preset('dual-iiwa14'), start, goal).trajectory\n"
        "except PlanningError as e:\n"
        "    print(json.dumps({'code': e.code})); sys.exit(0)\n"
        "np.savez(sys.argv[1], t=t.time_from_start, q=t.positions, v=t.velocities, "
        "a=t.accelerations)\n"
        "print(json.dumps({'code': None}))\n"
    )
    out = tmp_path / "plan.npz"
    result = subprocess.run(
        [sys.executable, "-c", code, str(out)],
        capture_output=True,
        text=True,
        timeout=SUBPROCESS_TIMEOUT_S,
        check=False,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip() == '{"code": null}'
    data = np.load(out)
    assert (
        checker.check_trajectory(DOCUMENT, start, GOAL, data["t"], data["q"], data["v"], data["a"])
        == []
    )


SLOW_START = [
    -2.7358,
    2.0466,
    0.7484,
    -0.0096,
    0.0449,
    -1.0356,
    1.2913,
    1.2871,
    1.3952,
    2.1687,
    0.0772,
    -0.5409,
    0.2667,
    -1.6488,
]
SLOW_GOAL = [
    -2.5259,
    -0.4455,
    -1.7795,
    0.7653,
    1.4618,
    -0.112,
    -2.8804,
    -0.5127,
    -0.369,
    2.9512,
    -1.2059,
    -1.2784,
    1.3684,
    -1.4979,
]
ANSWER_TIME_S = 10.0
"""s: the longest a plan() may take to answer, plan or refusal (design: well under 1 ms for the
analytical stages; ~0.1 s end to end is usual)."""


def test_a_valid_request_is_answered_in_bounded_time() -> None:
    """Regression (performance): this valid request (in limits, hands >= 90 deg, arms apart;
    found by test_properties.py's crossing family) once took ~85 s to be refused: each push
    factor built and verified a ~50 s trajectory before failing on a joint limit."""
    ends = np.array([SLOW_START, SLOW_GOAL])
    assert np.all(checker.link_distance(DOCUMENT, ends)[0] >= MODEL.safety_distance)
    code = (
        "import sys\nfrom twinarm.planner import plan, preset, PlanningError\n"
        "try:\n"
        f"    plan(preset('dual-iiwa14'), {SLOW_START!r}, {SLOW_GOAL!r})\n"
        "except PlanningError as e:\n"
        "    print(e.code)\n"
    )
    try:
        result = subprocess.run(
            [sys.executable, "-c", code],
            capture_output=True,
            text=True,
            timeout=ANSWER_TIME_S,
            check=False,
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"plan() did not answer within {ANSWER_TIME_S} s")
    assert result.returncode == 0, result.stderr[-2000:]


def test_sampled_accelerations_agree_with_the_velocities_where_the_spline_has_a_kink() -> None:
    """Regression from the 3000-scenario evaluation: this crossing scenario's plan had one
    sample interval whose mean acceleration lay outside its two sampled accelerations by more
    than the checker's 2 % of the limit (a spline knot inside a sharp acceleration change)."""
    from old_world import version_1_document, version_1_model
    from twinarm.evaluation.scenarios import crossing_scenarios

    scenario = crossing_scenarios(version_1_document("dual-iiwa14"), 81, 0)[80]
    model = version_1_model("dual-iiwa14")  # the world the scenario was drawn for
    result = plan(model, scenario.start, scenario.goal)
    violations = checker.plan_violations(
        version_1_document("dual-iiwa14"), scenario.start, scenario.goal, result
    )
    assert violations == []


# --- the scene of a request's documents -----------------------------------------------------

CRATE = {"type": "box", "name": "crate", "center": [0.6, 0.0, 0.25], "half_sizes": [0.1, 0.2, 0.15]}


def test_the_same_documents_give_the_same_scene_and_other_ones_another() -> None:
    from twinarm.planner._planning import request_scene

    first = request_scene(MODEL, [dict(CRATE)], ((), ()))
    again = request_scene(MODEL, [dict(CRATE)], ((), ()))
    moved = request_scene(MODEL, [{**CRATE, "center": [0.6, 0.0, 0.25 + 1e-12]}], ((), ()))
    held = request_scene(MODEL, [dict(CRATE)], ([{**CRATE, "center": [0.0, 0.0, 0.1]}], ()))
    assert again is first
    assert moved is not first and moved.pair_count == first.pair_count
    assert held is not first and held.pair_count > first.pair_count


def test_invalid_documents_are_refused_every_time_they_come() -> None:
    from twinarm.planner._planning import request_scene

    wrong = [{**CRATE, "half_sizes": [0.1, -0.2, 0.15]}]
    for _ in range(2):
        with pytest.raises(PlanningError) as caught:
            request_scene(MODEL, wrong, ((), ()))
        assert caught.value.code == INVALID_INPUT
        assert caught.value.detail["path"] == "$.obstacles[0].half_sizes[1]"
