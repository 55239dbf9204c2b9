"""Batched validity for search, judged by the independent checker (the checker's FK and segment
distances, the world checker's gaps, from the plain model document), not by the planner's own
geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
import world_checker
from twinarm.evaluation import checker
from twinarm.planner import _validity as validity_module
from twinarm.planner import preset
from twinarm.planner._errors import INVALID_INPUT, PlanningError
from twinarm.planner._model import RobotModel
from twinarm.planner._scene import build_scene
from twinarm.planner._validity import MAX_SUBDIVISION_DEPTH, SUBDIVISIONS, Validity
from twinarm.planner._verification import closest_approach

PRESET_NAMES = ("dual-iiwa14", "paper")
DRAWS = 1000
"""Configurations drawn uniformly over the joint limits per preset."""
EDGE_COUNT = 150
"""Edges per preset and step length."""
DENSE = 200
"""Checker points along each edge (both ends included: 201)."""
DISTANCE_AGREEMENT = 1e-9
"""Model units: allowed difference between the planner's and the checker's exact gaps (the
checker's sampled box gaps may exceed the true gap by their slack)."""
BOUNDARY = 1e-6
"""Model units, besides the checker's slack: configurations this close to the clearance are left
out of exact comparisons."""


def _gap(document: dict, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The checker's least surface gap (N,) of q (N, 14) and its slack (N,)."""
    return world_checker.least_gap(document, q)


def _checker_hands_ok(document: dict, q: np.ndarray) -> np.ndarray:
    """Shape (N,) bool: both hand-forearm angles of q (N, 14) within the arms' limits (checker)."""
    ok = np.ones(len(q), dtype=bool)
    for m, arm in enumerate(document["arms"]):
        limit = checker.hand_forearm_limit(arm)
        if limit is not None:
            angle = checker.hand_forearm_angle(arm, q[:, 7 * m : 7 * m + 7])
            ok &= angle >= limit - 1e-9
    return ok


def _checker_in_limits(document: dict, q: np.ndarray) -> np.ndarray:
    limits = np.vstack([np.asarray(arm["position_limits"]) for arm in document["arms"]])
    return ((q >= limits[:, 0]) & (q <= limits[:, 1])).all(axis=1)


def _uniform(model: RobotModel, count: int, seed: int) -> np.ndarray:
    limits = model.position_limits
    return np.random.default_rng(seed).uniform(limits[:, 0], limits[:, 1], (count, 14))


def _edges(validity: Validity, step: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Shapes (EDGE_COUNT, 14) x 2: valid starts (uniform) and ends one random step away."""
    rng = np.random.default_rng(seed)
    limits = validity.model.position_limits
    q = rng.uniform(limits[:, 0], limits[:, 1], (20 * EDGE_COUNT, 14))
    starts = q[validity.configurations(q)][:EDGE_COUNT]
    direction = rng.normal(size=starts.shape)
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    return starts, np.clip(starts + step * direction, limits[:, 0], limits[:, 1])


def _dense(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """Shape (M, DENSE + 1, 14): points along each edge."""
    lam = np.linspace(0.0, 1.0, DENSE + 1)[None, :, None]
    return q0[:, None] + lam * (q1 - q0)[:, None]


@pytest.fixture(params=PRESET_NAMES)
def validity(request: pytest.FixtureRequest) -> Validity:
    return Validity.for_request(preset(request.param))


def test_distances_agree_with_the_checker(validity: Validity) -> None:
    q = _uniform(validity.model, DRAWS, 1)
    expected, slack = _gap(validity.model.to_document(), q)
    got = validity.distances(q)
    assert (got <= expected + DISTANCE_AGREEMENT).all()
    assert (got >= expected - slack - DISTANCE_AGREEMENT).all()


def test_distances_are_the_verifications_bit_for_bit(validity: Validity) -> None:
    """Search and the final verification must see the same numbers: a configuration search
    accepts at the clearance is one the verification accepts."""
    q = _uniform(validity.model, 60, 11)
    scene = build_scene(validity.model)
    verified = np.array([closest_approach(scene, q[k : k + 1], -np.inf).gap for k in range(60)])
    assert validity.distances(q).tobytes() == verified.tobytes()


def test_configurations_agree_with_the_checker(validity: Validity) -> None:
    document = validity.model.to_document()
    q = _uniform(validity.model, DRAWS, 2)
    q[::7, 3] = validity.model.position_limits[3, 1] + 1e-6  # some just outside a limit
    distance, slack = _gap(document, q)
    expected = (
        _checker_in_limits(document, q)
        & _checker_hands_ok(document, q)
        & (distance >= validity.clearance)
    )
    clear_of_boundary = np.abs(distance - validity.clearance) > BOUNDARY + slack
    got = validity.configurations(q)
    np.testing.assert_array_equal(got[clear_of_boundary], expected[clear_of_boundary])
    # The draw must exercise every reason: valid, too close, out of limits.
    assert got.any() and (distance < validity.clearance).any() and (~got[::7]).all()


@pytest.mark.parametrize("step", [0.3, 1.0])
def test_valid_edges_keep_the_clearance_on_a_dense_checker_resampling(
    validity: Validity, step: float
) -> None:
    document = validity.model.to_document()
    q0, q1 = _edges(validity, step, 3)
    valid = validity.edges(q0, q1)
    assert valid.any() and (~valid).any(), "the draw must give valid and refused edges"
    dense = _dense(q0[valid], q1[valid]).reshape(-1, 14)
    distance, _ = _gap(document, dense)  # an upper bound of the true gap: may not be below
    assert distance.min() >= validity.clearance
    assert _checker_hands_ok(document, dense).all()
    assert _checker_in_limits(document, dense).all()


def test_refused_edges_come_close_to_the_clearance(validity: Validity) -> None:
    """An edge with valid ends is refused only where the true least distance is below the
    clearance plus the certification's finest resolution; 201 checker points see it within the
    motion bound K / (2 DENSE)."""
    document = validity.model.to_document()
    seed = {"dual-iiwa14": 4, "paper": 5}[validity.model.name]  # draws with refused edges
    q0, q1 = _edges(validity, 1.0, seed)
    ends_ok = validity.configurations(q0) & validity.configurations(q1)
    refused = ends_ok & ~validity.edges(q0, q1)
    assert refused.any(), "the draw must give edges refused between valid ends"
    count = int(refused.sum())
    reach = np.concatenate([checker.joint_reach(arm) for arm in document["arms"]])
    motion = np.abs(q1 - q0)[refused] @ reach
    dense = _dense(q0[refused], q1[refused]).reshape(-1, 14)
    gaps, slack = _gap(document, dense)
    least = (gaps - slack).reshape(count, DENSE + 1).min(axis=1)
    finest = 1.0 / SUBDIVISIONS**MAX_SUBDIVISION_DEPTH
    hands_broken = ~_checker_hands_ok(document, dense).reshape(count, DENSE + 1).all(axis=1)
    explained = least < validity.clearance + motion * (finest / 2 + 1 / (2 * DENSE))
    assert (explained | hands_broken).all()


def test_arms_swapping_places_collide_between_valid_ends() -> None:
    """Left arm from upright and outward to low and across, right arm the mirror image: both
    ends are clear (0.07 m between the housings), and halfway the two arms meet in the plane
    y = 0."""
    validity = Validity.for_request(preset("dual-iiwa14"))

    def arm(q1: float, q2: float) -> list[float]:
        return [q1, q2, 0.0, -1.0, 0.0, 0.5, 0.0]

    start = np.array([arm(0.2, 0.3) + arm(-0.2, 1.2)])
    goal = np.array([arm(-0.9, 1.2) + arm(0.9, 0.3)])
    document = validity.model.to_document()
    ends, _ = _gap(document, np.concatenate([start, goal]))
    middle, _ = _gap(document, (start + goal) / 2)
    assert ends.min() > validity.clearance and middle[0] < validity.clearance
    assert validity.configurations(np.concatenate([start, goal])).all()
    assert not validity.edges(start, goal)[0]
    assert not validity.edges(goal, start)[0]


def test_edge_with_an_end_out_of_limits_is_refused() -> None:
    validity = Validity.for_request(preset("dual-iiwa14"))
    q0, q1 = _edges(validity, 0.3, 5)
    q1[0, 1] = validity.model.position_limits[1, 1] + 1e-6
    q0[1, 8] = validity.model.position_limits[8, 0] - 1e-6
    assert not validity.edges(q0[:2], q1[:2]).any()


def test_hand_limit_comes_from_the_model() -> None:
    """Joint 6 at 95 deg bends the hand past 90 deg from the forearm direction: refused by the
    paper preset (limit 90 deg), accepted by dual-iiwa14 (no limit; joint 6 allows 120 deg)."""
    bent = math.radians(95.0)
    paper = Validity.for_request(preset("paper"))
    iiwa = Validity.for_request(preset("dual-iiwa14"))
    for validity in (paper, iiwa):
        posture = _edges(validity, 0.3, 6)[0][:1].copy()
        posture[0, 5] = bent
        document = validity.model.to_document()
        angle = math.degrees(checker.hand_forearm_angle(document["arms"][0], posture[:, :7])[0])
        assert angle == pytest.approx(85.0, abs=1e-9)
        clear = _gap(document, posture)[0][0] >= validity.clearance
        assert bool(validity.configurations(posture)[0]) == (validity is iiwa and clear)
    assert iiwa.configurations(posture)[0], "the iiwa posture must keep its clearance"


SECOND_HAND = math.radians(150.0)
"""Joint 6 of the second arm in the offset-hand tests: a hand-forearm angle of 150 deg there."""


def _offset_hand_model() -> RobotModel:
    """The paper preset with joint 6's zero turned by pi (the hand folded back onto the forearm
    at q6 = 0) and joint 6 free over +-175 deg: its hand-forearm angle is below 90 deg for
    |q6| < 90 deg, so an edge from q6 = -100 to +100 deg has valid ends and a bad middle."""
    document = preset("paper").to_document()
    for arm in document["arms"]:
        arm["dh"][5][3] = math.pi
        arm["position_limits"][5] = [-math.radians(175.0), math.radians(175.0)]
    return RobotModel.from_document(document)


def test_edge_through_a_bent_hand_is_refused_exactly() -> None:
    model = _offset_hand_model()
    validity = Validity.for_request(model)
    document = model.to_document()
    q0 = _edges(Validity.for_request(preset("paper")), 0.3, 7)[0][:1].copy()
    q0[0, 12] = SECOND_HAND
    q0[0, 5] = -math.radians(100.0)
    q1 = q0.copy()
    q1[0, 5] = math.radians(100.0)
    assert validity.configurations(np.concatenate([q0, q1])).all()
    middle = checker.hand_forearm_angle(document["arms"][0], ((q0 + q1) / 2)[:, :7])[0]
    assert math.degrees(middle) == pytest.approx(0.0, abs=1e-9)
    assert not validity.edges(q0, q1)[0]
    # The same motion within one valid range of joint 6 (100 -> 170 deg) is accepted.
    q0[0, 5] = math.radians(170.0)
    assert validity.edges(q0, q1)[0]


def test_hand_checks_of_edges_agree_with_dense_checker_sampling() -> None:
    """Edges of joint 6 only on the offset-hand model, both ends drawn in its valid ranges
    (90 to 175 deg either way round): an edge is accepted exactly when all 201 checker points
    keep the hand limit. The clearance is small, so that the link distance refuses none."""
    model = _offset_hand_model()
    validity = Validity(model, 0.0)
    document = model.to_document()
    rng = np.random.default_rng(8)
    base = _edges(Validity.for_request(preset("paper")), 0.3, 8)[0][:1].copy()
    base[0, 12] = SECOND_HAND
    q0, q1 = np.repeat(base, 100, axis=0), np.repeat(base, 100, axis=0)
    for q in (q0, q1):
        q[:, 5] = rng.choice([-1.0, 1.0], 100) * rng.uniform(
            math.radians(90.5), math.radians(175.0), 100
        )
    dense = _dense(q0, q1).reshape(-1, 14)
    hands = _checker_hands_ok(document, dense).reshape(-1, DENSE + 1).all(axis=1)
    gaps, slack = _gap(document, dense)
    apart = (gaps - slack).reshape(-1, DENSE + 1).min(axis=1)
    assert (apart > validity.clearance).all()
    assert validity.configurations(np.concatenate([q0, q1])).all()
    assert hands.any() and (~hands).any(), "some edges must bend the hand mid-way"
    np.testing.assert_array_equal(validity.edges(q0, q1), hands)


def test_a_batch_answers_as_its_edges_one_by_one() -> None:
    validity = Validity.for_request(preset("dual-iiwa14"))
    q0, q1 = _edges(validity, 1.0, 9)
    batch = validity.edges(q0[:60], q1[:60])
    single = np.array([validity.edges(q0[k : k + 1], q1[k : k + 1])[0] for k in range(60)])
    np.testing.assert_array_equal(batch, single)
    assert batch.any() and (~batch).any()


def test_zero_length_edge_is_its_configuration() -> None:
    validity = Validity.for_request(preset("dual-iiwa14"))
    q = _uniform(validity.model, 200, 10)
    np.testing.assert_array_equal(validity.edges(q, q), validity.configurations(q))


def test_for_request_takes_the_safety_distance_and_margin() -> None:
    model = preset("dual-iiwa14")
    assert Validity.for_request(model).clearance == model.safety_distance
    assert Validity.for_request(model, 0.2).clearance == 0.2
    assert Validity.for_request(model, 0.2, margin=0.5).clearance == pytest.approx(0.3)
    assert Validity.for_request(model, 0.0).clearance == 0.0  # touching allowed


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda v: v.distances(np.zeros(14)), "q must have shape (N, 14), got [14]"),
        (lambda v: v.configurations(np.zeros((3, 7))), "q must have shape (N, 14), got [3, 7]"),
        (
            lambda v: v.edges(np.zeros((2, 14)), np.zeros((3, 14))),
            "q0 and q1 must have the same shape, got [2, 14] and [3, 14]",
        ),
    ],
)
def test_bad_shapes_are_refused_with_their_name(call, message: str) -> None:
    with pytest.raises(PlanningError) as error:
        call(Validity.for_request(preset("dual-iiwa14")))
    assert error.value.code == INVALID_INPUT and error.value.message == message


@pytest.mark.parametrize("clearance", [-1e-9, -1.0, math.nan, math.inf])
def test_clearance_must_be_at_least_zero_and_finite(clearance: float) -> None:
    with pytest.raises(PlanningError) as error:
        Validity(preset("dual-iiwa14"), clearance)
    assert error.value.code == INVALID_INPUT


def test_calls_of_the_certification_answer_as_one(monkeypatch: pytest.MonkeyPatch) -> None:
    """The certification runs in calls of about CHECKPOINT_ROWS configurations, the checkpoint
    called at the question and between calls: cut into calls of one subdivided edge each, it
    gives the same answers."""
    validity = Validity.for_request(preset("dual-iiwa14"))
    q0, q1 = _edges(validity, 1.0, 9)
    whole = validity.edges(q0, q1)
    calls: list[None] = []
    monkeypatch.setattr(validity_module, "CHECKPOINT_ROWS", 1)
    model = preset("dual-iiwa14")
    cut = Validity(model, model.safety_distance, checkpoint=lambda: calls.append(None))
    np.testing.assert_array_equal(cut.edges(q0, q1), whole)
    assert whole.any() and (~whole).any()
    subdivided = 0
    for k in range(q0.shape[0]):
        alone = Validity.for_request(model)
        alone.edges(q0[k : k + 1], q1[k : k + 1])
        subdivided += alone._spent[0] > 0
    assert subdivided > 1
    assert len(calls) >= subdivided, "a call ends with each edge that was subdivided"
