"""Seeded start/goal scenarios for benchmarks and regression suites (pure, numpy only).

A scenario is a start and a goal of both arms (14 joint positions each, rad, in the model's
``joint_names`` order). Every configuration a generator returns is *valid*:

* every joint within its position limits;
* on each arm whose model sets ``min_hand_forearm_angle``, a hand-forearm angle of at least that
  (:func:`~twinarm.planner.verification.least_hand_cosines`; for the paper's 90 deg:
  ``dot(wrist - elbow, hand - wrist) >= 0``);
* no link of one arm closer than the model's safety distance to a link of the other (the 16
  axis-to-axis distances of :func:`~twinarm.planner.verification.link_distances`);
* both wrists inside the shared workspace: each within :data:`REACH_SHARE` of the reach
  (upper arm + forearm) of *both* shoulders (not for ``uniform_scenarios``).

Three families:

``random_scenarios``
    Start and goal drawn independently around the model's ready posture (:data:`READY_POSTURES`):
    each joint uniformly within +-``spread`` rad of it (and within its limits), rejected until
    valid.
``crossing_scenarios``
    Like the paper's example: straight-line wrist motions (both wrists on straight lines over a
    shared time) that would bring the wrists closer than the safety distance, so moving the arms
    independently would collide. The start is drawn as above; the wrists are sent through two
    points less than the safety distance apart around a meeting point near the midpoint of the
    start's wrists at an instant ``u`` near 1/2, so each wrist ends roughly where the other
    began; the goal's elbows (arm angle), hand directions and joint 7 come from another draw
    around the ready posture, by closed-form inverse kinematics.
``uniform_scenarios``
    Start and goal each drawn uniformly over the whole joint position limits, rejected until
    valid, without the shared-workspace condition: the point is the whole joint ranges, where
    the arms may be far apart, folded or reaching behind.

Sampling is bounded: a generator makes at most ``max_tries`` draws (default
:data:`TRIES_PER_SCENARIO` per scenario asked for) and raises :class:`ScenarioError`, with the
rejection reasons counted, when it runs out. The same model, count, seed and settings always give
the same scenarios (numpy's PCG64 through ``default_rng(seed)``).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from twinarm.planner.errors import PlanningError
from twinarm.planner.geometry import norm, unit
from twinarm.planner.inverse_kinematics import arm_angle, branches_of, elbow_at_arm_angle, solve
from twinarm.planner.kinematics import HAND, WRIST
from twinarm.planner.layout import JOINT_COUNT
from twinarm.planner.model import RobotModel
from twinarm.planner.verification import (
    arm_points,
    hand_direction_cosines,
    least_hand_cosines,
    link_distances,
)

READY_POSTURES: dict[str, tuple[float, ...]] = {
    # Elbows bent up and out, wrists 0.43 m in front of the shoulders, 0.33 m apart at 0.43 m
    # high (0.83 of the reach from the other shoulder), hands pointing forward (bent 29 deg up
    # from the forearms); joint 2 at 0.5 keeps the spread 0.15 rad off the shoulder singularity.
    "dual-iiwa14": (
        *(-0.4, 0.5, 0.0, -1.9, 0.0, -0.5, 0.0),
        *(0.4, 0.5, 0.0, -1.9, 0.0, -0.5, 0.0),
    ),
    # Table I's start of the paper (elbows out, wrists in front of the shoulders at y = 80), the
    # second arm the mirror image of the first about x = 50, hands bent 46 deg from the forearms
    # instead of the table's 90 (the hand-forearm limit).
    "paper": (
        *(1.70, 0.60, 0.0, -2.05, -1.57, 0.8, 0.0),
        *(1.4416, 0.60, 0.0, -2.05, 1.57, 0.8, 0.0),
    ),
}
"""A sensible ready posture (14 joints, rad) of each embedded model, keyed by model name."""

SPREAD = 0.35
"""Default half-width (rad) of the uniform draw of each joint around the ready posture."""
REACH_SHARE = 0.95
"""Largest shoulder-wrist distance of the shared workspace, as a share of upper arm + forearm
(dimensionless): a fully stretched arm is a singular configuration."""
TRIES_PER_SCENARIO = 1000
"""Default bound on draws per scenario asked for, before :class:`ScenarioError`."""
CROSSING_INSTANT = (0.4, 0.6)
"""Range of the shared conditional time at which crossing wrists pass each other."""
CROSSING_GAP_SHARE = 0.9
"""Largest wrist distance at the crossing instant, as a share of the safety distance."""
MEETING_SCATTER = 0.25
"""Radius of the ball around the start's wrist midpoint where the wrists meet, as a share of
the start's wrist distance (dimensionless)."""


class ScenarioError(RuntimeError):
    """A generator could not produce its scenarios (no ready posture, or tries exhausted)."""


@dataclass(frozen=True, eq=False)
class Scenario:
    """A named start and goal of both arms.

    Attributes:
        name: unique within a suite, e.g. ``"dual-iiwa14-random-s0-0007"``.
        start, goal: shape (14,), rad, in the model's ``joint_names`` order.
    """

    name: str
    start: np.ndarray
    goal: np.ndarray

    def to_document(self) -> dict[str, Any]:
        """A plain JSON-able dict ``{"name": str, "start": [14 floats], "goal": [14 floats]}``."""
        return {"name": self.name, "start": self.start.tolist(), "goal": self.goal.tolist()}

    @classmethod
    def from_document(cls, document: Mapping[str, Any]) -> Scenario:
        """The inverse of :meth:`to_document`; raises ``ValueError`` saying which field is bad."""
        if not isinstance(document, Mapping):
            raise ValueError("a scenario document must be an object")
        unknown = set(document) - {"name", "start", "goal"}
        if unknown:
            raise ValueError(f"scenario document: unknown field(s) {sorted(unknown)}")
        name = document.get("name")
        if not isinstance(name, str) or not name:
            raise ValueError("scenario document: name must be a non-empty string")
        return cls(name, _joints(document, "start", name), _joints(document, "goal", name))


def _joints(document: Mapping[str, Any], key: str, name: str) -> np.ndarray:
    values = document.get(key)
    if not isinstance(values, list | tuple) or len(values) != JOINT_COUNT:
        raise ValueError(f"scenario {name!r}: {key} must list {JOINT_COUNT} numbers (rad)")
    for j, value in enumerate(values):
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            raise ValueError(
                f"scenario {name!r}: {key}[{j}] must be a finite number, got {value!r}"
            )
    return np.array(values, dtype=float)


def suite_document(scenarios: list[Scenario]) -> list[dict[str, Any]]:
    """Plain JSON-able list of the scenarios' documents."""
    return [s.to_document() for s in scenarios]


def suite_from_document(document: list[Mapping[str, Any]]) -> list[Scenario]:
    """Scenarios from :func:`suite_document`'s output; raises ``ValueError`` on a bad entry."""
    if not isinstance(document, list):
        raise ValueError("a scenario suite document must be a list of scenario objects")
    return [Scenario.from_document(entry) for entry in document]


# --- validity ------------------------------------------------------------------------------------


def ready_posture(model: RobotModel) -> np.ndarray:
    """Shape (14,), rad: the model's entry of :data:`READY_POSTURES`; ``ScenarioError`` if none."""
    if model.name not in READY_POSTURES:
        raise ScenarioError(
            f"no ready posture for model {model.name!r} (known: {sorted(READY_POSTURES)}); "
            f"pass ready= (14 joint positions, rad)"
        )
    return np.array(READY_POSTURES[model.name], dtype=float)


def rejection(model: RobotModel, q: np.ndarray, *, shared_workspace: bool = True) -> str | None:
    """Why configurations q (14,), rad, are not valid (see the module docstring), or ``None``;
    ``shared_workspace=False`` leaves out the shared-workspace condition."""
    limits = model.position_limits
    outside = np.flatnonzero((q < limits[:, 0]) | (q > limits[:, 1]))
    if outside.size:
        return "joint outside its limits"
    p = arm_points(model, q[None])[0]
    cosines = hand_direction_cosines(p[None])[0]
    for arm, cosine, least in zip(model.arms, cosines, least_hand_cosines(model), strict=True):
        if cosine < least:
            limit = math.degrees(arm.min_hand_forearm_angle or 0.0)
            return f"arm {arm.name!r}: hand-forearm angle below {limit:.6g} deg"
    for arm in model.arms if shared_workspace else ():
        reach = REACH_SHARE * (arm.upper_arm + arm.forearm)
        if np.any(norm(p[:, WRIST] - arm.shoulder) > reach):
            return "wrist outside the shared workspace"
    if float(link_distances(p[None])[0].min()) < model.safety_distance:
        return "links closer than the safety distance"
    return None


def wrist_closest_approach(model: RobotModel, start: np.ndarray, goal: np.ndarray) -> float:
    """Least wrist distance, model units, while both wrists move on straight lines from their
    start to their goal points over one shared time (stage 1's unpushed motion)."""
    p = arm_points(model, np.stack([start, goal]))
    r0 = p[0, 1, WRIST] - p[0, 0, WRIST]
    rate = (p[1, 1, WRIST] - p[1, 0, WRIST]) - r0
    rate2 = float(rate @ rate)
    u = 0.0 if rate2 == 0.0 else min(max(-float(r0 @ rate) / rate2, 0.0), 1.0)
    return float(norm(r0 + u * rate))


# --- generators ----------------------------------------------------------------------------------


def random_scenarios(
    model: RobotModel,
    count: int,
    seed: int,
    *,
    spread: float = SPREAD,
    ready: np.ndarray | None = None,
    max_tries: int | None = None,
) -> list[Scenario]:
    """``count`` scenarios with start and goal drawn independently around the ready posture.

    Args:
        model: the robot.
        count: number of scenarios.
        seed: seed of the generator.
        spread: half-width (rad) of each joint's uniform draw around ``ready``.
        ready: shape (14,) rad; default :func:`ready_posture` of the model.
        max_tries: bound on configuration draws (default ``TRIES_PER_SCENARIO * count``).

    Raises:
        ScenarioError: if the draws run out first (the message counts the rejection reasons).
    """
    sampler = _Sampler.around_ready(model, seed, spread, ready, max_tries, count, "random")
    scenarios = []
    for k in range(count):
        start = sampler.configuration()
        goal = sampler.configuration()
        scenarios.append(
            Scenario(name=f"{model.name}-random-s{seed}-{k:04d}", start=start, goal=goal)
        )
    return scenarios


def crossing_scenarios(
    model: RobotModel,
    count: int,
    seed: int,
    *,
    spread: float = SPREAD,
    ready: np.ndarray | None = None,
    max_tries: int | None = None,
) -> list[Scenario]:
    """``count`` scenarios whose straight-line wrist motions come closer than the safety distance.

    Args and raises: as :func:`random_scenarios`. Every scenario returned has
    ``wrist_closest_approach(model, start, goal) < model.safety_distance``.
    """
    sampler = _Sampler.around_ready(model, seed, spread, ready, max_tries, count, "crossing")
    scenarios = []
    while len(scenarios) < count:
        start = sampler.configuration()
        goal = sampler.crossing_goal(start)
        if goal is None:
            continue
        if wrist_closest_approach(model, start, goal) >= model.safety_distance:
            sampler.reject("wrists do not come closer than the safety distance")
            continue
        name = f"{model.name}-crossing-s{seed}-{len(scenarios):04d}"
        scenarios.append(Scenario(name=name, start=start, goal=goal))
    return scenarios


def uniform_scenarios(
    model: RobotModel,
    count: int,
    seed: int,
    *,
    max_tries: int | None = None,
) -> list[Scenario]:
    """``count`` scenarios with start and goal each drawn uniformly over the joint position
    limits and kept when valid (limits, the model's hand-forearm limits, links at least the
    model's safety distance apart; no shared-workspace condition). Named
    ``"<model>-uniform-s<seed>-<index>"``.

    Args:
        model: the robot.
        count: number of scenarios.
        seed: seed of the generator.
        max_tries: bound on configuration draws (default ``TRIES_PER_SCENARIO * count``).

    Raises:
        ScenarioError: if the draws run out first (the message counts the rejection reasons).
    """
    limits = model.position_limits
    sampler = _Sampler(
        model,
        seed,
        (limits[:, 0], limits[:, 1]),
        max_tries,
        count,
        "uniform",
        "over the joint limits",
        shared_workspace=False,
    )
    scenarios = []
    for k in range(count):
        start = sampler.configuration()
        goal = sampler.configuration()
        scenarios.append(
            Scenario(name=f"{model.name}-uniform-s{seed}-{k:04d}", start=start, goal=goal)
        )
    return scenarios


class _Sampler:
    """Bounded rejection sampling of valid configurations in a box of joint positions."""

    def __init__(
        self,
        model: RobotModel,
        seed: int,
        box: tuple[np.ndarray, np.ndarray],
        max_tries: int | None,
        count: int,
        family: str,
        setting: str,
        *,
        shared_workspace: bool = True,
    ) -> None:
        """``box``: lower and upper bounds (14,) each, rad, of the uniform draw; ``setting``
        describes the draw in the exhaustion message."""
        if count < 0:
            raise ValueError(f"count must be >= 0, got {count}")
        self.model = model
        self.low, self.high = box
        self.rng = np.random.default_rng(seed)
        self.budget = TRIES_PER_SCENARIO * max(count, 1) if max_tries is None else max_tries
        self.tries = 0
        self.reasons: Counter[str] = Counter()
        self.count = count
        self.family = family
        self.setting = setting
        self.seed = seed
        self.shared_workspace = shared_workspace

    @classmethod
    def around_ready(
        cls,
        model: RobotModel,
        seed: int,
        spread: float,
        ready: np.ndarray | None,
        max_tries: int | None,
        count: int,
        family: str,
    ) -> _Sampler:
        """Draws within +-``spread`` rad of ``ready`` (default the model's ready posture)."""
        if not (math.isfinite(spread) and spread >= 0.0):
            raise ValueError(f"spread must be a finite angle >= 0 (rad), got {spread!r}")
        ready = ready_posture(model) if ready is None else np.asarray(ready, dtype=float)
        if ready.shape != (JOINT_COUNT,):
            raise ValueError(f"ready must have {JOINT_COUNT} joint positions (rad)")
        limits = model.position_limits
        low = np.maximum(ready - spread, limits[:, 0])
        high = np.minimum(ready + spread, limits[:, 1])
        if np.any(low > high):
            j = int(np.flatnonzero(low > high)[0])
            raise ScenarioError(
                f"ready posture: joint {model.joint_names[j]} = {ready[j]:.6g} rad is more "
                f"than the spread {spread:g} rad outside its limits {limits[j].tolist()}"
            )
        return cls(model, seed, (low, high), max_tries, count, family, f"spread {spread:g} rad")

    def _draw(self) -> np.ndarray:
        if self.tries >= self.budget:
            raise self._exhausted()
        self.tries += 1
        return self.rng.uniform(self.low, self.high)

    def reject(self, reason: str) -> None:
        self.reasons[reason] += 1

    def configuration(self) -> np.ndarray:
        """A valid configuration (14,), rad."""
        while True:
            q = self._draw()
            reason = rejection(self.model, q, shared_workspace=self.shared_workspace)
            if reason is None:
                return q
            self.reject(reason)

    def crossing_goal(self, start: np.ndarray) -> np.ndarray | None:
        """A valid goal (14,) whose wrists cross the start's, or ``None`` (reason recorded)."""
        model = self.model
        template = self._draw()
        p = arm_points(model, np.stack([start, template]))
        s = p[0, :, WRIST]
        separation = float(norm(s[1] - s[0]))
        meeting = (s[0] + s[1]) / 2 + _in_ball(self.rng, MEETING_SCATTER * separation)
        gap = _in_ball(self.rng, CROSSING_GAP_SHARE * model.safety_distance / 2)
        u = self.rng.uniform(*CROSSING_INSTANT)
        targets = (meeting + gap, meeting - gap)
        goal = np.empty(JOINT_COUNT)
        for i, arm in enumerate(model.arms):
            own = slice(7 * i, 7 * i + 7)
            wrist = (s[i] + (targets[i] - s[i]) / u)[None]
            psi = arm_angle(arm, template[None, own])
            hand = unit(p[1, i, HAND] - p[1, i, WRIST])[None]
            try:
                elbow = elbow_at_arm_angle(arm, wrist, psi)
            except PlanningError:
                self.reject("crossing goal: wrist out of the arm's reach")
                return None
            goal[own] = solve(
                arm,
                elbow,
                wrist,
                hand,
                template[None, 7 * i + 6],
                branches_of(arm, template[own]),
                template[own],
            )[0]
        # Each joint's value nearest the template (IK returns first joints of pairs in (-pi, pi]).
        goal = template + np.angle(np.exp(1j * (goal - template)))
        reason = rejection(model, goal)
        if reason is not None:
            self.reject(f"crossing goal: {reason}")
            return None
        return goal

    def _exhausted(self) -> ScenarioError:
        reasons = ", ".join(f"{why} ({n})" for why, n in self.reasons.most_common())
        return ScenarioError(
            f"{self.family}_scenarios: model {self.model.name!r}, seed {self.seed}: "
            f"{self.budget} draws exhausted before {self.count} scenarios ({self.setting}); "
            f"rejected: {reasons or 'none'}"
        )


def _in_ball(rng: np.random.Generator, radius: float) -> np.ndarray:
    """A point (3,) drawn uniformly in the ball of ``radius`` about the origin."""
    direction = rng.normal(size=3)
    length = float(np.linalg.norm(direction))
    direction = direction / length if length > 0 else np.array([1.0, 0.0, 0.0])
    return direction * radius * float(rng.uniform()) ** (1 / 3)


__all__ = [
    "READY_POSTURES",
    "Scenario",
    "ScenarioError",
    "crossing_scenarios",
    "random_scenarios",
    "ready_posture",
    "rejection",
    "suite_document",
    "suite_from_document",
    "uniform_scenarios",
    "wrist_closest_approach",
]
