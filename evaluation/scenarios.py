"""Seeded start/goal scenarios for benchmarks and regression suites (numpy only).

A scenario is a start and a goal of both arms (14 joint positions each, rad, in the model's
``joint_names`` order) and, for the families with obstacles, the request's obstacle shape
documents (world frame, as on the wire). Every configuration a generator returns is *valid*,
decided by the independent checker (:mod:`.checker`) on the model document:

* every joint within its position limits;
* on each arm whose model sets ``min_hand_forearm_angle``, a hand-forearm angle of at least that;
* no collision in the model's world: every checked pair (arm against arm, each arm's bodies
  against the surroundings, e.g. the table, and the scenario's obstacles, each arm against
  itself) at least the model's surface gap apart (:func:`.checker.first_collisions`); for a
  version-1 model document without obstacles, as before the world: the link axes of the two
  arms at least ``safety_distance`` apart (:mod:`._scenarios_v1`, the same scenarios bit for
  bit as before);
* both wrists inside the shared workspace: each within :data:`REACH_SHARE` of the reach
  (upper arm + forearm) of *both* shoulders (not for ``uniform_scenarios``).

Families (the model is a :class:`~twinarm.planner.RobotModel` or its document):

``random``
    Start and goal drawn independently around the model's ready posture (:data:`READY_POSTURES`):
    each joint uniformly within +-``spread`` rad of it (and within its limits), rejected until
    valid.
``crossing``
    Like the paper's example: straight-line wrist motions (both wrists on straight lines over a
    shared time) that would bring the hands into contact (wrists closer than the gap plus both
    hands' radii), so moving the arms independently would collide. The start is drawn as above;
    the wrists are sent through two points that close around a meeting point near the midpoint
    of the start's wrists at an instant ``u`` near 1/2, so each wrist ends roughly where the
    other began; the goal keeps another draw's hand directions (by :mod:`._reaching`).
``uniform``
    Start and goal each drawn uniformly over the whole joint position limits, rejected until
    valid, without the shared-workspace condition: the whole joint ranges, above the table.
``box``
    A box standing on the support (the table; without one, a level :data:`SUPPORT_DROP` reaches
    below the shoulders) in front of the arms, between them, start and goal drawn around the
    ready posture clear of it.
``clutter``
    4 to 12 boxes and spheres scattered in the shared workspace in front of the arms, start and
    goal drawn around the ready posture among them.
``shelf``
    A shelf of boxes in front of the arms (two levels of two compartments, one column per arm),
    the start around the ready posture, the goal with one hand or both (half of the scenarios
    each) inside one of its arm's compartments, pointing in.
``pose``
    The ``random`` family's scenarios with the goal given as hand poses: the tool frames of the
    drawn goal configuration by the checker's own kinematics (:mod:`._pose_goals`); the planner
    chooses the goal configuration. Not in the default suite (``twinarm evaluate --families
    pose``).

The obstacle families are laid out in the model's own frame: ``up`` the table's normal (else
+z), ``forward`` the horizontal direction from the shoulders' midpoint to the ready wrists'
midpoint, sizes in shares of the arm's reach, so that they fit both presets (the paper's units
included).

Sampling is bounded: a generator makes at most ``max_tries`` draws (default
:data:`TRIES_PER_SCENARIO` per scenario asked for, :data:`CROSSING_TRIES_PER_SCENARIO` for the
crossing family) and raises :class:`ScenarioError`, with the
rejection reasons counted, when it runs out. The same model, count, seed and settings always give
the same scenarios (numpy's PCG64 through ``default_rng(seed)``).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import checker
from ._reaching import reach
from ._world_model import is_version_1

JOINT_COUNT = checker.JOINT_COUNT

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
OBSTACLE_SPREAD = 0.5
"""Half-width (rad) of the draws around the ready posture in the obstacle families."""
REACH_SHARE = 0.95
"""Largest shoulder-wrist distance of the shared workspace, as a share of upper arm + forearm
(dimensionless): a fully stretched arm is a singular configuration."""
TRIES_PER_SCENARIO = 1000
"""Default bound on draws per scenario asked for, before :class:`ScenarioError`."""
CROSSING_TRIES_PER_SCENARIO = 10_000
"""The crossing family's default bound on draws per scenario: few crossing goals are clear of
the link capsules (dual-iiwa14, seeds 0-19 of 3 scenarios: 1123 draws a scenario on average,
3160 at worst), so :data:`TRIES_PER_SCENARIO` ran out for most seeds."""
DRAW_BATCH = 8
"""Configurations drawn and checked together (the checker's numpy work is shared by a batch)."""
CROSSING_INSTANT = (0.4, 0.6)
"""Range of the shared conditional time at which crossing wrists pass each other."""
CROSSING_GAP_SHARE = 0.9
"""Largest wrist distance at the crossing instant, as a share of the hands' contact distance."""
MEETING_SCATTER = 0.25
"""Radius of the ball around the start's wrist midpoint where the wrists meet, as a share of
the start's wrist distance (dimensionless)."""
LINE_CHECKS = 21
"""Configurations along the straight joint line at which the box family checks that it is
blocked."""
SUPPORT_DROP = 0.6
"""Without a table, the support of the obstacle families lies this share of the reach below the
shoulders."""
BOX_HALF_WIDTH = (0.04, 0.08)
"""Range of the box family's horizontal half sizes, shares of the reach."""
BOX_HALF_HEIGHT = (0.15, 0.3)
"""Range of the box's half height, shares of the reach."""
BOX_FORWARD = (0.45, 0.65)
"""Range of the box's distance in front of the shoulders, shares of the reach."""
BOX_LATERAL = 0.05
"""The box's centre is at most this share of the shoulders' distance off their midline."""
CLUTTER_COUNT = (4, 12)
"""Least and most obstacles of a clutter scenario."""
CLUTTER_SIZE = (0.03, 0.07)
"""Range of the clutter's radii and half sizes, shares of the reach."""
CLUTTER_FORWARD = (0.2, 0.9)
"""Range of the clutter's distance in front of the shoulders, shares of the reach."""
CLUTTER_TRIES = 100
"""Configuration draws per clutter layout before the layout is drawn again."""
SHELF_FRONT = (0.7, 0.8)
"""Range of the shelf's front distance from the shoulders, shares of the reach."""
SHELF_DEPTH = 0.45
"""The shelf's depth, share of the reach."""
SHELF_LEVEL = 0.6
"""A compartment's inner height, share of the reach."""
SHELF_BOARD = 0.012
"""Half thickness of the shelf's boards, share of the reach."""
SHELF_MARGIN = 0.4
"""How far the shelf reaches sideways beyond each shoulder, share of the reach."""
SHELF_WRIST_DEPTH = (0.0, 0.1)
"""Range of how deep the wrist is inside its compartment at the goal, shares of the depth (the
hand points in from there)."""
SHELF_BOTH_HANDS = 0.5
"""Probability that both hands reach into the shelf at the goal (else one, chosen at random; the
other arm's goal is drawn around the ready posture)."""
SHELF_TRIES = 20
"""Goal draws per shelf and start before the start is drawn again."""


class ScenarioError(RuntimeError):
    """A generator could not produce its scenarios (no ready posture, or tries exhausted)."""


@dataclass(frozen=True, eq=False)
class Scenario:
    """A named start and goal of both arms, with the request's obstacles.

    Attributes:
        name: unique within a suite, e.g. ``"dual-iiwa14-random-s0-0007"``.
        start, goal: shape (14,), rad, in the model's ``joint_names`` order.
        obstacles: the obstacle shape documents (world frame) the plan request carries.
        goal_poses: for the ``pose`` family, the tool-frame poses of ``goal`` (one per arm,
            ``{"position", "orientation"}``) that the plan request gives instead of ``goal``.
    """

    name: str
    start: np.ndarray
    goal: np.ndarray
    obstacles: tuple[dict[str, Any], ...] = ()
    goal_poses: tuple[dict[str, Any], ...] = ()

    def to_document(self) -> dict[str, Any]:
        """A plain JSON-able dict ``{"name", "start": [14], "goal": [14]}`` with
        ``"obstacles": [...]`` when there are any."""
        document: dict[str, Any] = {
            "name": self.name,
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
        }
        if self.obstacles:
            document["obstacles"] = [dict(shape) for shape in self.obstacles]
        if self.goal_poses:
            document["goal_poses"] = [dict(pose) for pose in self.goal_poses]
        return document

    @classmethod
    def from_document(cls, document: Mapping[str, Any]) -> Scenario:
        """The inverse of :meth:`to_document`; raises ``ValueError`` saying which field is bad."""
        if not isinstance(document, Mapping):
            raise ValueError("a scenario document must be an object")
        unknown = set(document) - {"name", "start", "goal", "obstacles", "goal_poses"}
        if unknown:
            raise ValueError(f"scenario document: unknown field(s) {sorted(unknown)}")
        name = document.get("name")
        if not isinstance(name, str) or not name:
            raise ValueError("scenario document: name must be a non-empty string")
        obstacles = document.get("obstacles", [])
        if not isinstance(obstacles, list) or not all(isinstance(o, dict) for o in obstacles):
            raise ValueError(f"scenario {name!r}: obstacles must be a list of shape objects")
        return cls(
            name,
            _joints(document, "start", name),
            _joints(document, "goal", name),
            tuple(obstacles),
            tuple(document.get("goal_poses", ())),
        )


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


# --- the model and its frame ----------------------------------------------------------------------


def model_document(model: Any) -> Mapping[str, Any]:
    """The model document of a model (anything with ``to_document()``) or the document itself."""
    return model.to_document() if hasattr(model, "to_document") else model


def ready_posture(model: Any) -> np.ndarray:
    """Shape (14,), rad: the model's entry of :data:`READY_POSTURES`; ``ScenarioError`` if none."""
    name = model_document(model)["name"]
    if name not in READY_POSTURES:
        raise ScenarioError(
            f"no ready posture for model {name!r} (known: {sorted(READY_POSTURES)}); "
            f"pass ready= (14 joint positions, rad)"
        )
    return np.array(READY_POSTURES[name], dtype=float)


def _arm_points(document: Mapping[str, Any], q: np.ndarray) -> np.ndarray:
    """Shape (2, 5, 3): base, shoulder, elbow, wrist, hand end of both arms at q (14,)."""
    return np.stack(
        [checker.arm_points(arm, q[7 * m : 7 * m + 7])[0] for m, arm in enumerate(document["arms"])]
    )


def arm_reach(arm_doc: Mapping[str, Any]) -> float:
    """Upper arm + forearm (d_3 + d_5), model units."""
    return float(arm_doc["dh"][2][2] + arm_doc["dh"][4][2])


def hand_contact_distance(document: Mapping[str, Any]) -> float:
    """Model units: the wrist distance below which the hands (the last link of each arm) come
    closer than the surface gap: the gap plus both last links' radii."""
    radii = []
    for arm in document["arms"]:
        radii.append(float(arm["links"][-1]["radius"] if "links" in arm else arm["link_radius"]))
    return checker.surface_gap(document) + sum(radii)


@dataclass(frozen=True)
class Layout:
    """Where the obstacle families put things (world frame, model units).

    Attributes:
        center: the midpoint of the shoulders.
        forward, lateral, up: unit vectors, a right-handed frame (lateral = up x forward).
        support: the level (along ``up``) things stand on.
        wrist_level: the ready wrists' mean level (along ``up``).
        reach: the mean arm reach (upper arm + forearm).
        width: the shoulders' distance.
    """

    center: np.ndarray
    forward: np.ndarray
    lateral: np.ndarray
    up: np.ndarray
    support: float
    wrist_level: float
    reach: float
    width: float

    def point(self, forward: float, lateral: float, level: float) -> np.ndarray:
        """The world point ``forward`` ahead of the shoulders' midpoint, ``lateral`` sideways
        and at ``level`` along up."""
        base = self.center - (self.center @ self.up) * self.up
        return base + forward * self.forward + lateral * self.lateral + level * self.up

    def rotation(self) -> np.ndarray:
        """Shape (3, 3): the layout's axes as columns."""
        return np.stack([self.forward, self.lateral, self.up], axis=1)


def layout(model: Any, ready: np.ndarray | None = None) -> Layout:
    """The :class:`Layout` of a model (its ready posture, shoulders and table)."""
    document = model_document(model)
    ready = ready_posture(document) if ready is None else ready
    p = _arm_points(document, ready)
    up = np.array([0.0, 0.0, 1.0])
    support = None
    for shape in document.get("world", []):
        if shape.get("type") == "plane":
            normal = np.asarray(shape["normal"], dtype=float)
            up, support = normal / np.linalg.norm(normal), None
            support = float(np.asarray(shape["point"], dtype=float) @ up)
            break
    center = p[:, 1].mean(axis=0)
    ahead = p[:, 3].mean(axis=0) - center
    forward = ahead - (ahead @ up) * up
    forward /= np.linalg.norm(forward)
    size = float(np.mean([arm_reach(arm) for arm in document["arms"]]))
    if support is None:
        support = float(center @ up) - SUPPORT_DROP * size
    return Layout(
        center=center,
        forward=forward,
        lateral=np.cross(up, forward),
        up=up,
        support=support,
        wrist_level=float(p[:, 3].mean(axis=0) @ up),
        reach=size,
        width=float(np.linalg.norm(p[0, 1] - p[1, 1])),
    )


def _box(name: str, center: np.ndarray, half_sizes: Sequence[float], yaw: float = 0.0) -> dict:
    """A box document (rpy with only a yaw) with plain floats."""
    return {
        "type": "box",
        "name": name,
        "center": [float(v) for v in center],
        "half_sizes": [float(v) for v in half_sizes],
        "rpy": [0.0, 0.0, float(yaw)],
    }


def _layout_yaw(frame: Layout) -> float:
    """The yaw (rad, about z) that turns the world x axis to ``forward`` (0 unless up is z)."""
    return float(math.atan2(frame.forward[1], frame.forward[0]))


# --- validity ------------------------------------------------------------------------------------


class Validity:
    """Decides whether configurations are valid (see the module docstring) in a model's world
    with given obstacles; the checker's world is built once per obstacle set."""

    def __init__(self, model: Any, obstacles: Sequence[Mapping[str, Any]] = ()) -> None:
        self.document = model_document(model)
        self.legacy = None
        if is_version_1(self.document) and not obstacles:
            from twinarm.planner import RobotModel

            self.legacy = RobotModel.from_document(self.document)
            self.axis_distance = float(self.document["safety_distance"])
        self.world = checker.World(self.document, obstacles)
        self.gap = checker.surface_gap(self.document)
        self.limits = np.vstack(
            [np.asarray(arm["position_limits"], dtype=float) for arm in self.document["arms"]]
        )

    def rejection(self, q: np.ndarray, *, shared_workspace: bool = True) -> str | None:
        """Why q (14,) rad is not valid, or ``None``."""
        return self.rejections(np.asarray(q)[None], shared_workspace=shared_workspace)[0]

    def rejections(self, q: np.ndarray, *, shared_workspace: bool = True) -> list[str | None]:
        """For each configuration of q (N, 14) rad, why it is not valid, or ``None``; the
        cheap conditions first, the collision check only on the configurations they keep.
        A version-1 document without obstacles: :func:`._scenarios_v1.rejection` (as before the
        world)."""
        if self.legacy is not None:
            from . import _scenarios_v1 as scenarios_v1

            return [
                scenarios_v1.rejection(
                    self.legacy,
                    x,
                    REACH_SHARE,
                    axis_distance=self.axis_distance,
                    shared_workspace=shared_workspace,
                )
                for x in q
            ]
        reasons: list[str | None] = [None] * len(q)
        outside = np.any((q < self.limits[:, 0]) | (q > self.limits[:, 1]), axis=1)
        for n in np.flatnonzero(outside):
            reasons[n] = "joint outside its limits"
        for m, arm in enumerate(self.document["arms"]):
            limit = checker.hand_forearm_limit(arm)
            if limit is None:
                continue
            angle = checker.hand_forearm_angle(arm, q[:, 7 * m : 7 * m + 7])
            for n in np.flatnonzero(angle < limit):
                reasons[n] = reasons[n] or (
                    f"arm {arm['name']!r}: hand-forearm angle below {math.degrees(limit):.6g} deg"
                )
        if shared_workspace:
            points = [
                checker.arm_points(arm, q[:, 7 * m : 7 * m + 7])
                for m, arm in enumerate(self.document["arms"])
            ]
            for m, arm in enumerate(self.document["arms"]):
                limit = REACH_SHARE * arm_reach(arm)
                for wrists in points:
                    far = np.linalg.norm(wrists[:, 3] - points[m][:, 1], axis=1) > limit
                    for n in np.flatnonzero(far):
                        reasons[n] = reasons[n] or "wrist outside the shared workspace"
        kept = [n for n, reason in enumerate(reasons) if reason is None]
        if kept:
            found = checker.first_collisions(self.world, q[kept], self.gap)
            for n, collision in zip(kept, found, strict=True):
                if collision is not None:
                    reasons[n] = f"{collision[0]} collision"
        return reasons


def rejection(
    model: Any,
    q: np.ndarray,
    *,
    shared_workspace: bool = True,
    obstacles: Sequence[Mapping[str, Any]] = (),
) -> str | None:
    """Why configurations q (14,), rad, are not valid (see the module docstring), or ``None``;
    ``shared_workspace=False`` leaves out the shared-workspace condition."""
    return Validity(model, obstacles).rejection(q, shared_workspace=shared_workspace)


def wrist_closest_approach(model: Any, start: np.ndarray, goal: np.ndarray) -> float:
    """Least wrist distance, model units, while both wrists move on straight lines from their
    start to their goal points over one shared time (stage 1's unpushed motion)."""
    document = model_document(model)
    a, b = _arm_points(document, start)[:, 3], _arm_points(document, goal)[:, 3]
    r0 = a[1] - a[0]
    rate = (b[1] - b[0]) - r0
    rate2 = float(rate @ rate)
    u = 0.0 if rate2 == 0.0 else min(max(-float(r0 @ rate) / rate2, 0.0), 1.0)
    return float(np.linalg.norm(r0 + u * rate))


def line_collides(validity: Validity, start: np.ndarray, goal: np.ndarray) -> bool:
    """Some of :data:`LINE_CHECKS` configurations along the straight joint line collide (tells
    how many scenarios of a family a straight joint motion cannot solve)."""
    lam = np.linspace(0.0, 1.0, LINE_CHECKS)[:, None]
    q = start + lam * (goal - start)
    for kind in validity.world.kinds():
        least, _ = checker.least_gaps(validity.world, q, kind)
        if np.any(least < validity.gap):
            return True
    return False


# --- generators ----------------------------------------------------------------------------------


def random_scenarios(
    model: Any,
    count: int,
    seed: int,
    *,
    spread: float = SPREAD,
    ready: np.ndarray | None = None,
    max_tries: int | None = None,
) -> list[Scenario]:
    """``count`` scenarios with start and goal drawn independently around the ready posture.

    Args:
        model: the robot (a RobotModel or its document).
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
        scenarios.append(Scenario(f"{sampler.name}-random-s{seed}-{k:04d}", start, goal))
    return scenarios


def crossing_scenarios(
    model: Any,
    count: int,
    seed: int,
    *,
    spread: float = SPREAD,
    ready: np.ndarray | None = None,
    max_tries: int | None = None,
) -> list[Scenario]:
    """``count`` scenarios whose straight-line wrist motions bring the hands into contact.

    Args and raises: as :func:`random_scenarios` (``max_tries`` defaults to
    :data:`CROSSING_TRIES_PER_SCENARIO` per scenario). Every scenario returned has
    ``wrist_closest_approach(model, start, goal) < hand_contact_distance(document)``.
    """
    if max_tries is None:
        max_tries = CROSSING_TRIES_PER_SCENARIO * max(count, 1)
    sampler = _Sampler.around_ready(model, seed, spread, ready, max_tries, count, "crossing")
    contact = hand_contact_distance(sampler.document)
    legacy = sampler.validity.legacy
    scenarios = []
    while len(scenarios) < count:
        start = sampler.configuration()
        if legacy is not None:  # version 1: as before, by the planner's closed-form IK
            from . import _scenarios_v1 as scenarios_v1

            axis_distance = sampler.validity.axis_distance
            goal = scenarios_v1.crossing_goal(sampler, legacy, start, axis_distance=axis_distance)
            closest = (
                None if goal is None else scenarios_v1.wrist_closest_approach(legacy, start, goal)
            )
        else:
            goal = sampler.crossing_goal(start, contact)
            closest = (
                None if goal is None else wrist_closest_approach(sampler.document, start, goal)
            )
        if goal is None:
            continue
        if closest >= contact:
            sampler.reject("wrists do not come closer than the hands' contact distance")
            continue
        name = f"{sampler.name}-crossing-s{seed}-{len(scenarios):04d}"
        scenarios.append(Scenario(name, start, goal))
    return scenarios


def uniform_scenarios(
    model: Any,
    count: int,
    seed: int,
    *,
    max_tries: int | None = None,
) -> list[Scenario]:
    """``count`` scenarios with start and goal each drawn uniformly over the joint position
    limits and kept when valid (limits, the model's hand-forearm limits, no collision in the
    model's world: above the table; no shared-workspace condition). Named
    ``"<model>-uniform-s<seed>-<index>"``.

    Args:
        model: the robot (a RobotModel or its document).
        count: number of scenarios.
        seed: seed of the generator.
        max_tries: bound on configuration draws (default ``TRIES_PER_SCENARIO * count``).

    Raises:
        ScenarioError: if the draws run out first (the message counts the rejection reasons).
    """
    document = model_document(model)
    limits = np.vstack(
        [np.asarray(arm["position_limits"], dtype=float) for arm in document["arms"]]
    )
    sampler = _Sampler(
        document,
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
        scenarios.append(Scenario(f"{sampler.name}-uniform-s{seed}-{k:04d}", start, goal))
    return scenarios


def box_scenarios(
    model: Any,
    count: int,
    seed: int,
    *,
    spread: float = OBSTACLE_SPREAD,
    ready: np.ndarray | None = None,
    max_tries: int | None = None,
) -> list[Scenario]:
    """``count`` scenarios with one box (obstacle ``box``) standing on the support between the
    arms (see the module docstring), start and goal drawn around the ready posture clear of it.
    Args and raises: as :func:`random_scenarios`."""
    sampler = _Sampler.around_ready(model, seed, spread, ready, max_tries, count, "box")
    frame = layout(sampler.document, sampler.ready)
    rng = sampler.rng
    scenarios = []
    while len(scenarios) < count:
        half = frame.reach * np.array(
            [*rng.uniform(*BOX_HALF_WIDTH, size=2), rng.uniform(*BOX_HALF_HEIGHT)]
        )
        center = frame.point(
            frame.reach * rng.uniform(*BOX_FORWARD),
            frame.width * rng.uniform(-BOX_LATERAL, BOX_LATERAL),
            frame.support + half[2],
        )
        yaw = _layout_yaw(frame) + rng.uniform(-math.pi / 4, math.pi / 4)
        box = [_box("box", center, half, yaw)]
        sampler.validity = sampler.validity_with(box)
        found = [sampler.configuration(attempts=CLUTTER_TRIES) for _ in range(2)]
        if found[0] is not None and found[1] is not None:
            name = f"{sampler.name}-box-s{seed}-{len(scenarios):04d}"
            scenarios.append(Scenario(name, found[0], found[1], tuple(box)))
    return scenarios


def clutter_scenarios(
    model: Any,
    count: int,
    seed: int,
    *,
    spread: float = OBSTACLE_SPREAD,
    ready: np.ndarray | None = None,
    max_tries: int | None = None,
) -> list[Scenario]:
    """``count`` scenarios among 4 to 12 boxes and spheres (obstacles ``clutter_<k>``) in the
    shared workspace (see the module docstring). Args and raises: as :func:`random_scenarios`."""
    sampler = _Sampler.around_ready(model, seed, spread, ready, max_tries, count, "clutter")
    frame = layout(sampler.document, sampler.ready)
    scenarios = []
    while len(scenarios) < count:
        shapes = _clutter(sampler.rng, frame)
        sampler.validity = sampler.validity_with(shapes)
        found = []
        for _ in range(CLUTTER_TRIES):
            q = sampler.configuration(attempts=1)
            if q is not None:
                found.append(q)
            if len(found) == 2:
                break
        if len(found) == 2:
            name = f"{sampler.name}-clutter-s{seed}-{len(scenarios):04d}"
            scenarios.append(Scenario(name, found[0], found[1], tuple(shapes)))
    return scenarios


def _clutter(rng: np.random.Generator, frame: Layout) -> list[dict[str, Any]]:
    """4 to 12 spheres and boxes in front of the arms, between the support and above the
    shoulders, half of each kind on average."""
    shapes = []
    side = frame.width / 2 + SHELF_MARGIN * frame.reach
    shoulder_level = float(frame.center @ frame.up)
    for k in range(int(rng.integers(CLUTTER_COUNT[0], CLUTTER_COUNT[1] + 1))):
        size = frame.reach * rng.uniform(*CLUTTER_SIZE, size=3)
        level = rng.uniform(frame.support + size[2], shoulder_level + 0.5 * frame.reach)
        center = frame.point(
            frame.reach * rng.uniform(*CLUTTER_FORWARD), rng.uniform(-side, side), level
        )
        if rng.uniform() < 0.5:
            shapes.append(
                {
                    "type": "sphere",
                    "name": f"clutter_{k}",
                    "center": [float(v) for v in center],
                    "radius": float(size[0]),
                }
            )
        else:
            shapes.append(
                {
                    "type": "box",
                    "name": f"clutter_{k}",
                    "center": [float(v) for v in center],
                    "half_sizes": [float(v) for v in size],
                    "rpy": [float(v) for v in rng.uniform(-math.pi, math.pi, size=3)],
                }
            )
    return shapes


def shelf(frame: Layout, front: float) -> tuple[list[dict[str, Any]], list[tuple[float, float]]]:
    """The shelf's boards (box documents ``shelf_*``) with its front ``front`` ahead of the
    shoulders, and its compartments as (lateral centre, level centre) pairs: two levels, the
    lower one centred at the ready wrists' level, each split in two by a middle wall."""
    t = SHELF_BOARD * frame.reach
    depth = SHELF_DEPTH * frame.reach
    level = SHELF_LEVEL * frame.reach
    side = frame.width / 2 + SHELF_MARGIN * frame.reach
    bottom = frame.wrist_level - level / 2 - t
    boards = [bottom + k * (level + 2 * t) for k in range(3)]
    top = boards[-1] + t
    middle_depth = front + depth / 2
    yaw = _layout_yaw(frame)
    shapes = [
        _box(f"shelf_board_{k}", frame.point(middle_depth, 0.0, z), [depth / 2, side, t], yaw)
        for k, z in enumerate(boards)
    ]
    low = min(frame.support, bottom - t)
    wall_level, wall_half = (low + top) / 2, (top - low) / 2
    for name, lateral in (("left", side - t), ("middle", 0.0), ("right", -side + t)):
        center = frame.point(middle_depth, lateral, wall_level)
        shapes.append(_box(f"shelf_wall_{name}", center, [depth / 2, t, wall_half], yaw))
    back = frame.point(front + depth - t, 0.0, wall_level)
    shapes.append(_box("shelf_back", back, [t, side, wall_half], yaw))
    compartments = [
        (sign * side / 2, (boards[k] + boards[k + 1]) / 2) for k in range(2) for sign in (1, -1)
    ]
    return shapes, compartments


def shelf_scenarios(
    model: Any,
    count: int,
    seed: int,
    *,
    spread: float = OBSTACLE_SPREAD,
    ready: np.ndarray | None = None,
    max_tries: int | None = None,
) -> list[Scenario]:
    """``count`` scenarios with a shelf (obstacles ``shelf_*``) and each hand reaching into one
    of its arm's compartments at the goal (see the module docstring). Args and raises: as
    :func:`random_scenarios`."""
    sampler = _Sampler.around_ready(model, seed, spread, ready, max_tries, count, "shelf")
    document = sampler.document
    frame = layout(document, sampler.ready)
    rng = sampler.rng
    depth = SHELF_DEPTH * frame.reach
    level = SHELF_LEVEL * frame.reach
    scenarios = []
    while len(scenarios) < count:
        front = frame.reach * rng.uniform(*SHELF_FRONT)
        shapes, compartments = shelf(frame, front)
        sampler.validity = sampler.validity_with(shapes)
        start = sampler.configuration(attempts=CLUTTER_TRIES)
        if start is None:
            continue
        for _ in range(SHELF_TRIES):
            goal = _shelf_goal(sampler, frame, front, depth, level, compartments)
            if goal is not None:
                name = f"{sampler.name}-shelf-s{seed}-{len(scenarios):04d}"
                scenarios.append(Scenario(name, start, goal, tuple(shapes)))
                break
    return scenarios


def _shelf_goal(
    sampler: _Sampler,
    frame: Layout,
    front: float,
    depth: float,
    level: float,
    compartments: list[tuple[float, float]],
) -> np.ndarray | None:
    """A valid goal with one hand or both pointing forward into a compartment on its arm's side
    (the other arm as drawn), or ``None`` (reason recorded)."""
    document, rng = sampler.document, sampler.rng
    template = sampler.draw()
    goal = template.copy()
    reaching = range(2) if rng.uniform() < SHELF_BOTH_HANDS else [int(rng.integers(2))]
    for m in reaching:
        arm = document["arms"][m]
        shoulder = checker.arm_points(arm, template[7 * m : 7 * m + 7])[0, 1]
        own_side = np.sign((shoulder - frame.center) @ frame.lateral)
        mine = [c for c in compartments if np.sign(c[0]) == own_side]
        lateral, height = mine[int(rng.integers(len(mine)))]
        hand = float(arm["dh"][6][2])
        inside = front + depth * rng.uniform(*SHELF_WRIST_DEPTH)
        tip = frame.point(
            inside + hand,
            lateral + rng.uniform(-0.15, 0.15) * frame.width / 2,
            height + rng.uniform(-0.1, 0.1) * level,
        )
        q = reach(arm, template[7 * m : 7 * m + 7], tip - hand * frame.forward, tip)
        if q is None:
            sampler.reject("shelf goal: out of the arm's reach")
            return None
        goal[7 * m : 7 * m + 7] = q
    reason = sampler.validity.rejection(goal, shared_workspace=False)
    if reason is not None:
        sampler.reject(f"shelf goal: {reason}")
        return None
    return goal


class _Sampler:
    """Bounded rejection sampling of valid configurations in a box of joint positions."""

    def __init__(
        self,
        model: Any,
        seed: int,
        box: tuple[np.ndarray, np.ndarray],
        max_tries: int | None,
        count: int,
        family: str,
        setting: str,
        *,
        shared_workspace: bool = True,
        ready: np.ndarray | None = None,
    ) -> None:
        """``box``: lower and upper bounds (14,) each, rad, of the uniform draw; ``setting``
        describes the draw in the exhaustion message."""
        if count < 0:
            raise ValueError(f"count must be >= 0, got {count}")
        self.document = model_document(model)
        self.name = self.document["name"]
        self.validity = Validity(self.document)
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
        self.ready = ready

    @classmethod
    def around_ready(
        cls,
        model: Any,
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
        document = model_document(model)
        ready = ready_posture(document) if ready is None else np.asarray(ready, dtype=float)
        if ready.shape != (JOINT_COUNT,):
            raise ValueError(f"ready must have {JOINT_COUNT} joint positions (rad)")
        limits = np.vstack(
            [np.asarray(a["position_limits"], dtype=float) for a in document["arms"]]
        )
        low = np.maximum(ready - spread, limits[:, 0])
        high = np.minimum(ready + spread, limits[:, 1])
        if np.any(low > high):
            j = int(np.flatnonzero(low > high)[0])
            raise ScenarioError(
                f"ready posture: joint {document['joint_names'][j]} = {ready[j]:.6g} rad is "
                f"more than the spread {spread:g} rad outside its limits {limits[j].tolist()}"
            )
        return cls(
            document,
            seed,
            (low, high),
            max_tries,
            count,
            family,
            f"spread {spread:g} rad",
            ready=ready,
        )

    def validity_with(self, obstacles: Sequence[Mapping[str, Any]]) -> Validity:
        """The model's validity with ``obstacles``."""
        return Validity(self.document, obstacles)

    def draw(self) -> np.ndarray:
        """One uniform draw (14,) rad in the sampler's box (counted against the budget)."""
        if self.tries >= self.budget:
            raise self._exhausted()
        self.tries += 1
        return self.rng.uniform(self.low, self.high)

    def reject(self, reason: str) -> None:
        self.reasons[reason] += 1

    def configuration(self, attempts: int | None = None) -> np.ndarray:
        """A valid configuration (14,), rad: the first valid one of batches of
        :data:`DRAW_BATCH` draws (the rest of its batch is discarded, counted as tried; one at a
        time for version-1 documents, as before); with ``attempts``, ``None`` after that many
        draws."""
        tried = 0
        batch = 1 if self.validity.legacy is not None else DRAW_BATCH
        while attempts is None or tried < attempts:
            size = batch if attempts is None else min(batch, attempts - tried)
            tried += size
            q = np.stack([self.draw() for _ in range(size)])
            reasons = self.validity.rejections(q, shared_workspace=self.shared_workspace)
            for candidate, reason in zip(q, reasons, strict=True):
                if reason is None:
                    return candidate
                self.reject(reason)
        return None  # type: ignore[return-value]

    def crossing_goal(self, start: np.ndarray, contact: float) -> np.ndarray | None:
        """A valid goal (14,) whose wrists cross the start's, or ``None`` (reason recorded)."""
        document = self.document
        template = self.draw()
        s = _arm_points(document, start)[:, 3]
        t = _arm_points(document, template)
        separation = float(np.linalg.norm(s[1] - s[0]))
        meeting = (s[0] + s[1]) / 2 + _in_ball(self.rng, MEETING_SCATTER * separation)
        gap = _in_ball(self.rng, CROSSING_GAP_SHARE * contact / 2)
        u = self.rng.uniform(*CROSSING_INSTANT)
        targets = (meeting + gap, meeting - gap)
        goal = np.empty(JOINT_COUNT)
        for i, arm in enumerate(document["arms"]):
            own = slice(7 * i, 7 * i + 7)
            wrist = s[i] + (targets[i] - s[i]) / u
            direction = t[i, 4] - t[i, 3]
            q = reach(arm, template[own], wrist, wrist + direction)
            if q is None:
                self.reject("crossing goal: wrist out of the arm's reach")
                return None
            goal[own] = q
        reason = self.validity.rejection(goal)
        if reason is not None:
            self.reject(f"crossing goal: {reason}")
            return None
        return goal

    def _exhausted(self) -> ScenarioError:
        reasons = ", ".join(f"{why} ({n})" for why, n in self.reasons.most_common())
        return ScenarioError(
            f"{self.family}_scenarios: model {self.name!r}, seed {self.seed}: "
            f"{self.budget} draws exhausted before {self.count} scenarios ({self.setting}); "
            f"rejected: {reasons or 'none'}"
        )


def _in_ball(rng: np.random.Generator, radius: float) -> np.ndarray:
    """A point (3,) drawn uniformly in the ball of ``radius`` about the origin."""
    direction = rng.normal(size=3)
    length = float(np.linalg.norm(direction))
    direction = direction / length if length > 0 else np.array([1.0, 0.0, 0.0])
    return direction * radius * float(rng.uniform()) ** (1 / 3)


def pose_scenarios(model: Any, count: int, seed: int) -> list[Scenario]:
    """``count`` scenarios of the ``pose`` family (:mod:`._pose_goals`): the ``random`` family's
    with the goal also given as the tool-frame poses of the drawn goal configuration."""
    from ._pose_goals import pose_scenarios as draw

    return draw(model, count, seed)


FAMILIES = {
    "random": random_scenarios,
    "crossing": crossing_scenarios,
    "uniform": uniform_scenarios,
    "box": box_scenarios,
    "clutter": clutter_scenarios,
    "shelf": shelf_scenarios,
    "pose": pose_scenarios,
}
"""Every family's generator, by name."""

__all__ = [
    "FAMILIES",
    "READY_POSTURES",
    "Layout",
    "Scenario",
    "ScenarioError",
    "Validity",
    "box_scenarios",
    "clutter_scenarios",
    "crossing_scenarios",
    "layout",
    "pose_scenarios",
    "random_scenarios",
    "ready_posture",
    "rejection",
    "shelf_scenarios",
    "suite_document",
    "suite_from_document",
    "uniform_scenarios",
    "wrist_closest_approach",
]
