"""Closed-form S-R-S inverse kinematics: round trips through the checker's forward kinematics.

The points fed to the IK come from the checker (not from the planner's FK), so a shared FK
mistake cannot hide an IK mistake.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from twinarm.evaluation import checker
from twinarm.planner import PlanningError, RobotModel, preset
from twinarm.planner._errors import UNREACHABLE
from twinarm.planner._inverse_kinematics import (
    arm_angle,
    branches_of,
    elbow_at_arm_angle,
    elbow_circle,
    solve,
    solve_arm_angle,
)

JOINT_TOLERANCE = 1e-7
"""rad: IK(FK(q)) == q (mod 2 pi) away from singular joint pairs."""
POINT_TOLERANCE = 1e-9
"""Model units: FK(IK(points)) reproduces the points (paper preset lengths are ~100)."""
DIRECTION_TOLERANCE = 1e-9
"""Unitless: the hand direction is reproduced."""
REGULAR_SINE = 1e-3
"""|sin(theta_b)| above which a joint pair is far enough from its singularity for the
joint-value comparison (the recovered theta_a is ill-conditioned as 1 / sin(theta_b))."""
NEAR_SINGULAR_SINE = 1e-6
"""|sin(theta_b)| below which a drawn configuration is left to the dedicated singular tests
below (hypothesis likes exact zeros; those cases are pinned down one by one)."""
MODELS = {name: preset(name) for name in ("paper", "dual-iiwa14")}


@st.composite
def arm_configurations(draw: st.DrawFn) -> tuple[str, int, np.ndarray]:
    """A preset name, an arm index and an in-limit configuration (7,) rad of that arm."""
    name = draw(st.sampled_from(sorted(MODELS)))
    arm = draw(st.integers(0, 1))
    limits = MODELS[name].arms[arm].position_limits
    q = [draw(st.floats(float(lo), float(hi), allow_nan=False)) for lo, hi in limits]
    return name, arm, np.array(q)


def wrapped(angle: np.ndarray) -> np.ndarray:
    """Angles mapped to (-pi, pi]."""
    return np.angle(np.exp(1j * angle))


def checker_geometry(model: RobotModel, arm: int, q: np.ndarray) -> tuple[np.ndarray, ...]:
    """Elbow (1, 3), wrist (1, 3), unit hand direction (1, 3) by the checker's FK."""
    p = checker.arm_points(model.to_document()["arms"][arm], q[None])
    elbow, wrist, hand = p[:, 2], p[:, 3], p[:, 4]
    direction = (hand - wrist) / np.linalg.norm(hand - wrist, axis=1, keepdims=True)
    return elbow, wrist, direction


@settings(derandomize=True, max_examples=300, deadline=None)
@given(arm_configurations())
def test_ik_of_fk_reproduces_points_and_joints(case: tuple[str, int, np.ndarray]) -> None:
    name, index, q = case
    model = MODELS[name]
    arm = model.arms[index]
    theta = q + arm.dh[:, 3]
    assume(all(abs(math.sin(theta[i])) > NEAR_SINGULAR_SINE for i in (1, 3, 5)))
    elbow, wrist, hand = checker_geometry(model, index, q)
    branches = branches_of(arm, q)
    solved = solve(arm, elbow, wrist, hand, q[None, 6], branches, np.zeros(7))
    # The geometry always comes back, singular or not.
    again = checker.arm_points(model.to_document()["arms"][index], solved)
    np.testing.assert_allclose(again[:, 2], elbow, atol=POINT_TOLERANCE)
    np.testing.assert_allclose(again[:, 3], wrist, atol=POINT_TOLERANCE)
    direction = (again[:, 4] - again[:, 3]) / arm.hand
    np.testing.assert_allclose(direction, hand, atol=DIRECTION_TOLERANCE)
    # Away from singular pairs the joint values come back too (mod 2 pi).
    if all(abs(math.sin(theta[i])) > REGULAR_SINE for i in (1, 3, 5)):
        np.testing.assert_allclose(wrapped(solved[0] - q), 0.0, atol=JOINT_TOLERANCE)
        assert branches_of(arm, solved[0]) == branches


SINGULAR_CASES = {
    # Found by hypothesis (first two), then one by one.
    "stretched elbow and straight hand": (
        "paper",
        np.array([0.0, 2.45396529, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ),
    "upper arm on the first axis, straight hand": (
        "dual-iiwa14",
        np.array([0.0, 0.0, 1.375, 1.0625, 0.0, 0.0, 0.0]),
    ),
    "straight hand": ("dual-iiwa14", np.array([0.4, 0.7, 0.2, -1.3, 0.5, 0.0, 0.3])),
    "straight hand, paper": ("paper", np.array([1.2, 0.6, 0.1, -2.0, -0.7, 0.0, 0.2])),
    "stretched elbow": ("paper", np.array([0.0, 2.45396529, 0.0, 0.0, 0.0, 0.3, 0.0])),
}


@pytest.mark.parametrize("label", sorted(SINGULAR_CASES))
def test_exactly_singular_pairs_take_the_fallback(label: str) -> None:
    """Where sin(theta_b) = 0 the pair's first joint is free and must take the fallback value;
    the geometry must come back to full precision.

    Regression: with theta_b = arccos(-sa sb v_z), a unit vector on the axis up to rounding
    gives sqrt(1 - cos_b^2) ~ 1.5e-8 > SINGULAR_SINE = 1e-9, so the singularity was missed and
    theta_a became atan2 of rounding noise; atan2(hypot(v_x, v_y), -sa sb v_z) with
    ``hypot(...) < SINGULAR_SINE`` keeps the digits."""
    name, q = SINGULAR_CASES[label]
    model = MODELS[name]
    arm = model.arms[0]
    elbow, wrist, hand = checker_geometry(model, 0, q)
    solved = solve(arm, elbow, wrist, hand, q[None, 6], branches_of(arm, q), q)
    again = checker.arm_points(model.to_document()["arms"][0], solved)
    np.testing.assert_allclose(again[:, 3], wrist, atol=POINT_TOLERANCE)
    np.testing.assert_allclose(wrapped(solved[0] - q), 0.0, atol=JOINT_TOLERANCE)


@settings(derandomize=True, max_examples=200, deadline=None)
@given(arm_configurations(), st.floats(-math.pi, math.pi))
def test_arm_angle_round_trip(case: tuple[str, int, np.ndarray], psi: float) -> None:
    name, index, q = case
    model = MODELS[name]
    arm = model.arms[index]
    # A stretched elbow puts the elbow on the axis (circle radius 0): no arm angle to speak of.
    assume(abs(math.sin(q[3] + arm.dh[3, 3])) > REGULAR_SINE)
    elbow, wrist, hand = checker_geometry(model, index, q)
    # The configuration's own arm angle puts the elbow back where it is.
    own = arm_angle(arm, q[None])
    np.testing.assert_allclose(elbow_at_arm_angle(arm, wrist, own), elbow, atol=POINT_TOLERANCE)
    # Any arm angle: the elbow is on the circle, and its arm angle reads back.
    e = elbow_at_arm_angle(arm, wrist, np.array([psi]))
    assert np.linalg.norm(e - arm.shoulder) == pytest.approx(arm.upper_arm, abs=POINT_TOLERANCE)
    assert np.linalg.norm(wrist - e) == pytest.approx(arm.forearm, abs=POINT_TOLERANCE)
    solved = solve_arm_angle(arm, wrist, np.array([psi]), hand, q[None, 6], (1, 1, 1), np.zeros(7))
    assert wrapped(arm_angle(arm, solved) - psi)[0] == pytest.approx(0.0, abs=JOINT_TOLERANCE)


def test_arm_angle_turns_about_the_shoulder_wrist_axis_right_handed() -> None:
    """A quarter turn of the arm angle turns the elbow's offset from the circle centre by +90 deg
    about the unit shoulder-to-wrist axis (the documented convention)."""
    arm = MODELS["paper"].arms[0]
    wrist = np.array([[30.0, 90.0, -20.0]])
    centre, radius, axis = elbow_circle(arm, wrist)
    e0 = elbow_at_arm_angle(arm, wrist, np.array([0.3]))
    e1 = elbow_at_arm_angle(arm, wrist, np.array([0.3 + math.pi / 2]))
    u0, u1 = (e0 - centre)[0] / radius[0], (e1 - centre)[0] / radius[0]
    np.testing.assert_allclose(np.cross(axis[0], u0), u1, atol=DIRECTION_TOLERANCE)


def test_elbow_circle_is_equations_15_and_19() -> None:
    """Centre p_s + (p_w - p_s)(d^2 + s^2 - f^2) / (2 d^2), radius s sqrt(1 - cos^2 alpha)."""
    arm = MODELS["paper"].arms[1]
    wrist = np.array([[0.0, 100.0, 10.0]])
    s, f = 80.0, 75.0
    axis = wrist[0] - np.array([100.0, 0.0, 0.0])
    d = float(np.linalg.norm(axis))
    cos_alpha = (d**2 + s**2 - f**2) / (2 * d * s)
    centre, radius, unit_axis = elbow_circle(arm, wrist)
    np.testing.assert_allclose(
        centre[0], [100, 0, 0] + axis * (d**2 + s**2 - f**2) / (2 * d**2), atol=POINT_TOLERANCE
    )
    assert radius[0] == pytest.approx(s * math.sqrt(1 - cos_alpha**2), abs=POINT_TOLERANCE)
    np.testing.assert_allclose(unit_axis[0], axis / d, atol=DIRECTION_TOLERANCE)


def test_wrist_beyond_reach_is_unreachable() -> None:
    arm = MODELS["paper"].arms[0]  # shoulder (0, 0, 0), s + f = 155
    with pytest.raises(PlanningError) as caught:
        elbow_circle(arm, np.array([[0.0, 80.0, -10.0], [200.0, 0.0, 0.0]]))
    assert caught.value.code == UNREACHABLE
    assert caught.value.message.startswith(
        "arm 'first': wrist point [200.0, 0.0, 0.0] is 200 from the shoulder"
    )
    assert caught.value.message == (
        "arm 'first': wrist point [200.0, 0.0, 0.0] is 200 from the "
        "shoulder, outside the reachable shell [5, 155]"
    )
    assert caught.value.detail["distance"] == pytest.approx(200.0)


def test_wrist_inside_the_inner_shell_is_unreachable() -> None:
    arm = MODELS["paper"].arms[1]  # shoulder (100, 0, 0), |s - f| = 5
    with pytest.raises(PlanningError) as caught:
        elbow_circle(arm, np.array([[102.0, 0.0, 0.0]]))
    assert caught.value.code == UNREACHABLE
    assert caught.value.message == (
        "arm 'second': wrist point [102.0, 0.0, 0.0] is 2 from the "
        "shoulder, outside the reachable shell [5, 155]"
    )


def test_stretched_arm_is_reachable_with_zero_radius() -> None:
    arm = MODELS["paper"].arms[0]
    centre, radius, _ = elbow_circle(arm, np.array([[0.0, 155.0, 0.0]]))
    assert radius[0] == pytest.approx(0.0, abs=1e-6)
    np.testing.assert_allclose(centre[0], [0.0, 80.0, 0.0], atol=1e-6)


# --- the compiled joint-pair rotations ----------------------------------------------------------

ROTATION_ROWS = 500
"""Rotations compared with numpy's products."""
PYTHON_RUN_TIMEOUT_S = 120
"""s: the plain-Python run of the kernels (``NUMBA_DISABLE_JIT=1``) in a subprocess."""
PYTHON_SOLVE = """
import sys
import numpy as np
from twinarm.planner import preset
from twinarm.planner._inverse_kinematics import solve
from twinarm.planner._kinematics import points
arm = preset("dual-iiwa14").arms[0]
q = np.random.default_rng(4).uniform(-1.5, 1.5, (6, 7))
p = points(arm, q)
hand = (p[:, 4] - p[:, 3]) / np.linalg.norm(p[:, 4] - p[:, 3], axis=1)[:, None]
sys.stdout.buffer.write(solve(arm, p[:, 2], p[:, 3], hand, q[:, 6], (1, 1, 1), q[0]).tobytes())
"""


def _rz_rx(theta: np.ndarray, alpha: float) -> np.ndarray:
    """Rz(theta) Rx(alpha), (N, 3, 3), built with numpy as the IK built it before the kernel."""
    c, s = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    rotation = np.zeros((theta.shape[0], 3, 3))
    rotation[:, 0] = np.stack([c, -s * ca, s * sa], axis=1)
    rotation[:, 1] = np.stack([s, c * ca, -c * sa], axis=1)
    rotation[:, 2, 1], rotation[:, 2, 2] = sa, ca
    return rotation


def test_the_pair_rotations_give_numpys_products_bit_for_bit() -> None:
    from twinarm.planner._inverse_kinematics import _turned

    rng = np.random.default_rng(11)
    r = rng.normal(size=(ROTATION_ROWS, 3, 3))
    theta_a, theta_b = rng.uniform(-4.0, 4.0, (2, ROTATION_ROWS))
    expected = r @ (_rz_rx(theta_a, math.pi / 2) @ _rz_rx(theta_b, -math.pi / 2))
    assert _turned(r, theta_a, math.pi / 2, theta_b, -math.pi / 2).tobytes() == expected.tobytes()


def test_fused_rounds_once() -> None:
    from fractions import Fraction

    from twinarm.planner.kernels._rotations import fused

    a, b, c = 1.0 + 2.0**-30, 1.0 - 2.0**-30, -1.0
    assert a * b + c == 0.0  # the product rounds to 1
    assert fused(a, b, c) == float(Fraction(a) * Fraction(b) + Fraction(c)) == -(2.0**-60)
    assert math.copysign(1.0, fused(-0.0, 1.0, -0.0)) == -1.0


def test_solve_run_as_python_gives_the_same_bits() -> None:
    import os
    import subprocess
    import sys

    from twinarm.planner._kinematics import points

    done = subprocess.run(
        [sys.executable, "-c", PYTHON_SOLVE],
        capture_output=True,
        timeout=PYTHON_RUN_TIMEOUT_S,
        env={**os.environ, "NUMBA_DISABLE_JIT": "1"},
        check=False,
    )
    assert done.returncode == 0, done.stderr.decode()
    arm = preset("dual-iiwa14").arms[0]
    q = np.random.default_rng(4).uniform(-1.5, 1.5, (6, 7))
    p = points(arm, q)
    hand = (p[:, 4] - p[:, 3]) / np.linalg.norm(p[:, 4] - p[:, 3], axis=1)[:, None]
    assert done.stdout == solve(arm, p[:, 2], p[:, 3], hand, q[:, 6], (1, 1, 1), q[0]).tobytes()
