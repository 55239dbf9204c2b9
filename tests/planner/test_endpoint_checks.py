"""The start and goal checks and the limit check of the verification, whatever path a request
takes through plan(): a verified direct motion stands for its own endpoints (its first and last
samples are exactly the start and the goal), every other way checks them first; the refusal is
the same either way."""

from __future__ import annotations

import math

import numpy as np
import pytest
import world_checker
from sample_requests import SAMPLE_GOAL, SAMPLE_START
from twinarm.evaluation.scenarios import READY_POSTURES
from twinarm.planner import PlanningError, PlanOptions, plan, preset
from twinarm.planner._errors import IN_COLLISION, OUT_OF_LIMITS
from twinarm.planner._verification import LIMIT_TOLERANCE, check_limits

MODEL = preset("dual-iiwa14")
START = np.array(SAMPLE_START)
GOAL = np.array(SAMPLE_GOAL)
STRATEGIES = ("auto", "direct", "coordinated", "paper", "fallback")
BUDGET_S = 0.2
"""s: the fallback's budget here (the refusal comes before any search)."""


def in_collision() -> np.ndarray:
    """The sample start with the left arm leaning over the right one."""
    q = START.copy()
    q[[0, 1, 3]] = [-math.pi / 2, 1.2, 0.0]
    return q


BOX = {"type": "box", "name": "box", "center": [0.7, 0.5, 0.15], "half_sizes": [0.1, 0.1, 0.1]}
"""An obstacle in front of the left arm, on the table."""


def refusal(
    start: np.ndarray, goal: np.ndarray, strategy: str, model=MODEL, obstacles=()
) -> PlanningError:
    with pytest.raises(PlanningError) as caught:
        plan(
            model,
            start,
            goal,
            PlanOptions(strategy=strategy, budget=BUDGET_S),
            obstacles=list(obstacles),
        )
    return caught.value


def collision_message(name: str, q: np.ndarray, obstacles=()) -> tuple[str, list[str], float]:
    """The expected message, bodies and gap, from the independent world checker."""
    gaps, _, pairs = world_checker.world_gaps(MODEL.to_document(), q[None], list(obstacles))
    k = int(gaps[0].argmin())
    first, second, _ = pairs[k]
    gap = float(gaps[0, k])
    assert gap < MODEL.safety_distance
    label = f"obstacle {second.split('.', 1)[1]!r}" if second.startswith("obstacle.") else second
    return (
        f"{name}: {first} against {label}: gap {gap:.3f} m (least allowed 0.020 m)",
        [first, second],
        gap,
    )


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_start_in_collision_is_refused_by_every_strategy(strategy: str) -> None:
    error = refusal(in_collision(), GOAL, strategy)
    message, bodies, gap = collision_message("start", in_collision())
    assert (error.code, error.message) == (IN_COLLISION, message)
    assert error.detail["which"] == "start" and error.detail["bodies"] == bodies
    assert error.detail["gap"] == pytest.approx(gap, abs=1e-9)
    assert error.detail["safety_distance"] == MODEL.safety_distance


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_goal_in_collision_is_refused_by_every_strategy(strategy: str) -> None:
    error = refusal(START, in_collision(), strategy)
    message, bodies, _ = collision_message("goal", in_collision())
    assert (error.code, error.message) == (IN_COLLISION, message)
    assert error.detail["which"] == "goal" and error.detail["bodies"] == bodies


def test_both_ends_in_collision_name_the_start() -> None:
    goal = in_collision()
    goal[0] += 0.01
    error = refusal(in_collision(), goal, "auto")
    assert error.detail["which"] == "start"


@pytest.mark.parametrize("strategy", ["auto", "direct", "coordinated"])
def test_a_goal_inside_an_obstacle_names_it(strategy: str) -> None:
    """The left hand reaching into a box on the table: refused as the obstacle, by name."""
    reach = START.copy()
    reach[[0, 1, 3]] = [0.0, 1.0, -1.2]
    gaps, _, pairs = world_checker.world_gaps(MODEL.to_document(), reach[None], [BOX])
    obstacle = [g for (_, v, _), g in zip(pairs, gaps[0], strict=True) if v == "obstacle.box"]
    assert min(obstacle) < 0, "the posture must reach into the box"
    error = refusal(START, reach, strategy, obstacles=[BOX])
    message, bodies, _ = collision_message("goal", reach, [BOX])
    assert (error.code, error.message, error.detail["bodies"]) == (IN_COLLISION, message, bodies)
    assert "against obstacle 'box': gap -" in error.message


@pytest.mark.parametrize("strategy", ["auto", "direct"])
def test_goal_with_the_hand_bent_below_the_paper_limit(strategy: str) -> None:
    model = preset("paper")
    ready = np.array(READY_POSTURES["paper"])
    goal = ready.copy()
    goal[12] = math.radians(100.0)  # the second arm's joint 6: 80 deg hand-forearm angle
    error = refusal(ready, goal, strategy, model)
    assert (error.code, error.message) == (
        OUT_OF_LIMITS,
        "goal: arm 'second': hand-forearm angle 80.000 deg is below 90 deg",
    )


# --- check_limits -------------------------------------------------------------------------------


def motion_at(scale: float, joint: int, quantity: str) -> tuple[np.ndarray, ...]:
    """Time (3,) s and positions, velocities, accelerations (3, 14): three samples at rest but
    for ``quantity`` of ``joint`` at ``scale`` times its limit at the middle sample."""
    time = np.array([0.0, 0.1, 0.2])
    q = np.tile(START, (3, 1))
    v, a = np.zeros((3, 14)), np.zeros((3, 14))
    if quantity == "velocity":
        v[1, joint] = scale * MODEL.velocity_limits[joint]
    else:
        a[1, joint] = scale * MODEL.acceleration_limits[joint]
    return time, q, v, a


@pytest.mark.parametrize("quantity", ["velocity", "acceleration"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_limit_check_at_and_just_beyond_the_slack(quantity: str, sign: float) -> None:
    limits = MODEL.velocity_limits if quantity == "velocity" else MODEL.acceleration_limits
    joint = 9
    time, q, v, a = motion_at(0.0, joint, quantity)
    values = v if quantity == "velocity" else a
    values[1, joint] = sign * (limits[joint] * (1 + LIMIT_TOLERANCE))  # exactly on the bound
    check_limits(MODEL, time, q, v, a, MODEL.velocity_limits, MODEL.acceleration_limits)
    values[1, joint] = np.nextafter(values[1, joint], sign * np.inf)
    with pytest.raises(PlanningError) as caught:
        check_limits(MODEL, time, q, v, a, MODEL.velocity_limits, MODEL.acceleration_limits)
    assert caught.value.code == OUT_OF_LIMITS
    assert caught.value.detail == {
        "joint": MODEL.joint_names[joint],
        "quantity": quantity,
        "time": 0.1,
        "value": float(values[1, joint]),
    }


def test_limit_check_names_the_first_position_beyond_the_limits() -> None:
    time, q, v, a = motion_at(0.0, 0, "velocity")
    q[2, 4] = MODEL.position_limits[4, 1] + 1e-6
    q[1, 11] = MODEL.position_limits[11, 0] - 1e-6
    with pytest.raises(PlanningError) as caught:
        check_limits(MODEL, time, q, v, a, MODEL.velocity_limits, MODEL.acceleration_limits)
    assert caught.value.detail["joint"] == MODEL.joint_names[11]
    assert caught.value.detail["quantity"] == "position"
