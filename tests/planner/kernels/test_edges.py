"""The compiled certification of edges (planner/kernels/_edges.py) against the rule it implements,
written out plainly here: every uncertain interval cut into SUBDIVISIONS pieces, every pair
evaluated at every cut point, breadth first to the deepest level. The kernel skips the pairs an
interval certified and stops an edge at its first failure; its answers must be the same. (The
gaps themselves are judged against the independent checker in test_validity.py.)"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from twinarm.planner import preset
from twinarm.planner._kinematics import pair_constants
from twinarm.planner._model import FLANGE_FRAME
from twinarm.planner._scene import Scene, build_scene
from twinarm.planner._validity import MAX_SUBDIVISION_DEPTH, SUBDIVISIONS, Validity
from twinarm.planner._world import shapes_from_documents
from twinarm.planner.kernels import compiled

OBSTACLES = [
    {"type": "box", "name": "crate", "center": [0.55, 0.0, 1.15], "half_sizes": [0.1, 0.2, 0.15]},
    {"type": "sphere", "name": "ball", "center": [0.95, 0.45, 0.35], "radius": 0.1},
]
"""A box above the arms and a sphere beside them: capsule-box pairs besides the arms' capsules
and the table's plane."""
EDGES = 40
"""Edges drawn per case (those with both ends valid are kept)."""
JITTER = 0.2
"""rad: how far each joint of an edge's ends is moved at most."""
SHARES = (0.25, 0.5, 1.0)
"""Shares of the way from a crossing's start to its goal the edges go."""
UNBOUNDED = 1 << 40
"""An allowance and a budget no call reaches."""
SUBPROCESS_TIMEOUT_S = 120


def _scene(obstacles: bool) -> Scene:
    model = preset("dual-iiwa14")
    return build_scene(model, shapes_from_documents(OBSTACLES, "o", True) if obstacles else ())


def _arm(q1: float, q2: float) -> list[float]:
    """One arm's joints, upright to low as q2 grows, turned by q1 about the base."""
    return [q1, q2, 0.0, -1.0, 0.0, 0.5, 0.0]


SWAP_START = np.array(_arm(0.2, 0.3) + _arm(-0.2, 1.2))
SWAP_GOAL = np.array(_arm(-0.9, 1.2) + _arm(0.9, 0.3))
"""The arms swapping places (tests/planner/test_validity.py): clear ends, the middle of the
straight edge through the other arm."""


def _edges(scene: Scene, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Shapes (M, 14) x 2, M <= EDGES: the arms' swap, each end moved by up to
    :data:`JITTER` rad a joint, a share of the way from its start to its goal, both ends valid:
    some edges clear, some through the other arm, most needing subdivision."""
    model = scene.model
    validity = Validity(model, model.safety_distance, scene)
    rng = np.random.default_rng(seed)
    start = SWAP_START + rng.uniform(-JITTER, JITTER, (EDGES, 14))
    goal = SWAP_GOAL + rng.uniform(-JITTER, JITTER, (EDGES, 14))
    end = start + rng.choice(SHARES, (EDGES, 1)) * (goal - start)
    both = validity.configurations(start) & validity.configurations(end)
    return start[both], end[both]


def _certify(
    scene: Scene,
    q0: np.ndarray,
    q1: np.ndarray,
    *,
    allowance: int = UNBOUNDED,
    budget: int = UNBOUNDED,
    first: int = 0,
    valid: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """One call of the kernel at the model's safety distance: (valid (M,), progress (2,))."""
    edges = compiled("edges")
    rows, bases = pair_constants(scene.model)
    step = q1 - q0
    valid = np.ones(q0.shape[0], dtype=bool) if valid is None else valid
    progress = np.array([first, 0], dtype=np.int64)
    edges.certify(
        q0,
        q1,
        step,
        scene.bounds(np.abs(step)),
        scene.model.safety_distance,
        SUBDIVISIONS,
        MAX_SUBDIVISION_DEPTH,
        allowance,
        budget,
        rows,
        bases,
        *scene.kernel_bodies,
        FLANGE_FRAME,
        scene.pair_table,
        *scene.kernel_shapes,
        valid,
        progress,
    )
    return valid, progress


def _rule(scene: Scene, q0: np.ndarray, q1: np.ndarray) -> tuple[bool, int]:
    """The rule for one edge, every pair at every cut point, level by level: (accepted,
    configurations a full level-by-level pass evaluates before it decides)."""
    clearance = scene.model.safety_distance
    step = q1 - q0
    motion = scene.bounds(np.abs(step)[None])[:, 0]
    gaps = scene.gaps(scene.geometry(np.stack([q0, q1])))
    if gaps.min() < clearance:
        return False, 0
    intervals = [(0.0, gaps[:, 0], gaps[:, 1])]
    width, spent = 1.0, 0
    for depth in range(MAX_SUBDIVISION_DEPTH + 1):
        uncertain = [
            (start, d0, d1)
            for start, d0, d1 in intervals
            if ((d0 + d1 - width * motion) / 2).min() < clearance
        ]
        if not uncertain:
            return True, spent
        if depth == MAX_SUBDIVISION_DEPTH:
            return False, spent
        cuts = np.arange(1, SUBDIVISIONS) / SUBDIVISIONS
        pieces = []
        for start, d0, d1 in uncertain:
            lam = start + width * cuts
            inner = scene.gaps(scene.geometry(q0 + lam[:, None] * step))
            spent += SUBDIVISIONS - 1
            if inner.min() < clearance:
                return False, spent
            ends = np.column_stack([d0, inner, d1])
            pieces += [
                (start + width / SUBDIVISIONS * k, ends[:, k], ends[:, k + 1])
                for k in range(SUBDIVISIONS)
            ]
        intervals, width = pieces, width / SUBDIVISIONS
    raise AssertionError("unreachable")


@pytest.mark.parametrize(("obstacles", "seed"), [(False, 3), (True, 4)])
def test_the_kernel_answers_as_the_rule(obstacles: bool, seed: int) -> None:
    scene = _scene(obstacles)
    q0, q1 = _edges(scene, seed)
    valid, progress = _certify(scene, q0, q1)
    rule = [_rule(scene, q0[k], q1[k]) for k in range(q0.shape[0])]
    np.testing.assert_array_equal(valid, [accepted for accepted, _ in rule])
    assert valid.any() and (~valid).any(), "the draw must give accepted and refused edges"
    assert progress[0] == q0.shape[0]
    # An accepted edge costs what the rule evaluates; a refused one at most that (it stops at
    # its first failure), and the draw has refused edges that needed subdivision.
    full = sum(spent for _, spent in rule)
    needed = sum(spent for accepted, spent in rule if accepted)
    assert needed <= progress[1] <= full
    assert any(spent > 0 and not accepted for accepted, spent in rule)


def test_an_edge_through_the_other_arm_stops_at_its_first_cut() -> None:
    """The arms swap places: the middle configuration is the fourth cut point of the first
    level, below the clearance, so the edge is refused after that level's 7 configurations."""
    valid, progress = _certify(_scene(False), SWAP_START[None], SWAP_GOAL[None])
    assert not valid[0] and progress[1] == SUBDIVISIONS - 1


def test_a_budget_refuses_the_edges_that_need_more() -> None:
    """Within a budget of one level's cut points, an edge that needs more is refused, one
    certified whole is still accepted, and the budget is never exceeded."""
    scene = _scene(False)
    q0, q1 = _edges(scene, 3)
    half = q0.shape[0] // 2
    q1 = np.concatenate([q1[:half], q0[half:] + 1e-3 * (q1 - q0)[half:]])
    rule = [_rule(scene, q0[k], q1[k]) for k in range(q0.shape[0])]
    budget = SUBDIVISIONS - 1
    valid, progress = _certify(scene, q0, q1, budget=budget)
    assert progress[1] <= budget
    whole = np.array([accepted and spent == 0 for accepted, spent in rule])
    over = np.array([accepted and spent > budget for accepted, spent in rule])
    assert whole.any() and over.any()
    assert valid[whole].all() and not valid[over].any()


def test_calls_cut_at_the_allowance_resume_where_they_stopped() -> None:
    scene = _scene(True)
    q0, q1 = _edges(scene, 2)
    whole, _ = _certify(scene, q0, q1)
    valid = np.ones(q0.shape[0], dtype=bool)
    first, calls = 0, 0
    while first < q0.shape[0]:
        _, progress = _certify(scene, q0, q1, allowance=1, first=first, valid=valid)
        assert progress[0] > first
        first, calls = int(progress[0]), calls + 1
    np.testing.assert_array_equal(valid, whole)
    assert calls > 2


SCRIPT = """
import sys
import numpy as np
sys.path.insert(0, {here!r})
from test_edges import _certify, _scene
q0, q1 = (np.array(q) for q in {edges!r})
valid, progress = _certify(_scene(True), q0, q1)
sys.stdout.buffer.write(valid.tobytes() + progress.tobytes())
"""


def test_the_kernel_run_as_python_gives_the_same_answers() -> None:
    scene = _scene(True)
    q0, q1 = (q[:12] for q in _edges(scene, 3))
    valid, progress = _certify(scene, q0, q1)
    assert valid.any() and (~valid).any() and progress[1] > 0
    code = SCRIPT.format(here=os.path.dirname(__file__), edges=(q0.tolist(), q1.tolist()))
    done = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        timeout=SUBPROCESS_TIMEOUT_S,
        env={**os.environ, "NUMBA_DISABLE_JIT": "1"},
        check=False,
    )
    assert done.returncode == 0, done.stderr.decode()
    assert done.stdout == valid.tobytes() + progress.tobytes()
