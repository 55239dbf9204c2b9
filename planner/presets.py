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
    are an assumption (twice the speed limit per second). Link radius 0.06 m approximates the
    iiwa's link housings; safety distance 0.14 m = two radii + 0.02 m margin. No hand-forearm
    limit beyond joint 6's +-120 deg (the paper's 90 deg rule is a human wrist's).
"""

from __future__ import annotations

import math
from typing import Any

from .errors import invalid_model
from .model import RobotModel

HALF_PI = math.pi / 2


def _deg(values: list[float]) -> list[float]:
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
    limits_deg: list[float],
    velocity: list[float],
    acceleration: list[float],
    radius: float,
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
        "link_radius": radius,
    }
    if min_hand_forearm_angle is not None:
        arm["min_hand_forearm_angle"] = min_hand_forearm_angle
    return arm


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
        "safety_distance": 10.0,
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
                5.0,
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
                5.0,
                HALF_PI,
            ),
        ],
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
        "safety_distance": 0.14,
        "joint_names": _joint_names(("left", "right")),
        "arms": [
            _arm(
                "left", [0.0, 0.35, 0.0], [0.0, 0.0, 0.0], dh, limits, velocity, acceleration, 0.06
            ),
            _arm(
                "right",
                [0.0, -0.35, 0.0],
                [0.0, 0.0, 0.0],
                dh,
                limits,
                velocity,
                acceleration,
                0.06,
            ),
        ],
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
