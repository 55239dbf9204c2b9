"""Embedded robot models.

``paper``
    The geometry of Table I of the paper (shoulders at (0, 0, 0) and (100, 0, 0), upper arm
    s = 80, forearm f = 75, hand h = 20, r_t = 2 r = 10). The paper states no length unit, so
    ``units`` is ``"paper"``. Its first joint axes point outward along the shoulder line (as a
    human shoulder's abduction axis would); the joint limits are human-like round figures chosen
    here (the paper gives none), and the wrist's second joint allows +-100 deg because the
    paper's hand strategy needs +-90 deg. Both arms keep the paper's hand-forearm angle of at
    least 90 deg (``min_hand_forearm_angle`` pi/2), the rule of a human wrist.
``dual-iiwa14`` (also ``default``)
    Two KUKA LBR iiwa 14 R820 side by side on a table, 0.70 m apart, both facing +x, so that
    their workspaces overlap in front of them. Figures from KUKA's LBR iiwa specification
    (axis ranges and speeds of the 14 R820) and the DH lengths of Faria et al. 2018 (d_bs 0.36,
    d_se 0.42, d_ew 0.40, d_wf 0.126 m). KUKA publishes no joint accelerations: the values here
    are an assumption (twice the speed limit per second). The links are capsules whose radii
    reach as far from each axis as the iiwa 14's collision meshes do: column (frame 0 -> 1)
    0.150 m, upper arm (1 -> 3) 0.132 m, forearm (3 -> 5) 0.114 m, hand (5 -> 7) 0.092 m. The
    least surface gap (``safety_distance``) is 0.02 m. The surroundings are the table top, the
    half-space below z = 0 on which both bases stand (their columns touch it by design:
    ``allowed_contacts``). No tool by default (:func:`example_gripper` is one). No hand-forearm
    limit beyond joint 6's +-120 deg (the paper's 90 deg rule is a human wrist's).

``paper`` geometry of the collision world: each arm's upper arm (frame 1 -> 3), forearm
(3 -> 5) and hand (5 -> 7) are capsules of the paper's r = 5 (r_t = 2 r = 10 between two wrist
axes is two radii, so the least surface gap is 0). The paper draws no body; a humanoid's torso
and head between the shoulders are an ASSUMPTION here, in human proportions scaled by the
paper's upper arm (s = 80 for about 30 cm, so a unit is about 0.375 cm, and the 100 between
the shoulders is about 37.5 cm): a torso box 70 wide (x from 15 to 85, clear of the shoulder
joints), 30 deep (y from -25 to 5: the chest behind the shoulder line, clear of Table II's
goal upper arms, which pass in front of it) and 120 high below a 10 gap under the shoulder
line (z from -130 to -10), a neck capsule of radius 8 from the torso up to the head, and a
head of radius 25 centred 45 above the middle of the shoulder line, all 10 behind it
(y = -10). Table I's start and Table II's goal keep clear of all three.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from ._errors import invalid_model
from ._model import RobotModel

HALF_PI = math.pi / 2


def _deg(values: Sequence[float]) -> list[float]:
    return [math.radians(v) for v in values]


def _srs_dh(d_bs: float, d_se: float, d_ew: float, d_wf: float) -> list[list[float]]:
    """Standard DH rows [a, alpha, d, theta_offset] of the iiwa-like S-R-S chain."""
    alphas = [-HALF_PI, HALF_PI, HALF_PI, -HALF_PI, -HALF_PI, HALF_PI, 0.0]
    lengths = [d_bs, 0.0, d_se, 0.0, d_ew, 0.0, d_wf]
    return [[0.0, alpha, d, 0.0] for alpha, d in zip(alphas, lengths, strict=True)]


def _arm(
    name: str,
    xyz: list[float],
    rpy: list[float],
    dh: list[list[float]],
    limits_deg: Sequence[float],
    velocity: list[float],
    acceleration: list[float],
    links: list[dict[str, Any]],
    min_hand_forearm_angle: float | None = None,
) -> dict[str, Any]:
    # Copies: both arms of a document are built from the same lists, and must not share them.
    arm: dict[str, Any] = {
        "name": name,
        "base": {"xyz": list(xyz), "rpy": list(rpy)},
        "dh": [list(row) for row in dh],
        "position_limits": [[-v, v] for v in _deg(limits_deg)],
        "velocity_limits": list(velocity),
        "acceleration_limits": list(acceleration),
        "links": [
            {**link, "start": dict(link["start"]), "end": dict(link["end"])} for link in links
        ],
    }
    if min_hand_forearm_angle is not None:
        arm["min_hand_forearm_angle"] = min_hand_forearm_angle
    return arm


def _links(spans: list[tuple[str, int, int, float]]) -> list[dict[str, Any]]:
    """Link capsules between frame origins: (name, start frame, end frame, radius) each."""
    return [
        {
            "name": name,
            "start": {"frame": start, "xyz": [0.0, 0.0, 0.0]},
            "end": {"frame": end, "xyz": [0.0, 0.0, 0.0]},
            "radius": radius,
        }
        for name, start, end, radius in spans
    ]


IIWA14_LINKS = (
    ("column", 0, 1, 0.150),
    ("upper_arm", 1, 3, 0.132),
    ("forearm", 3, 5, 0.114),
    ("hand", 5, 7, 0.092),
)
"""The iiwa 14's link capsules: name, start frame, end frame, radius (m)."""
IIWA14_GAP = 0.02
"""The dual-iiwa14 model's least surface gap, m."""
PAPER_RADIUS = 5.0
"""The paper's link radius r (r_t = 2 r)."""
PAPER_LINKS = (
    ("upper_arm", 1, 3, PAPER_RADIUS),
    ("forearm", 3, 5, PAPER_RADIUS),
    ("hand", 5, 7, PAPER_RADIUS),
)
"""The paper's arms' capsules (the shoulder is the base: there is no column)."""


def paper_body() -> list[dict[str, Any]]:
    """The humanoid torso, neck and head assumed between the paper's shoulders (module
    docstring)."""
    return [
        {
            "type": "box",
            "name": "torso",
            "center": [50.0, -10.0, -70.0],
            "half_sizes": [35.0, 15.0, 60.0],
        },
        {
            "type": "capsule",
            "name": "neck",
            "a": [50.0, -10.0, -10.0],
            "b": [50.0, -10.0, 20.0],
            "radius": 8.0,
        },
        {"type": "sphere", "name": "head", "center": [50.0, -10.0, 45.0], "radius": 25.0},
    ]


def example_gripper() -> list[dict[str, Any]]:
    """A parallel gripper as tool shapes in the flange frame (m): a palm box and two fingers."""
    return [
        {
            "type": "box",
            "name": "palm",
            "center": [0.0, 0.0, 0.05],
            "half_sizes": [0.04, 0.09, 0.05],
        },
        {
            "type": "capsule",
            "name": "finger_a",
            "a": [0.0, 0.05, 0.10],
            "b": [0.0, 0.05, 0.16],
            "radius": 0.015,
        },
        {
            "type": "capsule",
            "name": "finger_b",
            "a": [0.0, -0.05, 0.10],
            "b": [0.0, -0.05, 0.16],
            "radius": 0.015,
        },
    ]


def _joint_names(arms: tuple[str, str]) -> list[str]:
    return [f"{arm}_joint_{i}" for arm in arms for i in range(1, 8)]


def paper_document() -> dict[str, Any]:
    """The paper's Table I geometry as a model document."""
    dh = _srs_dh(0.0, 80.0, 75.0, 20.0)
    limits = [175, 150, 175, 150, 175, 100, 175]
    velocity = [2.0] * 7
    acceleration = [4.0] * 7
    return {
        "name": "paper",
        "units": "paper",
        "safety_distance": 0.0,
        "joint_names": _joint_names(("first", "second")),
        "arms": [
            _arm(
                "first",
                [0.0, 0.0, 0.0],
                [0.0, -HALF_PI, 0.0],
                dh,
                limits,
                velocity,
                acceleration,
                _links(list(PAPER_LINKS)),
                HALF_PI,
            ),
            _arm(
                "second",
                [100.0, 0.0, 0.0],
                [0.0, HALF_PI, 0.0],
                dh,
                limits,
                velocity,
                acceleration,
                _links(list(PAPER_LINKS)),
                HALF_PI,
            ),
        ],
        "world": paper_body(),
    }


def dual_iiwa14_document() -> dict[str, Any]:
    """Two KUKA LBR iiwa 14 R820 on a table as a model document."""
    dh = _srs_dh(0.36, 0.42, 0.40, 0.126)
    limits = [170, 120, 170, 120, 170, 120, 175]
    velocity = _deg([85, 85, 100, 75, 130, 135, 135])
    acceleration = _deg([170, 170, 200, 150, 260, 270, 270])
    return {
        "name": "dual-iiwa14",
        "units": "m",
        "safety_distance": IIWA14_GAP,
        "joint_names": _joint_names(("left", "right")),
        "arms": [
            _arm(
                name,
                xyz,
                [0.0, 0.0, 0.0],
                dh,
                limits,
                velocity,
                acceleration,
                _links(list(IIWA14_LINKS)),
            )
            for name, xyz in (("left", [0.0, 0.35, 0.0]), ("right", [0.0, -0.35, 0.0]))
        ],
        "world": [
            {"type": "plane", "name": "table", "point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0]}
        ],
        "allowed_contacts": [["left.column", "world.table"], ["right.column", "world.table"]],
    }


_DOCUMENTS = {"paper": paper_document, "dual-iiwa14": dual_iiwa14_document}
DEFAULT_PRESET = "dual-iiwa14"
PRESETS = ("default", *_DOCUMENTS)


def preset(name: str = "default") -> RobotModel:
    """The embedded model called ``name`` (one of :data:`PRESETS`)."""
    key = DEFAULT_PRESET if name == "default" else name
    if key not in _DOCUMENTS:
        raise invalid_model(
            f"unknown model preset {name!r}; choose one of {list(PRESETS)}", path="preset"
        )
    return RobotModel.from_document(_DOCUMENTS[key]())


__all__ = [
    "DEFAULT_PRESET",
    "HALF_PI",
    "IIWA14_GAP",
    "IIWA14_LINKS",
    "PAPER_LINKS",
    "PAPER_RADIUS",
    "PRESETS",
    "dual_iiwa14_document",
    "example_gripper",
    "paper_body",
    "paper_document",
    "preset",
]
