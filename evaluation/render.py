"""A plan drawn as a PNG: both arms as capsules at several instants, wrist paths, clearance.

Left: a 3D view of both arms at :data:`INSTANTS` instants evenly spread over the motion (each
link a capsule of the model's link radius: a cylinder around its axis and a sphere at each
joint; later instants drawn more opaque), the wrist paths over the whole motion and the plan's
intermediate points. Right: the least link distance between the arms over time (computed by the
independent :mod:`.checker` at every sample) against the safety distance.

The input is a plan reply as a plain JSON mapping (``twinarm plan --json``, or a ``plan/reply``
of a service log) and a model document; the reply does not carry the model. matplotlib is the
``plot`` extra (also in ``eval``) and is imported when drawing.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from . import checker

INSTANTS = 5
"""Instants at which the arms are drawn."""
COLOURS = ("tab:blue", "tab:orange")
"""Colour of each arm."""
MESH = 10
"""Facets around a capsule's circumference."""
DPI = 80


def load_reply(path: str | Path) -> dict[str, Any]:
    """A plan reply from a JSON file; ``ValueError`` if it is not one."""
    try:
        reply = json.loads(Path(path).read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: not valid JSON: {error}") from error
    _require_reply(reply, str(path))
    return reply


def load_logged_reply(path: str | Path, index: int) -> tuple[dict[str, Any], dict[str, Any]]:
    """The ``index``-th (from 0) plan reply of a service log and the log's model document."""
    from twinarm.log.reader import exchanges, read_log
    from twinarm.schemas.codec import codec

    contents = read_log(path)
    replies = [e for e in exchanges(contents) if e.kind == "plan" and e.ok and e.reply]
    if not 0 <= index < len(replies):
        raise ValueError(f"{path}: has {len(replies)} plan replies; --index {index} is not one")
    chosen = replies[index]
    assert chosen.reply is not None and chosen.reply_encoding is not None
    reply = codec(chosen.reply_encoding).decode_untyped(chosen.reply)
    _require_reply(reply, f"{path} plan reply {index}")
    if contents.model_document is None:
        raise ValueError(f"{path}: the log has no model.json attachment; give --model")
    return reply, json.loads(contents.model_document)


def _require_reply(reply: Any, where: str) -> None:
    if not isinstance(reply, dict) or not isinstance(reply.get("trajectory"), dict):
        raise ValueError(f"{where}: not a plan reply (no trajectory object)")
    for key in ("time_from_start", "positions"):
        if key not in reply["trajectory"]:
            raise ValueError(f"{where}: the trajectory has no {key}")


def clearance_series(model_doc: dict[str, Any], positions: np.ndarray) -> np.ndarray:
    """Least link distance between the arms at each sample, shape (N,), model units."""
    return checker.link_distance(model_doc, positions)[0]


def _capsule(
    axes: Any, a: np.ndarray, b: np.ndarray, radius: float, colour: str, alpha: float
) -> None:
    """A cylinder of ``radius`` around segment a-b (world points, (3,))."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    if length < 1e-12:
        return
    w = axis / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(w, helper)
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    angle = np.linspace(0.0, 2.0 * np.pi, MESH + 1)
    along = np.array([0.0, 1.0])
    ring = radius * (np.cos(angle)[None, :, None] * u + np.sin(angle)[None, :, None] * v)
    surface = a + along[:, None, None] * axis + ring
    axes.plot_surface(
        surface[..., 0],
        surface[..., 1],
        surface[..., 2],
        color=colour,
        alpha=alpha,
        linewidth=0,
        shade=True,
    )


def draw(
    model_doc: dict[str, Any],
    reply: dict[str, Any],
    out: str | Path,
    instants: int = INSTANTS,
    title: str | None = None,
) -> Path:
    """Write the figure of ``reply`` (a plan reply mapping) for ``model_doc`` to ``out``."""
    from .plots import pyplot

    plt = pyplot()
    trajectory = reply["trajectory"]
    times = np.asarray(trajectory["time_from_start"], dtype=float)
    positions = np.asarray(trajectory["positions"], dtype=float)
    if positions.ndim != 2 or positions.shape[1] != checker.JOINT_COUNT:
        raise ValueError(f"positions must have shape (N, 14), got {list(positions.shape)}")
    report = reply.get("report") or {}
    safety = float(report.get("safety_distance", model_doc["safety_distance"]))
    arms = model_doc["arms"]
    points = [
        checker.arm_points(arm, positions[:, 7 * m : 7 * m + 7]) for m, arm in enumerate(arms)
    ]  # each (N, 5, 3)
    figure = plt.figure(figsize=(11, 5), dpi=DPI)
    axes = figure.add_subplot(1, 2, 1, projection="3d")
    picks = np.unique(np.linspace(0, len(times) - 1, max(instants, 2)).round().astype(int))
    for rank, k in enumerate(picks):
        alpha = 0.15 + 0.6 * rank / max(len(picks) - 1, 1)
        for m, arm in enumerate(arms):
            radius = float(arm.get("link_radius", 0.0))
            p = points[m][k]
            for i in range(len(p) - 1):
                _capsule(axes, p[i], p[i + 1], radius, COLOURS[m], alpha)
            axes.plot(
                *p.T,
                color=COLOURS[m],
                alpha=min(1.0, alpha + 0.2),
                marker="o",
                markersize=3,
                linewidth=1,
            )
    for m, arm in enumerate(arms):
        wrist = points[m][:, 3]
        axes.plot(
            *wrist.T,
            color=COLOURS[m],
            linestyle="--",
            linewidth=1.5,
            label=f"{arm['name']} wrist path",
        )
        marks = [w["wrist"] for w in (report.get("intermediate_points") or [[], []])[m]]
        if marks:
            axes.scatter(
                *np.asarray(marks, dtype=float).T,
                color="black",
                marker="x",
                s=40,
                label="intermediate points" if m == 0 else None,
            )
    every = np.concatenate([p.reshape(-1, 3) for p in points])
    centre = (every.max(axis=0) + every.min(axis=0)) / 2
    half = float((every.max(axis=0) - every.min(axis=0)).max()) / 2 + 0.1 * safety
    for setter, c in zip((axes.set_xlim, axes.set_ylim, axes.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    units = model_doc.get("units", "")
    axes.set_xlabel(f"x ({units})")
    axes.set_ylabel(f"y ({units})")
    axes.set_zlabel(f"z ({units})")
    axes.legend(fontsize=7, loc="upper left")
    axes.set_title(f"arms at t = {', '.join(f'{times[k]:.2f}' for k in picks)} s", fontsize=8)
    side = figure.add_subplot(1, 2, 2)
    clearance = clearance_series(model_doc, positions)
    side.plot(times, clearance, label="least link distance")
    side.axhline(safety, color="red", linestyle="--", label=f"safety distance {safety:g}")
    for k in picks:
        side.axvline(times[k], color="grey", linewidth=0.5)
    side.set_xlabel("time (s)")
    side.set_ylabel(f"clearance between the arms ({units})")
    side.set_ylim(bottom=0.0)
    side.legend(fontsize=8)
    figure.suptitle(
        title
        or f"{model_doc.get('name', 'model')}: {len(times)} samples over "
        f"{times[-1]:.2f} s, least clearance {clearance.min():.4g}",
        fontsize=10,
    )
    figure.tight_layout()
    out = Path(out)
    figure.savefig(out)
    plt.close(figure)
    return out
