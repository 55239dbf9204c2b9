"""Closest distance between 3-D segments, vectorised over leading dimensions (compiled:
:func:`.kernels._pairs.segment_distances`, the segment pairs of :mod:`.kernels._gaps`)."""

from __future__ import annotations

import numpy as np


def segment_distance(
    p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closest approach of segments p1-q1 and p2-q2 (each (..., 3), broadcast).

    Returns:
        distance (...), and the parameters s, t in [0, 1] of the closest points
        ``p1 + s (q1 - p1)`` and ``p2 + t (q2 - p2)``.
    """
    from .kernels import compiled

    ends = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (p1, q1, p2, q2)))
    shape = ends[0].shape[:-1]
    flat = [np.array(x.reshape(-1, 3)) for x in ends]
    out = tuple(np.empty(flat[0].shape[0]) for _ in range(3))
    compiled("pairs").segment_distances(*flat, *out)
    return tuple(x.reshape(shape) for x in out)  # type: ignore[return-value]


__all__ = ["segment_distance"]
