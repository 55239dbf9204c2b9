"""Closed-form inverse kinematics of an S-R-S arm.

An S-R-S arm (see :mod:`twinarm.planner._model`) points three unit vectors with three pairs of
joints: joints 1-2 point the upper arm (frame-2 z axis), joints 3-4 the forearm (frame-4 z
axis), joints 5-6 the hand (frame-6 z axis); joint 7 rolls the hand about its own axis. Each
pair ``Rz(theta_a) Rx(alpha_a) Rz(theta_b) Rx(alpha_b) e_z = v`` with ``|alpha| = pi/2`` has the
closed form ``theta_b = b atan2(|v_xy|, -sa sb v_z)``, ``theta_a = atan2(b sb v_y, b sb v_x)``
(``sa = sin(alpha_a)``, ``sb = sin(alpha_b)``) and two branches ``b = sign(sin(theta_b))``, which
give the same geometry. So a configuration is fixed by (shoulder point, elbow point, wrist
point, hand direction, joint 7) and three branch signs; where ``sin(theta_b) = 0`` (upper arm on
the first joint axis, stretched elbow, straight hand) ``theta_a`` is free and a fallback value
is used.

The elbow can also be given by the arm angle: the angle of the elbow about the shoulder-wrist
axis measured from the half-plane that contains the first joint axis (Shimizu et al. 2008 use
the plane of joint 3 at zero; the base axis is chosen here because it does not depend on the
joint offsets). It is right-handed about the shoulder-to-wrist direction.
"""

from __future__ import annotations

import numpy as np

from ._errors import UNREACHABLE, PlanningError
from ._geometry import ZERO_LENGTH, norm, perpendicular_part, rotate, signed_angle, unit
from ._kinematics import frames
from ._model import ArmModel
from .kernels import compiled, writable

SINGULAR_SINE = 1e-9
"""|sin(theta_b)| below which a joint pair is singular and theta_a takes its fallback value."""
REACH_TOLERANCE = 1e-9
"""Relative slack (of the arm's length) on the reach checks of :func:`elbow_circle`."""

Branches = tuple[int, int, int]


def _turned(
    R: np.ndarray, theta_a: np.ndarray, alpha_a: float, theta_b: np.ndarray, alpha_b: float
) -> np.ndarray:
    """Shape (N, 3, 3): ``R Rz(theta_a) Rx(alpha_a) Rz(theta_b) Rx(alpha_b)`` for R (N, 3, 3)
    and theta_a, theta_b (N,) rad (:func:`~.kernels._rotations.pair_turns`; the sines and
    cosines by numpy)."""
    out = np.empty((theta_a.shape[0], 3, 3))
    compiled("rotations").pair_turns(
        writable(R),
        np.cos(theta_a),
        np.sin(theta_a),
        float(np.cos(alpha_a)),
        float(np.sin(alpha_a)),
        np.cos(theta_b),
        np.sin(theta_b),
        float(np.cos(alpha_b)),
        float(np.sin(alpha_b)),
        out,
    )
    return out


def _point_pair(
    v: np.ndarray, alpha_a: float, alpha_b: float, branch: int, theta_a_fallback: float
) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles (theta_a, theta_b), each shape (N,), that point the pair's z axis along v.

    Args:
        v: shape (N, 3) unit vectors in the frame before joint a.
        branch: +1 or -1, the sign of sin(theta_b).
        theta_a_fallback: theta_a (rad) where the pair is singular.
    """
    sa, sb = np.sign(np.sin(alpha_a)), np.sign(np.sin(alpha_b))
    across = np.hypot(v[:, 0], v[:, 1])
    theta_b = branch * np.arctan2(across, -sa * sb * v[:, 2])
    theta_a = np.arctan2(branch * sb * v[:, 1], branch * sb * v[:, 0])
    singular = across < SINGULAR_SINE
    return np.where(singular, theta_a_fallback, theta_a), theta_b


def branches_of(arm: ArmModel, q: np.ndarray) -> Branches:
    """The three branch signs (shoulder, elbow, wrist) of one configuration, shape (7,) rad."""
    theta = q + arm.dh[:, 3]
    shoulder, elbow, wrist = (1 if np.sin(theta[i]) >= 0.0 else -1 for i in (1, 3, 5))
    return shoulder, elbow, wrist


def solve(
    arm: ArmModel,
    elbow: np.ndarray,
    wrist: np.ndarray,
    hand_direction: np.ndarray,
    joint7: np.ndarray,
    branches: Branches,
    fallback: np.ndarray,
) -> np.ndarray:
    """Joint values from elbow and wrist points, hand direction and joint 7.

    Args:
        elbow, wrist: shape (N, 3), world frame, model units; ``|elbow - shoulder|`` must be the
            upper-arm length and ``|wrist - elbow|`` the forearm length.
        hand_direction: shape (N, 3), unit, world frame: wrist towards hand end.
        joint7: shape (N,), rad.
        branches: the branch signs of the three joint pairs.
        fallback: shape (7,), rad: joint values used for theta_a where a pair is singular.

    Returns:
        shape (N, 7), rad. Angles of the first joint of each pair are in (-pi, pi] before the
        offset is removed; call :func:`unwrap_towards` for continuity along a path.
    """
    R_base = arm.base_rotation
    shoulder = arm.shoulder
    upper = unit((elbow - shoulder) @ R_base)
    fore = unit((wrist - elbow) @ R_base)
    hand = unit(hand_direction @ R_base)
    alpha, offset = arm.dh[:, 1], arm.dh[:, 3]
    theta_fallback = fallback + offset
    n = elbow.shape[0]
    theta = np.empty((n, 7))
    R = np.broadcast_to(np.eye(3), (n, 3, 3))
    for pair, target in enumerate((upper, fore, hand)):
        a, b = 2 * pair, 2 * pair + 1
        local = np.einsum("nji,nj->ni", R, target)
        theta[:, a], theta[:, b] = _point_pair(
            local, alpha[a], alpha[b], branches[pair], theta_fallback[a]
        )
        R = _turned(R, theta[:, a], alpha[a], theta[:, b], alpha[b])
    theta[:, 6] = joint7 + offset[6]
    return theta - offset


def unwrap_towards(q: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Make a path of joint values continuous, starting within pi of ``reference``.

    Args:
        q: shape (N, 7) rad, samples in path order.
        reference: shape (7,) rad.
    """
    path = np.unwrap(np.vstack([reference, q]), axis=0)
    return path[1:]


def elbow_circle(arm: ArmModel, wrist: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The circle of possible elbows for a wrist point (paper eq. 13-15 and 19).

    Args:
        wrist: shape (N, 3), world frame.

    Returns:
        centre (N, 3), radius (N,) and unit axis (N, 3) from shoulder to wrist.

    Raises:
        PlanningError: ``UNREACHABLE`` if a wrist is beyond reach or inside the inner sphere.
    """
    s, f = arm.upper_arm, arm.forearm
    axis_vector = wrist - arm.shoulder
    d = norm(axis_vector)
    slack = REACH_TOLERANCE * (s + f)
    bad = np.flatnonzero((d > s + f + slack) | (d < abs(s - f) - slack) | (d < ZERO_LENGTH))
    if bad.size:
        i = int(bad[0])
        raise PlanningError(
            UNREACHABLE,
            f"arm {arm.name!r}: wrist point {np.round(wrist[i], 6).tolist()} is {d[i]:.6g} from "
            f"the shoulder, outside the reachable shell [{abs(s - f):.6g}, {s + f:.6g}]",
            {"arm": arm.name, "wrist": wrist[i].tolist(), "distance": float(d[i])},
        )
    axis = axis_vector / d[:, None]
    along = (d**2 + s**2 - f**2) / (2.0 * d)
    along = np.clip(along, -s, s)
    centre = arm.shoulder + axis * along[:, None]
    radius = np.sqrt(np.maximum(s**2 - along**2, 0.0))
    return centre, radius, axis


def reference_direction(arm: ArmModel, axis: np.ndarray) -> np.ndarray:
    """Unit direction, perpendicular to ``axis`` (N, 3), from which the arm angle is measured."""
    R = arm.base_rotation
    up = perpendicular_part(np.broadcast_to(R[:, 2], axis.shape), axis)
    side = perpendicular_part(np.broadcast_to(R[:, 0], axis.shape), axis)
    return unit(up, fallback=unit(side))


def arm_angle(arm: ArmModel, q: np.ndarray) -> np.ndarray:
    """Arm angle (rad) of configurations q, shape (N, 7) -> (N,)."""
    p = frames(arm, q)[:, (2, 4, 6)][..., :3, 3]
    axis = unit(p[:, 2] - p[:, 0])
    elbow_direction = unit(perpendicular_part(p[:, 1] - p[:, 0], axis))
    return signed_angle(reference_direction(arm, axis), elbow_direction, axis)


def elbow_at_arm_angle(arm: ArmModel, wrist: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Elbow points (N, 3) for wrist points (N, 3) and arm angles (N,) rad."""
    centre, radius, axis = elbow_circle(arm, wrist)
    direction = rotate(reference_direction(arm, axis), axis, psi)
    return centre + radius[:, None] * direction


def solve_arm_angle(
    arm: ArmModel,
    wrist: np.ndarray,
    psi: np.ndarray,
    hand_direction: np.ndarray,
    joint7: np.ndarray,
    branches: Branches,
    fallback: np.ndarray,
) -> np.ndarray:
    """Joint values (N, 7) from wrist points, arm angles, hand directions and joint 7."""
    elbow = elbow_at_arm_angle(arm, wrist, psi)
    return solve(arm, elbow, wrist, hand_direction, joint7, branches, fallback)


__all__ = [
    "REACH_TOLERANCE",
    "SINGULAR_SINE",
    "Branches",
    "arm_angle",
    "branches_of",
    "elbow_at_arm_angle",
    "elbow_circle",
    "reference_direction",
    "solve",
    "solve_arm_angle",
    "unwrap_towards",
]
