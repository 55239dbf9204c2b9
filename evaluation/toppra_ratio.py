"""TOPP-RA's time-optimal duration along twinarm's own path (the reference for the time law).

The approach of ``bench/time_law_vs_toppra.py``: twinarm stops at every intermediate point, so
the sampled path is split at the samples nearest those instants and each rest-to-rest piece is
parameterised separately; the TOPP-RA duration is the sum of the pieces'. Per piece: waypoints =
every :data:`WAYPOINT_STRIDE`-th sample plus the last, path parameter = cumulative joint-space
chord (rad), ``toppra.SplineInterpolator`` through them, joint velocity and acceleration
constraints (the model's limits), ``TOPPRA`` on :data:`GRIDPOINTS` uniform grid points,
``ParametrizeConstAccel``, rest to rest. TOPP-RA enforces the limits at its grid points only, so
its figure is a lower bound of the time-optimal duration, slightly optimistic. On a few paths
TOPP-RA fails numerically at one grid and crawls (the 3000-scenario run's random-s0-1497:
7897 s on 200 grid points, 8.5 s on 400, against twinarm's 10.1 s), so each piece takes the
shorter duration of :data:`GRIDS`.

toppra (the ``bench``/``eval`` extras) is imported when first needed; without it
:class:`ToppraUnavailableError` says so.
"""

from __future__ import annotations

import itertools
import logging
import warnings
from typing import Any

import numpy as np

from ._extras import EVAL, install_hint

WAYPOINT_STRIDE = 5
"""Every this-many-th sample of a piece is a TOPP-RA waypoint (plus the piece's last)."""
GRIDPOINTS = 200
"""TOPP-RA grid points per piece (:func:`parameterise`'s default)."""
GRIDS = (GRIDPOINTS, 2 * GRIDPOINTS)
"""Grid sizes :func:`duration_along` runs per piece, keeping the shorter duration."""
MIN_CHORD = 1e-9
"""rad: least joint-space step between waypoints; closer ones are merged."""


class ToppraUnavailableError(RuntimeError):
    """toppra is not installed."""


class ToppraError(RuntimeError):
    """TOPP-RA returned no parameterisation."""


def load() -> Any:
    """The toppra module (with its algorithm and constraint submodules), quietened."""
    try:
        import toppra
        import toppra.algorithm
        import toppra.constraint
    except ImportError as error:
        raise ToppraUnavailableError(
            f"toppra is not installed ({install_hint(EVAL)}): TOPP-RA ratios skipped"
        ) from error
    logging.getLogger("toppra").setLevel(logging.ERROR)
    warnings.filterwarnings("ignore", module="toppra")
    return toppra


def split(
    time_from_start: np.ndarray, positions: np.ndarray, corners: list[float]
) -> list[np.ndarray]:
    """Rest-to-rest pieces (M, 14) of sampled positions (N, 14), split at the samples nearest
    the ``corners`` times (s)."""
    bounds = [0, *(int(np.abs(time_from_start - c).argmin()) for c in sorted(corners))]
    bounds.append(len(time_from_start) - 1)
    return [positions[a : b + 1] for a, b in itertools.pairwise(bounds) if b > a]


def waypoints(piece: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Path parameter (K,), rad, and waypoints (K, 14) of a piece; ``None`` if it stands still."""
    index = np.unique(np.r_[np.arange(0, len(piece), WAYPOINT_STRIDE), len(piece) - 1])
    kept = [piece[index[0]]]
    for q in piece[index[1:]]:
        if np.linalg.norm(q - kept[-1]) > MIN_CHORD:
            kept.append(q)
        elif len(kept) > 1:
            kept[-1] = q
    if len(kept) < 2:
        return None
    points = np.array(kept)
    return np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))], points


def parameterise(
    s: np.ndarray,
    q: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    gridpoints: int = GRIDPOINTS,
) -> Any:
    """TOPP-RA's rest-to-rest trajectory through waypoints ``q`` (K, 14) at path parameters
    ``s`` (K,) under symmetric limits (14,) rad/s and rad/s^2; raises :class:`ToppraError`."""
    toppra = load()
    path = toppra.SplineInterpolator(s, q)
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.stack([-velocity, velocity], axis=1)),
        toppra.constraint.JointAccelerationConstraint(
            np.stack([-acceleration, acceleration], axis=1)
        ),
    ]
    instance = toppra.algorithm.TOPPRA(
        constraints,
        path,
        gridpoints=np.linspace(0.0, s[-1], gridpoints),
        parametrizer="ParametrizeConstAccel",
    )
    trajectory = instance.compute_trajectory(0.0, 0.0)
    if trajectory is None:
        raise ToppraError("TOPP-RA found no parameterisation")
    return trajectory


def duration_along(
    time_from_start: np.ndarray,
    positions: np.ndarray,
    corners: list[float],
    velocity: np.ndarray,
    acceleration: np.ndarray,
) -> float:
    """TOPP-RA's total duration (s) along a sampled path (N,) s / (N, 14) rad that stops at the
    ``corners`` (s): per piece the shorter of the :data:`GRIDS` parameterisations."""
    total = 0.0
    for piece in split(time_from_start, positions, corners):
        path = waypoints(piece)
        if path is not None:
            total += min(
                float(parameterise(*path, velocity, acceleration, grid).duration) for grid in GRIDS
            )
    return total


__all__ = [
    "GRIDPOINTS",
    "GRIDS",
    "MIN_CHORD",
    "WAYPOINT_STRIDE",
    "ToppraError",
    "ToppraUnavailableError",
    "duration_along",
    "load",
    "parameterise",
    "split",
    "waypoints",
]
