"""A plan drawn as a PNG: the arms' bodies at several instants in their world, wrist paths, gaps.

Left: a 3D view of both arms at :data:`INSTANTS` instants evenly spread over the motion, as the
model document describes them (:mod:`twinarm.log._bodies`): each link a capsule of its own radius
(a cylinder around its axis and a sphere at each end), the tool's and the held objects' shapes
(capsules, spheres, boxes) on the flange; later instants drawn more opaque. Around them the
model's surroundings (grey; a plane such as the table top as a square of the view's size) and the
request's obstacles (red), the wrist paths over the whole motion and the plan's intermediate
points. Right: the least surface gap of each kind (arm-arm, world, self) over time, computed by
the independent :mod:`.checker` at every sample, against the safety distance.

The input is a plan reply as a plain JSON mapping (``twinarm plan --json``, or a ``plan/reply``
of a service log), a model document (the reply does not carry the model) and the request's
obstacles and held objects (from the logged request, or a scene file). matplotlib is the
``plot`` extra (also in ``eval``) and is imported when drawing.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from twinarm.log import _bodies as placing
from twinarm.log._scene import DEGENERATE

from . import checker

INSTANTS = 5
"""Instants at which the arms are drawn."""
COLOURS = ("tab:blue", "tab:orange")
"""Colour of each arm."""
HELD_COLOUR = "tab:green"
WORLD_COLOUR = "grey"
"""The model's surroundings."""
OBSTACLE_COLOUR = "tab:red"
"""A request's obstacles."""
KIND_COLOURS = {"arm_arm": "tab:purple", "world": "tab:red", "self": "tab:olive"}
"""Colour of each kind of gap in the right panel."""
MESH = 10
"""Facets around a capsule's circumference."""
Scene = dict[str, Any]
"""A request's ``obstacles`` (list of shapes) and ``held`` (two lists), as in a plan request."""
DPI = 80


def load_reply(path: str | Path) -> dict[str, Any]:
    """A plan reply from a JSON file; ``ValueError`` if it is not one."""
    try:
        reply = json.loads(Path(path).read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: not valid JSON: {error}") from error
    _require_reply(reply, str(path))
    return reply


def load_logged_reply(path: str | Path, index: int) -> tuple[dict[str, Any], dict[str, Any], Scene]:
    """The ``index``-th (from 0) plan reply of a service log, the log's model document, and its
    request's ``obstacles`` and ``held`` (empty when it had none)."""
    from twinarm.log.reader import exchanges, read_log
    from twinarm.schemas._codec import codec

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
    request = codec(chosen.request_encoding).decode_untyped(chosen.request)
    scene = {
        key: request[key]
        for key in ("obstacles", "held")
        if isinstance(request, dict) and key in request
    }
    return reply, json.loads(contents.model_document), scene


def _require_reply(reply: Any, where: str) -> None:
    if not isinstance(reply, dict) or not isinstance(reply.get("trajectory"), dict):
        raise ValueError(f"{where}: not a plan reply (no trajectory object)")
    for key in ("time_from_start", "positions"):
        if key not in reply["trajectory"]:
            raise ValueError(f"{where}: the trajectory has no {key}")


def gap_series(
    model_doc: dict[str, Any], positions: np.ndarray, scene: Scene | None = None
) -> dict[str, np.ndarray]:
    """The least surface gap of each kind checked (``arm_arm``, ``world``, ``self``) at each
    sample, by the independent checker: each shape (N,), model units."""
    from ._world_model import World

    scene = scene or {}
    world = World(model_doc, scene.get("obstacles", ()), scene.get("held", ((), ())))
    return {kind: checker.least_gaps(world, positions, kind)[0] for kind in world.kinds()}


def _frame(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (3,) perpendicular to the unit ``axis`` and to each other."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(axis, u)


def _surface(axes: Any, surface: np.ndarray, colour: str, alpha: float) -> None:
    axes.plot_surface(
        surface[..., 0],
        surface[..., 1],
        surface[..., 2],
        color=colour,
        alpha=alpha,
        linewidth=0,
        shade=True,
    )


def _ball(axes: Any, centre: np.ndarray, radius: float, colour: str, alpha: float) -> None:
    """A sphere of ``radius`` at ``centre`` (3,)."""
    polar = np.linspace(0.0, np.pi, MESH // 2 + 1)[:, None]
    azimuth = np.linspace(0.0, 2.0 * np.pi, MESH + 1)[None, :]
    unit = np.stack(
        np.broadcast_arrays(
            np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth), np.cos(polar)
        ),
        axis=-1,
    )
    _surface(axes, centre + radius * unit, colour, alpha)


def _capsule(
    axes: Any, a: np.ndarray, b: np.ndarray, radius: float, colour: str, alpha: float
) -> None:
    """A cylinder of ``radius`` around segment a-b (world points, (3,)) and a sphere at each
    end (one sphere when a == b)."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    ends = (a,) if length < DEGENERATE else (a, b)
    for end in ends:
        _ball(axes, end, radius, colour, alpha)
    if len(ends) == 1:
        return
    u, v = _frame(axis / length)
    angle = np.linspace(0.0, 2.0 * np.pi, MESH + 1)
    along = np.array([0.0, 1.0])
    ring = radius * (np.cos(angle)[None, :, None] * u + np.sin(angle)[None, :, None] * v)
    _surface(axes, a + along[:, None, None] * axis + ring, colour, alpha)


BOX_FACES = (
    (0, 1, 3, 2),
    (4, 5, 7, 6),
    (0, 1, 5, 4),
    (2, 3, 7, 6),
    (0, 2, 6, 4),
    (1, 3, 7, 5),
)
"""The six faces of a box as corner indices (corner k has the signs of bits 2, 1, 0 of k)."""


def box_corners(box: placing.PlacedBox) -> np.ndarray:
    """The eight corners (8, 3) of a placed box, world frame."""
    signs = np.array([[(k >> 2) & 1, (k >> 1) & 1, k & 1] for k in range(8)]) * 2.0 - 1.0
    return box.center + (signs * box.half_sizes) @ box.rotation.T


def _box(axes: Any, box: placing.PlacedBox, colour: str, alpha: float) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    corners = box_corners(box)
    faces = [corners[list(face)] for face in BOX_FACES]
    axes.add_collection3d(
        Poly3DCollection(faces, facecolor=colour, edgecolor="black", linewidth=0.3, alpha=alpha)
    )


def _plane(axes: Any, plane: placing.PlacedPlane, centre: np.ndarray, half: float) -> None:
    """A square of side 2 ``half`` of the plane, around the foot of ``centre`` on it."""
    foot = centre - float((centre - plane.point) @ plane.normal) * plane.normal
    u, v = _frame(plane.normal)
    grid = np.array([-half, half])
    surface = foot + grid[:, None, None] * u + grid[None, :, None] * v
    _surface(axes, surface, WORLD_COLOUR, 0.15)


def _body(axes: Any, body: placing.Placed, colour: str, alpha: float) -> None:
    """A capsule, sphere or box (planes are drawn once the view is known)."""
    if isinstance(body, placing.PlacedCapsule):
        _capsule(axes, body.a, body.b, body.radius, colour, alpha)
    elif isinstance(body, placing.PlacedBox):
        _box(axes, body, colour, alpha)


def _body_colour(body: placing.Placed, arm_colour: str) -> str:
    if body.body.startswith("obstacle."):
        return OBSTACLE_COLOUR
    if body.body.startswith("world."):
        return WORLD_COLOUR
    return HELD_COLOUR if ".held." in body.body else arm_colour


def _body_points(body: placing.Placed) -> np.ndarray:
    """Points (K, 3) that bound a capsule or a box (for the view's limits; planes: none)."""
    if isinstance(body, placing.PlacedCapsule):
        return np.array(
            [body.a - body.radius, body.a + body.radius, body.b - body.radius, body.b + body.radius]
        )
    if isinstance(body, placing.PlacedBox):
        return box_corners(body)
    return np.empty((0, 3))


def draw(
    model_doc: dict[str, Any],
    reply: dict[str, Any],
    out: str | Path,
    instants: int = INSTANTS,
    title: str | None = None,
    scene: Scene | None = None,
) -> Path:
    """Write the figure of ``reply`` (a plan reply mapping) for ``model_doc`` and the request's
    ``scene`` (obstacles and held objects, optional) to ``out``."""
    from .plots import pyplot

    plt = pyplot()
    scene = scene or {}
    held = scene.get("held") or [[] for _ in model_doc["arms"]]
    trajectory = reply["trajectory"]
    times = np.asarray(trajectory["time_from_start"], dtype=float)
    positions = np.asarray(trajectory["positions"], dtype=float)
    if positions.ndim != 2 or positions.shape[1] != checker.JOINT_COUNT:
        raise ValueError(f"positions must have shape (N, 14), got {list(positions.shape)}")
    report = reply.get("report") or {}
    safety = float(report.get("safety_distance", model_doc["safety_distance"]))
    arms = model_doc["arms"]
    frames = [
        placing.arm_frames(arm, positions[:, 7 * m : 7 * m + 7]) for m, arm in enumerate(arms)
    ]
    figure = plt.figure(figsize=(11, 5), dpi=DPI)
    axes = figure.add_subplot(1, 2, 1, projection="3d")
    picks = np.unique(np.linspace(0, len(times) - 1, max(instants, 2)).round().astype(int))
    bounds = [f[:, :, :3, 3].reshape(-1, 3) for f in frames]
    for rank, k in enumerate(picks):
        alpha = 0.15 + 0.6 * rank / max(len(picks) - 1, 1)
        for m, arm in enumerate(arms):
            for body in placing.arm_bodies(arm, frames[m][k], held[m] if m < len(held) else ()):
                _body(axes, body, _body_colour(body, COLOURS[m]), alpha)
                bounds.append(_body_points(body))
            chain = frames[m][k][:, :3, 3]
            axes.plot(*chain.T, color=COLOURS[m], alpha=min(1.0, alpha + 0.2), linewidth=1)
    fixed = placing.fixed_bodies(model_doc, scene.get("obstacles") or ())
    for body in fixed:
        _body(axes, body, _body_colour(body, WORLD_COLOUR), 0.35)
        bounds.append(_body_points(body))
    for m, arm in enumerate(arms):
        wrist = frames[m][:, 6, :3, 3]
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
    every = np.concatenate(bounds)
    centre = (every.max(axis=0) + every.min(axis=0)) / 2
    half = float((every.max(axis=0) - every.min(axis=0)).max()) / 2 + 0.1 * safety
    for body in fixed:
        if isinstance(body, placing.PlacedPlane):
            _plane(axes, body, centre, half)
    for setter, c in zip((axes.set_xlim, axes.set_ylim, axes.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    units = model_doc.get("units", "")
    axes.set_xlabel(f"x ({units})")
    axes.set_ylabel(f"y ({units})")
    axes.set_zlabel(f"z ({units})")
    axes.legend(fontsize=7, loc="upper left")
    axes.set_title(f"arms at t = {', '.join(f'{times[k]:.2f}' for k in picks)} s", fontsize=8)
    side = figure.add_subplot(1, 2, 2)
    series = gap_series(model_doc, positions, scene)
    for kind, gaps in series.items():
        side.plot(
            times, gaps, color=KIND_COLOURS.get(kind), label=f"least gap, {kind.replace('_', '-')}"
        )
    side.axhline(safety, color="red", linestyle="--", label=f"safety distance {safety:g}")
    for k in picks:
        side.axvline(times[k], color="grey", linewidth=0.5)
    side.set_xlabel("time (s)")
    side.set_ylabel(f"surface gap ({units})")
    side.set_ylim(bottom=min(0.0, *(float(g.min()) for g in series.values())))
    side.legend(fontsize=8)
    least = min(float(g.min()) for g in series.values())
    figure.suptitle(
        title
        or f"{model_doc.get('name', 'model')}: {len(times)} samples over "
        f"{times[-1]:.2f} s, least gap {least:.4g}",
        fontsize=10,
    )
    figure.tight_layout()
    out = Path(out)
    figure.savefig(out)
    plt.close(figure)
    return out


__all__ = [
    "BOX_FACES",
    "COLOURS",
    "DPI",
    "HELD_COLOUR",
    "INSTANTS",
    "KIND_COLOURS",
    "MESH",
    "OBSTACLE_COLOUR",
    "WORLD_COLOUR",
    "Scene",
    "box_corners",
    "draw",
    "gap_series",
    "load_logged_reply",
    "load_reply",
]
