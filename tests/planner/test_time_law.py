"""The time law: parameterise() on synthetic 14-joint paths (limits, C2, rest to rest, checker
consistency, determinism, near-optimality on a straight line)."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
from twinarm.evaluation import checker
from twinarm.planner import PlanningError, preset
from twinarm.planner._samples import MAX_SAMPLES
from twinarm.planner._time_law import parameterise

# --- parameterise on synthetic paths ------------------------------------------------------------

MODEL = preset("dual-iiwa14")
DOCUMENT = MODEL.to_document()
VMAX = MODEL.velocity_limits
AMAX = MODEL.acceleration_limits
PERIOD = 0.01
"""s: output sample period of these tests."""
LIMIT_SLACK = 1e-9
"""Relative slack on the limits at the samples (the verifier's)."""
ENDPOINT = 1e-9
"""rad: first/last sample vs the path's ends."""
REST = 1e-12
"""rad/s, rad/s^2: velocity and acceleration at the corners and ends."""
FINE_PERIOD = 1e-3
"""s: sample period of the continuity tests."""
CONTINUITY_SHARE = 0.2
"""Largest change of a joint's velocity (acceleration) between consecutive samples FINE_PERIOD
apart, as a share of its limit: a jump would show as a step of the order of the limit (the
filter's jerk is about 4 a / w, w >= 30 ms, i.e. <= 0.14 a per ms)."""
NEAR_OPTIMAL = 1.3
"""Longest allowed duration of a straight line, as a multiple of its time-optimal bound."""

_J = np.arange(14)
_CENTRE = np.array([0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0] * 2)


def wavy(t: np.ndarray) -> np.ndarray:
    """A smooth analytic 14-joint path (rad) over t in [0, 1] (N,) -> (N, 14): every joint
    moves by a different amount and bends at a different rate."""
    t = np.asarray(t)[:, None]
    return (
        _CENTRE
        + (0.2 + 0.05 * _J) * np.sin(np.pi * t * (1 + 0.2 * _J))
        + 0.1 * np.cos(3 * np.pi * t + _J)
        - 0.1 * np.cos(_J)
    )


def line(start: np.ndarray, goal: np.ndarray):
    """The straight joint-space line from start to goal (each (14,), rad)."""
    return lambda t: start + np.asarray(t)[:, None] * (goal - start)


def check(path, breakpoints: np.ndarray, period: float = PERIOD):
    """Parameterise ``path`` and check the contract's easy parts; returns the samples."""
    out = parameterise(path, breakpoints, VMAX, AMAX, period)
    ends = path(np.array([0.0, 1.0]))
    assert np.max(np.abs(out.positions[0] - ends[0])) <= ENDPOINT
    assert np.max(np.abs(out.positions[-1] - ends[1])) <= ENDPOINT
    assert np.all(np.abs(out.velocities) <= VMAX * (1 + LIMIT_SLACK))
    assert np.all(np.abs(out.accelerations) <= AMAX * (1 + LIMIT_SLACK))
    assert np.all(np.diff(out.path_parameter) >= 0.0)
    return out


PATHS = {
    "wavy, one segment": (wavy, np.array([0.0, 1.0])),
    "wavy, three segments": (wavy, np.array([0.0, 0.3, 0.55, 1.0])),
    "short line": (line(_CENTRE, _CENTRE + 0.01), np.array([0.0, 1.0])),
    "long line": (line(_CENTRE - 1.0, _CENTRE + 1.0), np.array([0.0, 1.0])),
}


@pytest.mark.parametrize("label", sorted(PATHS))
@pytest.mark.parametrize("period", [0.01, 0.02])
def test_samples_pass_the_checker(label: str, period: float) -> None:
    """Limits, the fixed period, rest at the ends and position/velocity/acceleration
    consistency, as the checker judges them (clearance and hand angles are not this module's)."""
    path, breakpoints = PATHS[label]
    out = check(path, breakpoints, period)
    ends = path(np.array([0.0, 1.0]))
    problems = checker.check_trajectory(
        DOCUMENT,
        ends[0],
        ends[1],
        out.time,
        out.positions,
        out.velocities,
        out.accelerations,
        sample_period=period,
    )
    kinds = ("time", "start", "goal", "velocity", "acceleration", "position/velocity", "rest")
    assert [p for p in problems if p.startswith(kinds)] == []


@pytest.mark.parametrize("label", sorted(PATHS))
def test_velocity_and_acceleration_are_continuous(label: str) -> None:
    path, breakpoints = PATHS[label]
    out = check(path, breakpoints, FINE_PERIOD)
    assert np.all(np.abs(np.diff(out.velocities, axis=0)) <= CONTINUITY_SHARE * VMAX)
    assert np.all(np.abs(np.diff(out.accelerations, axis=0)) <= CONTINUITY_SHARE * AMAX)


def test_rest_to_rest_at_every_corner() -> None:
    """At each breakpoint the motion is at rest with zero acceleration, and the samples next
    to it move slowly (velocity and acceleration rise continuously from zero)."""
    path, breakpoints = PATHS["wavy, three segments"]
    out = check(path, breakpoints)
    assert out.breakpoint_times.shape == breakpoints.shape
    assert np.all(np.diff(out.breakpoint_times) > 0.0)
    q_corners = path(breakpoints)
    for when, q in zip(out.breakpoint_times, q_corners, strict=True):
        # The instant itself (evaluated directly) and the nearest output sample.
        k = int(np.abs(out.time - when).argmin())
        assert np.abs(out.time[k] - when) <= PERIOD / 2 + 1e-12
        assert np.all(np.abs(out.velocities[k]) <= CONTINUITY_SHARE * VMAX)
        assert np.all(np.abs(out.accelerations[k]) <= 2 * CONTINUITY_SHARE * AMAX)
        assert np.max(np.abs(out.positions[k] - q)) <= 1e-3
    for sample in (0, -1):
        assert np.all(np.abs(out.velocities[sample]) <= REST)
        assert np.all(np.abs(out.accelerations[sample]) <= REST)


def test_the_same_input_gives_bit_identical_samples() -> None:
    path, breakpoints = PATHS["wavy, three segments"]

    def digest() -> str:
        out = parameterise(path, breakpoints, VMAX, AMAX, PERIOD)
        arrays = (
            out.time,
            out.positions,
            out.velocities,
            out.accelerations,
            out.path_parameter,
            out.breakpoint_times,
        )
        data = b"".join(np.ascontiguousarray(a).tobytes() for a in arrays)
        return hashlib.sha256(data).hexdigest()

    assert digest() == digest()


def test_a_still_path_gives_one_sample_at_rest() -> None:
    out = parameterise(line(_CENTRE, _CENTRE), np.array([0.0, 1.0]), VMAX, AMAX, PERIOD)
    assert out.time.tolist() == [0.0]
    assert np.all(out.velocities == 0.0) and np.all(out.accelerations == 0.0)


def test_a_long_straight_line_is_near_time_optimal() -> None:
    """Lower bound by hand: joint j moves D_j at most at v_j and accelerates at most at a_j;
    rest to rest, the fastest such motion is a trapezoid (or triangle) of velocity:
    T_j = D_j / v_j + v_j / a_j if D_j >= v_j^2 / a_j, else 2 sqrt(D_j / a_j). All joints
    share the path parameter, so no motion along the line is faster than T* = max_j T_j
    (the true optimum along the line equals T*: scale the slowest joint's trapezoid)."""
    start, goal = _CENTRE - 1.0, _CENTRE + 1.0
    distance = np.abs(goal - start)
    trapezoid = np.where(
        distance >= VMAX**2 / AMAX,
        distance / VMAX + VMAX / AMAX,
        2.0 * np.sqrt(distance / AMAX),
    )
    bound = float(trapezoid.max())
    out = check(line(start, goal), np.array([0.0, 1.0]))
    assert bound <= out.time[-1] <= NEAR_OPTIMAL * bound


def test_a_motion_that_needs_too_many_samples_is_refused_not_sampled() -> None:
    """Bounded memory: MAX_SAMPLES samples at most, whatever the period asked for."""
    with pytest.raises(PlanningError) as caught:
        parameterise(wavy, np.array([0.0, 1.0]), VMAX, AMAX, 1e-6)
    assert caught.value.code == "WORK_LIMIT"
    assert caught.value.message.startswith("the motion would take ")
    assert f"more than {MAX_SAMPLES} samples at 1e-06 s" in caught.value.message


def test_a_local_violation_slows_the_motion_there_not_everywhere(monkeypatch) -> None:
    """A paper plan of crossing-s1-0001 (seven pushes, blended; the paper's path as timed, not
    shortened): the first profile breaks the samples' consistency in a few places; slowing
    there (local rounds) gives a shorter motion than slowing the whole segment uniformly (one
    round), and both pass the checker."""
    from old_world import version_1_document, version_1_model
    from twinarm.evaluation.scenarios import crossing_scenarios
    from twinarm.planner import PlanOptions, plan
    from twinarm.planner import _candidates as candidates
    from twinarm.planner import _time_law as law

    monkeypatch.setattr(candidates, "shortened", lambda request, motion: motion)

    scenario = crossing_scenarios(version_1_document("dual-iiwa14"), 2, 1)[1]
    model = version_1_model("dual-iiwa14")  # the world this scenario was drawn for
    options = PlanOptions(strategy="paper")
    local = plan(model, scenario.start, scenario.goal, options)
    monkeypatch.setattr(law, "LOCAL_ROUNDS", 1)
    uniform = plan(model, scenario.start, scenario.goal, options)
    assert local.report.duration < 0.8 * uniform.report.duration
    for result in (local, uniform):
        document = version_1_document("dual-iiwa14")
        assert checker.plan_violations(document, scenario.start, scenario.goal, result) == []


# --- the compiled loops run as Python -----------------------------------------------------------

PYTHON_RUN_TIMEOUT_S = 120
"""s: the plain-Python run of the kernels (``NUMBA_DISABLE_JIT=1``) in a subprocess."""
PYTHON_LAW = """
import sys
import numpy as np
from twinarm.planner import preset
from twinarm.planner._time_law import parameterise
sys.path.insert(0, {tests!r})
from test_time_law import wavy
model = preset("dual-iiwa14")
samples = parameterise(
    wavy, np.array([0.0, 1.0]), model.velocity_limits, model.acceleration_limits, {period!r}
)
sys.stdout.buffer.write(samples.time.tobytes() + samples.positions.tobytes())
"""


def test_the_time_law_run_as_python_gives_the_same_bits() -> None:
    """The spline, step-bound and pass kernels (:mod:`twinarm.planner.kernels`) as plain
    Python give the compiled bits."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    code = PYTHON_LAW.format(tests=str(Path(__file__).parent), period=PERIOD)
    done = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        timeout=PYTHON_RUN_TIMEOUT_S,
        env={**os.environ, "NUMBA_DISABLE_JIT": "1"},
        check=False,
    )
    assert done.returncode == 0, done.stderr.decode()
    samples = parameterise(wavy, np.array([0.0, 1.0]), VMAX, AMAX, PERIOD)
    assert done.stdout == samples.time.tobytes() + samples.positions.tobytes()
