"""Small vector helpers shared by the stages, vectorised over leading dimensions."""

from __future__ import annotations

import numpy as np

ZERO_LENGTH = 1e-12
"""Norm (model units, or unitless for directions) below which a vector is taken as zero."""


def norm(v: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis: shape (..., 3) -> (...)."""
    return np.sqrt(np.einsum("...i,...i->...", v, v))


def dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Dot product over the last axis."""
    return np.einsum("...i,...i->...", u, v)


def unit(v: np.ndarray, fallback: np.ndarray | None = None) -> np.ndarray:
    """``v / |v|``; where ``|v|`` is below :data:`ZERO_LENGTH` the ``fallback`` (default 0)."""
    length = norm(v)[..., None]
    safe = np.where(length > ZERO_LENGTH, length, 1.0)
    result = v / safe
    if fallback is None:
        return np.where(length > ZERO_LENGTH, result, 0.0)
    return np.where(length > ZERO_LENGTH, result, fallback)


def perpendicular_part(v: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Component of ``v`` perpendicular to the unit vector ``axis``."""
    return v - dot(v, axis)[..., None] * axis


def rotate(v: np.ndarray, axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues rotation of ``v`` about the unit ``axis`` by ``angle`` (rad)."""
    c = np.cos(angle)[..., None]
    s = np.sin(angle)[..., None]
    return v * c + np.cross(axis, v) * s + axis * dot(axis, v)[..., None] * (1.0 - c)


def signed_angle(u: np.ndarray, v: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Angle (rad, in (-pi, pi]) that turns ``u`` onto ``v`` about ``axis`` (right-handed)."""
    return np.arctan2(dot(np.cross(u, v), axis), dot(u, v))


def xyz(v: np.ndarray) -> tuple[float, float, float]:
    """A 3-vector as a tuple of three floats (the reports' points)."""
    return float(v[0]), float(v[1]), float(v[2])


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles (rad) wrapped into (-pi, pi]."""
    return np.angle(np.exp(1j * angle))


def smoothstep(x: np.ndarray) -> np.ndarray:
    """C2 quintic ramp from 0 (x <= 0) to 1 (x >= 1)."""
    x = np.clip(x, 0.0, 1.0)
    return x**3 * (10.0 - 15.0 * x + 6.0 * x**2)


def perpendiculars(v: np.ndarray) -> np.ndarray:
    """Unit vectors (N, 3) perpendicular to the non-zero vectors v (N, 3), each chosen as
    :func:`any_perpendicular` does."""
    x_like = np.abs(v[:, 0]) >= 0.9 * norm(v)
    trial = np.where(x_like[:, None], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0])
    return unit(np.cross(v, trial))


def any_perpendicular(v: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to the (non-zero) 3-vector ``v``."""
    trial = np.array([1.0, 0.0, 0.0]) if abs(v[0]) < 0.9 * norm(v) else np.array([0.0, 1.0, 0.0])
    return unit(np.cross(v, trial))


__all__ = [
    "ZERO_LENGTH",
    "any_perpendicular",
    "dot",
    "norm",
    "perpendicular_part",
    "perpendiculars",
    "rotate",
    "signed_angle",
    "smoothstep",
    "unit",
]
