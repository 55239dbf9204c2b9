"""Fixed gaps (:mod:`twinarm.planner._fixed_gaps`): the gaps that no configuration exceeds,
against the independent checker's geometry, and the refusal, before any candidate, of a safety
distance at one of them that the check between samples cannot keep; and the refusal of a check
between samples out of work at one, after which ``auto`` runs no fallback."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from sample_requests import SAMPLE_GOAL, SAMPLE_START
from thin_arms import COLUMNS, arms_alone
from twinarm.evaluation import checker
from twinarm.planner import PlanningError, PlanOptions, plan, preset
from twinarm.planner import _candidates as candidates
from twinarm.planner._fixed_gaps import fixed_gap_limit, fixed_gap_refusal, fixed_gaps
from twinarm.planner._line_profile import line_samples
from twinarm.planner._scene import build_scene
from twinarm.planner._verification import closest_approach

START, GOAL = np.array(SAMPLE_START), np.array(SAMPLE_GOAL)
CONFIGURATIONS = 400
"""Random configurations at which the checker's gaps are compared with the fixed gaps."""
ROUNDING = 1e-12
"""Model units: rounding between the planner's and the checker's gaps."""
NEAR = 1e-4
"""m: a margin below the columns' gap that the check between samples resolves (the bench's
``THIN_NEAR``)."""
NEARER = 1e-7
"""m: one it cannot, on the sample motion."""


@pytest.fixture(scope="module")
def thin():
    return arms_alone()


def checker_gaps(model, q: np.ndarray) -> dict[frozenset[str], np.ndarray]:
    """Per checked pair (its two ids), its gaps (N,) at configurations q (N, 14), by the
    independent checker."""
    world = checker.World(model.to_document())
    placed = world.place(q)
    found = {}
    for kind in world.kinds():
        gaps = world.gaps(placed, kind)
        for p, (i, j) in enumerate(world.pairs[kind]):
            found[frozenset((world.bodies[i].id, world.bodies[j].id))] = gaps[:, p]
    return found


@pytest.mark.parametrize("name", ["thin", "dual-iiwa14", "paper"])
def test_no_configuration_keeps_a_pair_farther_apart_than_its_fixed_gap(thin, name) -> None:
    model = thin if name == "thin" else preset(name)
    scene = build_scene(model)
    gaps = fixed_gaps(scene)
    limits = model.position_limits
    q = np.random.default_rng(3).uniform(limits[:, 0], limits[:, 1], (CONFIGURATIONS, 14))
    oracle = checker_gaps(model, q)
    finite = np.flatnonzero(np.isfinite(gaps))
    assert finite.size >= 3  # the columns' and the shoulders' pairs at least
    for row in finite:
        ids = frozenset(scene.ids[i] for i in scene.pair_bodies[row])
        assert oracle[ids].max() <= gaps[row] + ROUNDING, sorted(ids)


def test_the_thin_arms_fixed_gaps_are_the_columns_gap(thin) -> None:
    """Columns and shoulders stand the columns' gap apart (``tests/thin_arms.py``), the other
    pairs have none; arms turned outward keep it exactly (checker)."""
    scene = build_scene(thin)
    gaps = fixed_gaps(scene)
    named = {
        frozenset(scene.ids[i] for i in scene.pair_bodies[row]): float(gaps[row])
        for row in np.flatnonzero(np.isfinite(gaps))
    }
    columns = {"left.column", "right.column"}
    assert set(named) == {
        frozenset((left, right))
        for left in ("left.column", "left.upper_arm")
        for right in ("right.column", "right.upper_arm")
    }
    assert all(abs(gap - COLUMNS) <= ROUNDING for gap in named.values())
    outward = np.array([[np.pi / 2, 0.4, 0, -1.6, 0, 1, 0, -np.pi / 2, 0.4, 0, -1.6, 0, 1, 0]])
    oracle = checker_gaps(thin, outward)
    assert oracle[frozenset(columns)][0] == pytest.approx(COLUMNS, abs=ROUNDING)
    assert oracle[frozenset(("left.upper_arm", "right.upper_arm"))][0] == pytest.approx(
        COLUMNS, abs=ROUNDING
    )


@pytest.mark.parametrize("strategy", ["auto", "direct", "fallback"])
@pytest.mark.parametrize("margin", [0.0, NEARER])
def test_the_thin_arms_at_the_columns_gap_are_refused_before_any_candidate(
    thin, strategy: str, margin: float
) -> None:
    with pytest.raises(PlanningError) as raised:
        plan(thin, START, GOAL, PlanOptions(safety_distance=COLUMNS - margin, strategy=strategy))
    error = raised.value
    assert error.code == "WORK_LIMIT"
    assert "tried" not in error.detail  # no candidate ran
    assert error.detail["field"] == "options.safety_distance"
    assert error.detail["fixed_gap"] == pytest.approx(COLUMNS, abs=ROUNDING)
    assert error.detail["bodies"] == ["left.upper_arm", "right.upper_arm"]
    assert error.message.startswith(f"options.safety_distance = {COLUMNS - margin:.9g} m ")
    assert "left.upper_arm and right.upper_arm" in error.message
    below = error.detail["below"]
    assert COLUMNS - 1e-5 < below < COLUMNS - NEARER
    assert f"choose a safety distance below {below:.9g} m" in error.message


def test_the_check_between_samples_itself_cannot_keep_a_refused_safety_distance(thin) -> None:
    """The straight line at a margin the refusal names too small is not verified either."""
    scene = build_scene(thin)
    line = START + np.linspace(0.0, 1.0, 300)[:, None] * (GOAL - START)
    with pytest.raises(PlanningError) as raised:
        closest_approach(scene, line, COLUMNS - NEARER)
    assert raised.value.code in {"WORK_LIMIT", "NO_COLLISION_FREE_PATH"}
    closest_approach(scene, line, COLUMNS - NEAR)  # and keeps the one a little below


def test_a_safety_distance_a_little_below_the_columns_gap_is_planned(thin) -> None:
    result = plan(thin, START, GOAL, PlanOptions(safety_distance=COLUMNS - NEAR))
    assert result.report.method == "direct"
    assert result.report.clearance.gap >= COLUMNS - NEAR


def test_the_refusal_starts_at_the_safety_distance_it_names(thin) -> None:
    scene = build_scene(thin)
    below = fixed_gap_refusal(scene, START, GOAL, COLUMNS).detail["below"]
    assert fixed_gap_refusal(scene, START, GOAL, below) is None
    assert fixed_gap_refusal(scene, START, GOAL, np.nextafter(below, 1.0)) is not None
    assert fixed_gap_refusal(scene, START, START, COLUMNS) is None  # nothing moves


def test_a_start_in_collision_is_refused_as_such_above_the_gap(thin) -> None:
    with pytest.raises(PlanningError) as raised:
        plan(thin, START, GOAL, PlanOptions(safety_distance=COLUMNS + 1e-3))
    assert raised.value.code == "IN_COLLISION"


def test_the_default_model_sample_request_is_not_refused() -> None:
    """dual-iiwa14's least fixed gap (upper arms against the table, 0.228 m) is far above its
    safety distances in use; the sample request at the default one plans as before."""
    scene = build_scene(preset())
    assert float(fixed_gaps(scene).min()) > 0.2
    assert fixed_gap_refusal(scene, START, GOAL, preset().safety_distance) is None


WINDOW = 1e-5
"""m: a margin below the columns' gap above the refusal before any candidate, that the check of
the sample request's straight line cannot resolve (the bench's ``THIN_WINDOW``)."""
WIDER = 2e-5
"""m: one it resolves."""


def straight_line(model):
    """The sample request's direct motion (its samples, as ``direct`` times them)."""
    period = PlanOptions().sample_period
    return line_samples(START, GOAL, model.velocity_limits, model.acceleration_limits, period)


def test_after_a_check_out_of_work_at_the_columns_gap_auto_runs_no_fallback(thin) -> None:
    """``auto`` at the window's margin: the straight line's check runs out of work at the upper
    arms' fixed gap; ``coordinated`` and ``paper`` are tried, the fallback is not (it once
    searched for its whole budget), and the request is refused with the straight line's
    refusal."""
    safety = COLUMNS - WINDOW
    assert fixed_gap_refusal(build_scene(thin), START, GOAL, safety) is None  # above the cut-off
    with pytest.raises(PlanningError) as raised:
        plan(thin, START, GOAL, PlanOptions(safety_distance=safety))
    error = raised.value
    assert error.code == "WORK_LIMIT"
    assert [t["method"] for t in error.detail["tried"]] == ["direct", "coordinated", "paper"]
    assert error.detail["tried"][0]["message"] == error.message
    assert error.detail["field"] == "options.safety_distance"
    assert error.detail["bodies"] == ["left.upper_arm", "right.upper_arm"]
    assert error.detail["fixed_gap"] == pytest.approx(COLUMNS, abs=ROUNDING)
    below = error.detail["below"]
    assert COLUMNS - WIDER < below < safety
    assert error.message.startswith(f"options.safety_distance = {safety:.9g} m ")
    assert f"choose a safety distance below {below:.9g} m" in error.message


def test_the_safety_distance_it_names_is_where_the_straight_line_verifies(thin) -> None:
    """Just above the named safety distance the straight line's check cannot resolve the pair;
    a little below it the straight line plans."""
    error = fixed_gap_limit(build_scene(thin), straight_line(thin).positions, COLUMNS - WINDOW)
    assert error is not None
    below = error.detail["below"]
    with pytest.raises(PlanningError) as raised:
        plan(thin, START, GOAL, PlanOptions(safety_distance=below + 1e-9, strategy="direct"))
    assert raised.value.code == "WORK_LIMIT"
    result = plan(thin, START, GOAL, PlanOptions(safety_distance=below - 1e-7, strategy="direct"))
    assert result.report.method == "direct"
    assert result.report.clearance.gap >= below - 1e-7


@pytest.mark.parametrize("margin", [3e-6, WINDOW, 1.15e-5])
def test_the_pair_alone_exhausts_the_check_whenever_the_rule_says_so(thin, margin) -> None:
    """The count is one the check cannot do with less: the check of that pair alone on the same
    samples runs out of work too."""
    scene = build_scene(thin)
    q = straight_line(thin).positions
    error = fixed_gap_limit(scene, q, COLUMNS - margin)
    assert error is not None
    first, second = np.array(scene.ids)[scene.pair_bodies].T
    alone = (first == error.detail["bodies"][0]) & (second == error.detail["bodies"][1])
    with pytest.raises(PlanningError) as raised:
        closest_approach(scene.subset(alone), q, COLUMNS - margin)
    assert raised.value.code == "WORK_LIMIT"


def test_a_motion_whose_check_resolves_the_gap_is_not_refused(thin) -> None:
    scene = build_scene(thin)
    q = straight_line(thin).positions
    assert fixed_gap_limit(scene, q, COLUMNS - WIDER) is None
    closest_approach(scene, q, COLUMNS - WIDER)
    assert fixed_gap_limit(scene, q[:1], COLUMNS - WINDOW) is None  # no interval


def test_a_verified_paper_motion_is_kept_when_its_shortening_runs_out_of_work(thin) -> None:
    """At 1.25e-5 below the gap the paper's motion verifies and the shorter polyline's check
    runs out of work at the gap: the refusal ends only the search, the verified motion is
    returned."""
    result = plan(
        thin, START, GOAL, PlanOptions(safety_distance=COLUMNS - 1.25e-5, strategy="paper")
    )
    assert result.report.method == "paper"
    assert result.report.clearance.gap >= COLUMNS - 1.25e-5


def test_a_verified_motion_of_the_round_is_returned_when_the_next_runs_out_of_work(
    thin, monkeypatch
) -> None:
    """``auto``'s second round: ``coordinated`` verified, ``paper``'s check runs out of work at
    the gap: the verified motion is returned, and the report lists both. The candidates are
    stand-ins made of the real parts: ``direct`` refused, ``coordinated`` the real straight
    line, ``paper`` the real refusal of its check."""
    from twinarm.planner import _planning
    from twinarm.planner._errors import NO_COLLISION_FREE_PATH, Refusal

    safety = COLUMNS - WINDOW
    ended = fixed_gap_limit(build_scene(thin), straight_line(thin).positions, safety)
    assert ended is not None
    real = _planning.CANDIDATES

    def refused(request):
        return Refusal(PlanningError(NO_COLLISION_FREE_PATH, "stand-in"))

    def line(request):
        wider = candidates.Request(**{**vars(request), "safety": COLUMNS - WIDER})
        motion = real["direct"](wider)
        assert isinstance(motion, candidates.Motion)
        return replace(motion, method="coordinated")

    def out_of_work(request):
        return Refusal(ended)

    stand_ins = {**real, "direct": refused, "coordinated": line, "paper": out_of_work}
    monkeypatch.setattr(_planning, "CANDIDATES", stand_ins)
    result = plan(thin, START, GOAL, PlanOptions(safety_distance=safety))
    assert result.report.method == "coordinated"
    assert [(a.method, a.outcome) for a in result.report.tried] == [
        ("direct", "NO_COLLISION_FREE_PATH"),
        ("coordinated", "VERIFIED"),
        ("paper", "WORK_LIMIT"),
    ]


def test_a_candidate_tries_its_other_variants_after_one_runs_out_of_work(thin) -> None:
    """``coordinated`` at 1.1e-5 below the gap: the blended polyline's check runs out of work at
    the gap, the same polyline with a stop at each corner (more samples, other intervals)
    verifies and is returned."""
    safety = COLUMNS - 1.1e-5
    result = plan(thin, START, GOAL, PlanOptions(safety_distance=safety, strategy="coordinated"))
    assert result.report.method == "coordinated"
    assert result.report.clearance.gap >= safety


def test_the_fallback_named_runs_at_the_window_margin(thin) -> None:
    """Only ``auto`` leaves the fallback out: named, it searches (here for a short budget)."""
    options = PlanOptions(safety_distance=COLUMNS - WINDOW, strategy="fallback", budget=0.05)
    try:
        tried = [a.method for a in plan(thin, START, GOAL, options).report.tried]
    except PlanningError as error:  # the budget is wall-clock: found or not, it searched
        assert error.code in {"NO_COLLISION_FREE_PATH", "WORK_LIMIT"}
        tried = [t["method"] for t in error.detail["tried"]]
    assert tried == ["fallback"]
