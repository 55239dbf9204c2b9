"""The paper's example (Table I -> Table II), then the full planner on the same scenario.

Run: ``python examples/05_paper_scenario.py``. Prints the reproduced Table II next to the paper's,
then what ``plan()`` makes of the scenario.

Table I, with two corrections (design section 1 and tests/planner/test_table2.py): the second
start wrist is (100, 80, -10), and the second start hand (100, 77.52, -29.85) (printed +29.85,
which is 39.9 from that wrist instead of h = 20). Table I gives no goal elbows and no joint 7:
joint 7 is 0, and the goal elbows are first the paper's stage 2 (Table II's P_e,e, which make
the upper arms intersect), then the planner's stage 2, whose coincident-centres case puts one
elbow over and one under (``twinarm.planner.method``). Where the rounded Table I hand bends the
hand-forearm angle below 90 deg, the hand is turned onto the 90 deg limit.
"""

from __future__ import annotations

import math

import numpy as np
from twinarm.planner import ArmModel, PlanningError, PlanOptions, RobotModel, plan, preset
from twinarm.planner.method import (
    elbow_circles,
    over_side,
    plan_wrists,
    side_of,
    solve,
    strategy_elbows,
    strategy_hand,
)

START_WRISTS = np.array([[0.0, 80.0, -10.0], [100.0, 80.0, -10.0]])
START_HANDS = np.array([[0.0, 82.48, 9.85], [100.0, 77.52, -29.85]])
GOAL_WRISTS = np.array([[100.0, 100.0, 10.0], [0.0, 100.0, 10.0]])
GOAL_HANDS = np.array([[100.0, 101.99, -9.90], [0.0, 98.01, 29.90]])
PAPER_TABLE_2 = {
    "P_e,m": ((-24.02, 75.76, 9.11), (122.87, 76.27, -7.73)),
    "P_w,m": ((50.00, 86.46, 3.54), (50.00, 93.54, -3.54)),
    "P_h,m": ((51.28, 87.99, 23.44), (49.23, 95.13, -23.46)),
    "P_e,e": ((74.12, 29.96, 0.14), (25.88, 29.96, 6.11)),
}
BRANCHES = (1, -1, 1)
"""IK branch signs (shoulder, elbow, wrist) of both arms at start and goal: inside the limits."""
R_T = 10.0


def fmt(v: np.ndarray | tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{x:7.2f}" for x in v) + ")"


def push_wrists(model_arms: tuple[ArmModel, ArmModel]) -> np.ndarray:
    """Stage 1 on Table I, as in tests/planner/test_table2.py: the wrists (1, 2, 3) at the
    first push, t = 0.5 (P_w,m)."""
    wrist_path = plan_wrists(
        START_WRISTS,
        GOAL_WRISTS,
        R_T * (1 - 1e-5),
        model_arms[1].shoulder - model_arms[0].shoulder,
        R_T,
    )
    k = int(np.flatnonzero(wrist_path.times == 0.5)[0])
    return wrist_path.points[k : k + 1]


def table_two(model_arms: tuple[ArmModel, ArmModel]) -> dict[str, np.ndarray]:
    """The three stages on Table I, as in tests/planner/test_table2.py."""
    wrists = push_wrists(model_arms)
    elbows = strategy_elbows(model_arms, wrists)
    hands = np.empty((2, 3))
    for i in range(2):
        j = 1 - i
        other = (model_arms[j].shoulder, elbows[:, j], wrists[:, j])
        side = float(side_of(wrists[:, i], *other)[0])
        hands[i] = (
            wrists[0, i]
            + model_arms[i].hand * strategy_hand(elbows[:, i], wrists[:, i], *other, side)[0]
        )
    return {
        "P_e,m": elbows[0],
        "P_w,m": wrists[0],
        "P_h,m": hands,
        "P_e,e": strategy_elbows(model_arms, GOAL_WRISTS[None])[0],
    }


def hand_direction(hand: np.ndarray, wrist: np.ndarray, elbow: np.ndarray) -> np.ndarray:
    """Unit wrist->hand direction, turned onto the 90 deg limit if bent beyond it."""
    h = (hand - wrist) / np.linalg.norm(hand - wrist)
    f = (wrist - elbow) / np.linalg.norm(wrist - elbow)
    h = h - min(0.0, float(h @ f)) * f
    return h / np.linalg.norm(h)


def joints(arm: ArmModel, elbow: np.ndarray, wrist: np.ndarray, hand: np.ndarray) -> np.ndarray:
    direction = hand_direction(hand, wrist, elbow)
    return solve(
        arm, elbow[None], wrist[None], direction[None], np.zeros(1), BRANCHES, np.zeros(7)
    )[0]


def outside_limits(arm: ArmModel, q: np.ndarray) -> list[str]:
    lo, hi = arm.position_limits.T
    return [
        f"joint {j + 1} = {math.degrees(q[j]):.1f} deg outside "
        f"[{math.degrees(lo[j]):.0f}, {math.degrees(hi[j]):.0f}]"
        for j in range(7)
        if not lo[j] <= q[j] <= hi[j]
    ]


def planner_goal_elbows(model_arms: tuple[ArmModel, ArmModel]) -> np.ndarray:
    """The planner's stage-2 elbows (2, 3) at the goal: with the coincident-centres case, on
    the side taken at the first push (as ``plan()`` takes it)."""
    wrists = push_wrists(model_arms)
    over = over_side(model_arms, elbow_circles(model_arms, wrists))
    return strategy_elbows(model_arms, GOAL_WRISTS[None], over)[0]


def configuration(
    model_arms: tuple[ArmModel, ArmModel], elbows: np.ndarray, wrists: np.ndarray, hands: np.ndarray
) -> np.ndarray:
    """The 14 joint values (rad) of both arms with these elbows, wrists and hands (2, 3)."""
    return np.concatenate([joints(model_arms[i], elbows[i], wrists[i], hands[i]) for i in range(2)])


def start_and_goal(model_arms: tuple[ArmModel, ArmModel]) -> tuple[np.ndarray, np.ndarray]:
    """Table I's start (its elbows are stage 2's) and the goal with the planner's elbows."""
    start_elbows = strategy_elbows(model_arms, START_WRISTS[None])[0]
    return (
        configuration(model_arms, start_elbows, START_WRISTS, START_HANDS),
        configuration(model_arms, planner_goal_elbows(model_arms), GOAL_WRISTS, GOAL_HANDS),
    )


def run_plan(
    model: RobotModel,
    start: np.ndarray,
    goal: np.ndarray,
    strategy: str = "auto",
) -> bool:
    try:
        result = plan(model, start, goal, PlanOptions(strategy=strategy))
    except PlanningError as error:
        print(f"plan(): FAILED {error.code}: {error.message}")
        return False
    report, trajectory = result.report, result.trajectory
    tried = ", ".join(f"{a.method} {a.outcome}" for a in report.tried)
    print(
        f"plan(): OK duration {report.duration:.3f} s, {len(trajectory.time_from_start)} "
        f"samples, {report.pushes} push(es) at distance {report.push_distance:g}; "
        f"strategy {strategy}: method {report.method} (tried {tried})"
    )
    c = report.clearance
    print(
        f"  least gap {c.gap:.3f} ({c.bodies[0]} / {c.bodies[1]}) at {c.time:.3f} s, "
        f"safety {report.safety_distance:g}; goal transition {report.goal_transition}"
    )
    for arm, points in zip(model.arms, report.intermediate_points, strict=True):
        for w in points:
            print(
                f"  {arm.name} intermediate t={w.path_parameter:.3f} ({w.time:.3f} s): "
                f"wrist {fmt(w.wrist)} elbow {fmt(w.elbow)} hand {fmt(w.hand)}"
            )
    return True


def main() -> int:
    model = preset("paper")
    arms = model.arms
    print("Table II (reproduced | paper):")
    ours = table_two(arms)
    worst = 0.0
    for row, paper in PAPER_TABLE_2.items():
        for i in range(2):
            print(f"  {row} arm {i + 1}: {fmt(ours[row][i])} | {fmt(paper[i])}")
            columns = slice(0, 2) if row == "P_e,e" else slice(0, 3)
            worst = max(worst, float(np.abs(ours[row][i][columns] - paper[i][columns]).max()))
    print(
        f"  largest difference {worst:.4f} (P_e,e: x and y only; its z is inconsistent in "
        f"the paper)"
    )

    start, goal = start_and_goal(arms)
    paper_goal = configuration(arms, ours["P_e,e"], GOAL_WRISTS, GOAL_HANDS)
    print("start (rad):", np.array2string(start, precision=3, max_line_width=120))
    print(
        "goal with the paper's goal elbows P_e,e (rad):",
        np.array2string(paper_goal, precision=3, max_line_width=120),
    )
    problems = [
        f"{arms[i].name} {p}"
        for i in range(2)
        for p in outside_limits(arms[i], paper_goal[7 * i : 7 * i + 7])
    ]
    if problems:
        print("goal with the paper's elbows leaves the preset's limits: " + "; ".join(problems))
    run_plan(model, start, paper_goal)

    elbows = planner_goal_elbows(arms)
    for arm, elbow in zip(arms, elbows, strict=True):
        print(
            f"goal elbow of {arm.name} from the planner's stage 2 (coincident-centres case): "
            f"{fmt(elbow)}"
        )
    problems = [
        f"{arms[i].name} {p}"
        for i in range(2)
        for p in outside_limits(arms[i], goal[7 * i : 7 * i + 7])
    ]
    if problems:
        print("goal with the planner's elbows leaves the preset's limits: " + "; ".join(problems))
        return 1
    print(
        "goal with the planner's goal elbows (rad):",
        np.array2string(goal, precision=3, max_line_width=120),
    )
    print("the paper's full strategy (stage 1 pushes, stage 2 elbows, stage 3 hands):")
    if not run_plan(model, start, goal, "paper_strategy"):
        return 1
    print("least intervention first (the default):")
    return 0 if run_plan(model, start, goal) else 1


if __name__ == "__main__":
    raise SystemExit(main())
