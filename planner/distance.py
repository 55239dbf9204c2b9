"""Closest distance between 3-D segments, vectorised over leading dimensions."""

from __future__ import annotations

import numpy as np

from .geometry import dot

DEGENERATE_LENGTH2 = 1e-24
"""Squared length (model units^2) below which a segment is a point."""


def segment_distance(
    p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closest approach of segments p1-q1 and p2-q2 (each (..., 3)).

    Returns:
        distance (...), and the parameters s, t in [0, 1] of the closest points
        ``p1 + s (q1 - p1)`` and ``p2 + t (q2 - p2)``.
    """
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e = dot(d1, d1), dot(d2, d2)
    b, c, f = dot(d1, d2), dot(d1, r), dot(d2, r)
    point1, point2 = a <= DEGENERATE_LENGTH2, e <= DEGENERATE_LENGTH2
    safe_a = np.where(point1, 1.0, a)
    safe_e = np.where(point2, 1.0, e)
    denom = a * e - b * b
    general = np.where(
        denom > DEGENERATE_LENGTH2 * np.maximum(a * e, 1.0),
        np.clip((b * f - c * e) / np.where(denom > 0, denom, 1.0), 0.0, 1.0),
        0.0,
    )
    s = np.where(point1, 0.0, np.where(point2, np.clip(-c / safe_a, 0.0, 1.0), general))
    t = np.where(point2, 0.0, (b * s + f) / safe_e)
    below, above = t < 0.0, t > 1.0
    t = np.clip(t, 0.0, 1.0)
    s = np.where(
        point1,
        0.0,
        np.where(
            below,
            np.clip(-c / safe_a, 0.0, 1.0),
            np.where(above, np.clip((b - c) / safe_a, 0.0, 1.0), s),
        ),
    )
    t = np.where(point1, np.where(point2, 0.0, np.clip(f / safe_e, 0.0, 1.0)), t)
    gap = (p1 + s[..., None] * d1) - (p2 + t[..., None] * d2)
    return np.sqrt(dot(gap, gap)), s, t
