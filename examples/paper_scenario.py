"""The paper's example (Table I -> Table II), then the full planner on the same scenario.

Run: ``python examples/paper_scenario.py``. Prints the reproduced Table II next to the paper's,
then what ``plan()`` makes of the scenario.

Table I, with two corrections (design section 1 and tests/planner/test_table2.py): the second
start wrist is (100, 80, -10), and the second start hand (100, 77.52, -29.85) (printed +29.85,
which is 39.9 from that wrist instead of h = 20). Table I gives no goal elbows and no joint 7:
the goal elbows are the strategy's (stage 2) and joint 7 is 0. Where the rounded Table I hand
bends the hand-forearm angle below 90 deg, the hand is turned onto the 90 deg limit.
"""

from __future__ import annotations

import math

import numpy as np
from twinarm.planner import PlanningError, plan, preset
from twinarm.planner.elbows import strategy_elbows
from twinarm.planner.hands import side_of, strategy_hand
from twinarm.planner.inverse_kinematics import arm_angle, elbow_at_arm_angle, solve
from twinarm.planner.model import ArmModel
from twinarm.planner.wrists import plan_wrists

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
"""IK branch signs (shoulder, elbow, wrist) of both arms: the start is inside the limits."""
R_T = 10.0
ARM_ANGLE_STEP_DEG = 0.5


def fmt(v: np.ndarray | tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{x:7.2f}" for x in v) + ")"


def table_two(model_arms: tuple[ArmModel, ArmModel]) -> dict[str, np.ndarray]:
    """The three stages on Table I, as in tests/planner/test_table2.py."""
    wrist_path = plan_wrists(START_WRISTS, GOAL_WRISTS, R_T * (1 - 1e-5),
                             model_arms[1].shoulder - model_arms[0].shoulder, R_T)
    k = int(np.flatnonzero(wrist_path.times == 0.5)[0])
    wrists = wrist_path.points[k : k + 1]
    elbows = strategy_elbows(model_arms, wrists)
    hands = np.empty((2, 3))
    for i in range(2):
        j = 1 - i
        other = (model_arms[j].shoulder, elbows[:, j], wrists[:, j])
        side = float(side_of(wrists[:, i], *other)[0])
        hands[i] = wrists[0, i] + model_arms[i].hand * strategy_hand(
            elbows[:, i], wrists[:, i], *other, side)[0]
    return {"P_e,m": elbows[0], "P_w,m": wrists[0], "P_h,m": hands,
            "P_e,e": strategy_elbows(model_arms, GOAL_WRISTS[None])[0]}


def hand_direction(hand: np.ndarray, wrist: np.ndarray, elbow: np.ndarray) -> np.ndarray:
    """Unit wrist->hand direction, turned onto the 90 deg limit if bent beyond it."""
    h = (hand - wrist) / np.linalg.norm(hand - wrist)
    f = (wrist - elbow) / np.linalg.norm(wrist - elbow)
    h = h - min(0.0, float(h @ f)) * f
    return h / np.linalg.norm(h)


def joints(arm: ArmModel, elbow: np.ndarray, wrist: np.ndarray, hand: np.ndarray) -> np.ndarray:
    direction = hand_direction(hand, wrist, elbow)
    return solve(arm, elbow[None], wrist[None], direction[None], np.zeros(1), BRANCHES,
                 np.zeros(7))[0]


def outside_limits(arm: ArmModel, q: np.ndarray) -> list[str]:
    lo, hi = arm.position_limits.T
    return [f"joint {j + 1} = {math.degrees(q[j]):.1f} deg outside "
            f"[{math.degrees(lo[j]):.0f}, {math.degrees(hi[j]):.0f}]"
            for j in range(7) if not lo[j] <= q[j] <= hi[j]]


def nearest_in_limits(arm: ArmModel, wrist: np.ndarray, hand: np.ndarray, q: np.ndarray
                      ) -> tuple[float, np.ndarray] | None:
    """The goal configuration whose arm angle is nearest the strategy's and inside the limits."""
    psi0 = float(arm_angle(arm, q[None])[0])
    for step in range(int(180 / ARM_ANGLE_STEP_DEG) + 1):
        for sign in (1, -1):
            turn = sign * math.radians(step * ARM_ANGLE_STEP_DEG)
            elbow = elbow_at_arm_angle(arm, wrist[None], np.array([psi0 + turn]))[0]
            candidate = joints(arm, elbow, wrist, hand)
            if not outside_limits(arm, candidate):
                return math.degrees(turn), candidate
    return None


def run_plan(model, start: np.ndarray, goal: np.ndarray) -> bool:  # type: ignore[no-untyped-def]
    try:
        result = plan(model, start, goal)
    except PlanningError as error:
        print(f"plan(): FAILED {error.code}: {error.message}")
        return False
    report, trajectory = result.report, result.trajectory
    print(f"plan(): OK duration {report.duration:.3f} s, {len(trajectory.time_from_start)} "
          f"samples, {report.pushes} push(es) at distance {report.push_distance:g}")
    c = report.clearance
    print(f"  clearance {c.distance:.3f} ({c.links[0]} / {c.links[1]}) at {c.time:.3f} s, "
          f"safety {report.safety_distance:g}; goal transition {report.goal_transition}")
    for arm, points in zip(model.arms, report.intermediate_points, strict=True):
        for w in points:
            print(f"  {arm.name} intermediate t={w.path_parameter:.3f} ({w.time:.3f} s): "
                  f"wrist {fmt(w.wrist)} elbow {fmt(w.elbow)} hand {fmt(w.hand)}")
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
    print(f"  largest difference {worst:.4f} (P_e,e: x and y only; its z is inconsistent in "
          f"the paper)")

    start_elbows = strategy_elbows(arms, START_WRISTS[None])[0]
    goal_elbows = ours["P_e,e"]
    start = np.concatenate([joints(arms[i], start_elbows[i], START_WRISTS[i], START_HANDS[i])
                            for i in range(2)])
    goal = np.concatenate([joints(arms[i], goal_elbows[i], GOAL_WRISTS[i], GOAL_HANDS[i])
                           for i in range(2)])
    print("start (rad):", np.array2string(start, precision=3, max_line_width=120))
    print("goal with the strategy's goal elbows (rad):",
          np.array2string(goal, precision=3, max_line_width=120))
    problems = [f"{arms[i].name} {p}" for i in range(2)
                for p in outside_limits(arms[i], goal[7 * i : 7 * i + 7])]
    if problems:
        print("goal with the strategy's elbows leaves the preset's limits: " + "; ".join(problems))
    run_plan(model, start, goal)

    turned = []
    for i in range(2):
        found = nearest_in_limits(arms[i], GOAL_WRISTS[i], GOAL_HANDS[i], goal[7 * i : 7 * i + 7])
        if found is None:
            print(f"no in-limit goal elbow for arm {arms[i].name} with branches {BRANCHES}")
            return 1
        print(f"goal elbow of {arms[i].name} turned {found[0]:+.1f} deg about the shoulder-wrist "
              f"axis to stay inside the limits")
        turned.append(found[1])
    run_plan(model, start, np.concatenate(turned))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
