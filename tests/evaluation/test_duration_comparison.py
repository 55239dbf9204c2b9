"""The twinarm / OMPL + TOPP-RA duration comparison: real plans, medians derived by hand."""

from __future__ import annotations

import numpy as np
import pytest
from twinarm.evaluation import _duration_comparison as duration_comparison
from twinarm.evaluation import ompl_rrt
from twinarm.evaluation._duration_comparison import Row
from twinarm.evaluation.scenarios import Scenario
from twinarm.evaluation.suite import spread
from twinarm.planner import preset

READY = np.array([-0.4, 0.5, 0.0, -1.9, 0.0, -0.5, 0.0, 0.4, 0.5, 0.0, -1.9, 0.0, -0.5, 0.0])
"""rad: the dual-iiwa14 ready posture."""
TOPPRA_GRID_SHARE = 0.02
"""Share by which TOPP-RA, which holds the limits at its grid points only, may undercut the
time-optimal straight line (dimensionless)."""


def apart() -> Scenario:
    goal = READY.copy()
    goal[0], goal[7] = 0.0, 0.0  # both arms turn outward: the straight line is free
    return Scenario("ready-apart", READY, goal)


def test_the_picked_scenarios_are_those_of_the_evaluation() -> None:
    assert spread(3000, 50)[:3] == [0, 61, 122] and spread(3000, 50)[-1] == 2999


def test_medians_and_ratio_over_the_scenarios_both_solved() -> None:
    rows = [
        Row("a", "direct", 1.01, 0.002, 1.0, 1.0),
        Row("b", "paper", 3.0, 0.5, 1.5, 2.0),
        Row("c", "fallback", 2.0, 1.0, 1.2, None),  # OMPL failed: not in the medians
        Row("d", "NO_COLLISION_FREE_PATH", None, 2.0, 1.1, 4.0),  # twinarm failed: neither
    ]
    figures = duration_comparison.summary(rows)
    assert figures["both_solved"] == 2
    assert figures["twinarm_median"] == pytest.approx(2.005)
    assert figures["ompl_median"] == pytest.approx(1.5)
    assert figures["ratio"] == pytest.approx(2.005 / 1.5)
    assert figures["direct_to_line_median"] == pytest.approx(1.01)
    assert figures["wall_median"] == pytest.approx(0.75)
    assert figures["count_by_method"]["paper"] == 1


def test_a_free_straight_line_is_planned_directly_near_its_bang_bang_duration() -> None:
    model = preset("default")
    [row] = duration_comparison.compare(model, [apart()], {"ready-apart": 1.0})
    assert row.method == "direct" and row.ompl == 1.0
    assert row.line < row.duration <= 1.1 * row.line
    assert "ready-apart" in duration_comparison.table([row])


@pytest.mark.skipif(ompl_rrt.available() is not None, reason="OMPL is not installed")
def test_no_ompl_motion_beats_the_time_optimal_straight_line() -> None:
    """Every joint must cover its own distance rest to rest, so no path is faster than the
    synchronised bang-bang line (up to TOPP-RA's grid)."""
    pytest.importorskip("toppra")
    model = preset("default")
    durations = duration_comparison.ompl_durations(model, [apart()], budget=0.5, seed=3)
    [row] = duration_comparison.compare(model, [apart()], durations)
    assert row.ompl is not None
    assert row.ompl >= (1.0 - TOPPRA_GRID_SHARE) * row.line
