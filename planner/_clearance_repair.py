"""The clearance repairs: functions from a path to a new one that keep the arms' links apart by
turning a hand or an elbow off its rule where they come close (:func:`keep_clear`), or, on the
least-intervention path, by turning towards the strategy there (:func:`toward_strategy`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from functools import partial

import numpy as np

from ._layout import JOINT_COUNT, arm_columns
from ._model import RobotModel
from ._offsets import NO_SPAN, OffsetKind, Span
from ._path import ArmPath, outside_counts
from ._verification import arm_points, link_distances

ARM_ANGLE_STEPS = tuple(np.radians(sign * step) for step in range(20, 181, 20) for sign in (1, -1))
"""Hand-azimuth and arm-angle offsets (rad) :func:`keep_clear` tries, smallest first."""
SEARCH_BATCH = 6
"""Trial offsets of :data:`ARM_ANGLE_STEPS` that one evaluation of :func:`_search` takes
together (the three smallest magnitudes, both signs, first)."""
CLEARANCE_MARGIN = 1.1
"""Share of the safety distance that :func:`keep_clear` asks of the reference path."""
PROXIMITY_FAR = 1.5
"""Least link distance, as a multiple of the safety distance, below which the
least-intervention path turns its elbows and hands towards the strategy's."""
SEARCH_KINDS: tuple[OffsetKind, ...] = ("hand", "arm_angle")
"""The offsets :func:`keep_clear` tries, in turn: the hand's first, which moves no link."""

Acceptance = Callable[[np.ndarray], np.ndarray]
"""Takes trial reference paths (K, samples, 14) rad, returns which are taken (K,) bool."""


def toward_strategy(path: ArmPath, safety: float) -> ArmPath:
    """The least-intervention path turned towards the strategy over the span where its links
    come within :data:`PROXIMITY_FAR` times ``safety`` (model units); unchanged elsewhere."""
    close = path.clearance < PROXIMITY_FAR * safety
    if not close.any():
        return path
    return path.with_offsets(replace(path.offsets, strategy=path.span(close)))


def keep_clear(path: ArmPath, safety: float, limits: np.ndarray) -> ArmPath:
    """Turn a hand, then an elbow, off its rule where the arms come too close.

    Where the least link distance on the reference path drops below ``safety`` times
    :data:`CLEARANCE_MARGIN`, each arm in turn (on top of its joint-limit corrections)
    tries the hand azimuth offsets, then the arm-angle offsets, of :data:`ARM_ANGLE_STEPS`
    over :meth:`~._path.ArmPath.span` of the close samples, and keeps the first that clears the
    whole reference path without adding joint-limit violations (``limits`` (14, 2) rad). The
    stage-1 wrists are not moved. The reference path is only sampled: the verification of the
    timed trajectory stays the judge.
    """
    target = safety * CLEARANCE_MARGIN
    every = slice(0, JOINT_COUNT)
    for i in range(2):
        if path.stepped(i):
            continue
        close = path.clearance < target
        span = path.span(close) if close.any() else NO_SPAN
        if span[2] <= 0.0:
            continue
        allowed = int(path.outside(limits, every).sum())
        accept = partial(_clear_within, path.model, limits, allowed, target)
        found = _search(path, i, span, accept, SEARCH_KINDS)
        if found is not None:
            return found
    return path


def _clear_within(
    model: RobotModel, limits: np.ndarray, allowed: int, target: float, q: np.ndarray
) -> np.ndarray:
    """Which trial paths (K, samples, 14) rad come near ``limits`` (14, 2) rad at no more
    than ``allowed`` samples and keep their links ``target`` (model units) apart; (K,) bool."""
    within = outside_counts(q, limits, slice(0, JOINT_COUNT)) <= allowed
    clear = np.zeros(len(q), dtype=bool)
    if within.any():
        clear[within] = np.all(_clearances(model, q[within]) >= target, axis=1)
    return within & clear


def _search(
    path: ArmPath,
    i: int,
    span: Span,
    accept: Acceptance,
    kinds: tuple[OffsetKind, ...],
) -> ArmPath | None:
    """The first path, trying :data:`ARM_ANGLE_STEPS` on arm i's offsets of each of ``kinds``
    in turn over ``span``, that ``accept`` takes and that keeps the goal's joint-space
    transition as it was; None if there is none. The steps are tried
    :data:`SEARCH_BATCH` at a time in one evaluation (:meth:`~._path.ArmPath.trials`)."""
    for kind in kinds:
        for first in range(0, len(ARM_ANGLE_STEPS), SEARCH_BATCH):
            steps = np.array(ARM_ANGLE_STEPS[first : first + SEARCH_BATCH])
            taken = _taken(path, kind, i, steps, span, accept)
            if taken.any():
                step = float(steps[int(np.flatnonzero(taken)[0])])
                return path.with_offsets(path.offsets.offset(kind, i, step, span))
    return None


def _taken(
    path: ArmPath, kind: OffsetKind, i: int, steps: np.ndarray, span: Span, accept: Acceptance
) -> np.ndarray:
    """Which of arm i's ``kind`` offsets ``steps`` (K,) rad over ``span`` keep the goal's
    joint-space transition and are taken by ``accept``; (K,) bool."""
    own = arm_columns(i)
    q, corrections = path.trials(kind, i, steps, span)
    kept = np.all(corrections[:, own] == path.correction[own], axis=1)
    taken = np.zeros(len(steps), dtype=bool)
    if kept.any():
        taken[kept] = accept(q[kept])
    return taken


def _clearances(model: RobotModel, q: np.ndarray) -> np.ndarray:
    """Least inter-arm link distance (model units) at each sample of trial paths
    (K, samples, 14) rad: shape (K, samples)."""
    k, n = q.shape[:2]
    distances = link_distances(arm_points(model, q.reshape(k * n, JOINT_COUNT)))[0]
    return distances.reshape(k * n, -1).min(axis=1).reshape(k, n)


__all__ = [
    "ARM_ANGLE_STEPS",
    "CLEARANCE_MARGIN",
    "PROXIMITY_FAR",
    "SEARCH_BATCH",
    "SEARCH_KINDS",
    "Acceptance",
    "keep_clear",
    "toward_strategy",
]
