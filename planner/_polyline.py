"""A joint-space polyline with C2 blends at its corners: the path of the coordinated and the
fallback candidates.

The polyline through waypoints ``W_0 ... W_{K-1}`` (both arms, 14 joints) is parameterised by
its length in the time metric (each joint's displacement divided by its velocity limit, so that
length is about time at full speed), ``sigma = t * total`` for the conditional time t in [0, 1].
Piece k runs ``q = W_k + (sigma - sigma_k) D_k`` with ``D_k`` the piece's direction per unit
length. Around an interior corner c, within ``r_c`` of it, the two pieces' lines are mixed:

    q = W_c + (sigma - sigma_c) ((1 - m) D_{c-1} + m D_c),
    m = smoothstep((sigma - sigma_c + r_c) / (2 r_c)),

which meets each line with equal value, slope and curvature (the quintic smoothstep is C2) and
passes through the corner itself (m = 1/2 there). ``r_c`` is :data:`BLEND_SHARE` of the shorter
of the two pieces, so blends never overlap. A corner blended this way needs no stop; the whole
path is one rest-to-rest segment. With ``blend_share = 0`` the corners are kept sharp and the
motion stops at each (every waypoint is a breakpoint of the time law).

The blend leaves the polyline by at most ``r_c |D_c - D_{c-1}| / 8`` (joint space, rad-weighted);
the plan's verification is the judge of whether that keeps the arms apart.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ._geometry import smoothstep

BLEND_SHARE = 0.4
"""Half-length of a corner's blend, as a share of the shorter adjacent piece (dimensionless;
below 1/2, so two blends never overlap)."""
RESOLUTION_PER_CORNER = 1
"""Extra multiples of the time law's knots and grid intervals per blended corner."""
MOTIONLESS = 1e-12
"""Length (s, in the time metric) below which a piece counts as standing still."""


@dataclass(frozen=True, eq=False)
class Polyline:
    """A joint-space polyline, blended (C2) or with sharp corners.

    Attributes:
        waypoints: shape (K, 14), rad; K >= 2, consecutive waypoints distinct.
        velocity_limits: shape (14,), rad/s: the time metric's scale of each joint.
        blend_share: half-length of each blend as a share of the shorter adjacent piece; 0 keeps
            sharp corners, at which the motion stops.
    """

    waypoints: np.ndarray
    velocity_limits: np.ndarray
    blend_share: float = BLEND_SHARE

    @classmethod
    def through(
        cls, waypoints: np.ndarray, velocity_limits: np.ndarray, blend_share: float = BLEND_SHARE
    ) -> Polyline:
        """The polyline through ``waypoints`` (K, 14) rad, repeated waypoints dropped."""
        points = np.asarray(waypoints, dtype=float)
        scale = np.asarray(velocity_limits, dtype=float)
        steps = np.abs(np.diff(points, axis=0)) / scale
        keep = np.concatenate([[True], steps.max(axis=1) > MOTIONLESS])
        keep[-1] = True
        points = points[keep]
        if len(points) > 2 and np.abs(points[-1] - points[-2]).max() <= 0.0:
            points = np.delete(points, -2, axis=0)
        return cls(points, scale, blend_share)

    @cached_property
    def _lengths(self) -> np.ndarray:
        """Shape (K - 1,): length of each piece in the time metric, s."""
        steps = np.diff(self.waypoints, axis=0) / self.velocity_limits
        return np.sqrt(np.einsum("kj,kj->k", steps, steps))

    @cached_property
    def _cumulative(self) -> np.ndarray:
        """Shape (K,): length from the first waypoint to each waypoint, s."""
        return np.concatenate([[0.0], np.cumsum(self._lengths)])

    @cached_property
    def _directions(self) -> np.ndarray:
        """Shape (K - 1, 14): joint change per unit length of each piece, rad/s."""
        lengths = np.where(self._lengths > 0.0, self._lengths, 1.0)
        return np.diff(self.waypoints, axis=0) / lengths[:, None]

    @cached_property
    def _radii(self) -> np.ndarray:
        """Shape (K - 2,): blend half-length of each interior corner, s."""
        lengths = self._lengths
        return self.blend_share * np.minimum(lengths[:-1], lengths[1:])

    @property
    def corners(self) -> int:
        """Number of interior corners."""
        return len(self.waypoints) - 2

    @property
    def length(self) -> float:
        """Total length in the time metric, s."""
        return float(self._cumulative[-1])

    @property
    def breakpoints(self) -> np.ndarray:
        """Conditional times (B,) where the motion is at rest: the ends, and with sharp
        corners every waypoint."""
        if self.blend_share > 0.0 or self.length == 0.0:
            return np.array([0.0, 1.0])
        t = self._cumulative / self.length
        t[-1] = 1.0
        return t

    @property
    def resolution(self) -> int:
        """The time law's resolution for this path (see :func:`~._time_law.parameterise`)."""
        if self.blend_share <= 0.0:
            return 1
        return 1 + RESOLUTION_PER_CORNER * self.corners

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """Joint values (N, 14), rad, at conditional times t (N,) in [0, 1]."""
        sigma = np.clip(np.asarray(t, dtype=float), 0.0, 1.0) * self.length
        cumulative = self._cumulative
        piece = np.clip(
            np.searchsorted(cumulative, sigma, side="right") - 1, 0, len(cumulative) - 2
        )
        q = self.waypoints[piece] + (sigma - cumulative[piece])[:, None] * self._directions[piece]
        if self.corners == 0 or self.blend_share <= 0.0:
            return q
        corner = np.clip(
            np.abs(sigma[:, None] - cumulative[None, 1:-1]).argmin(axis=1), 0, self.corners - 1
        )
        centre = cumulative[corner + 1]
        radius = self._radii[corner]
        offset = sigma - centre
        inside = np.abs(offset) < radius
        if not inside.any():
            return q
        mix = smoothstep((offset + radius) / np.where(radius > 0.0, 2.0 * radius, 1.0))
        incoming, outgoing = self._directions[corner], self._directions[corner + 1]
        blended = self.waypoints[corner + 1] + offset[:, None] * (
            (1.0 - mix)[:, None] * incoming + mix[:, None] * outgoing
        )
        return np.where(inside[:, None], blended, q)


__all__ = [
    "BLEND_SHARE",
    "MOTIONLESS",
    "RESOLUTION_PER_CORNER",
    "Polyline",
]
