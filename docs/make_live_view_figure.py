"""Make ``docs/live_view.png``: the ``/scene`` messages the live view sends for one plan, drawn.

``python docs/make_live_view_figure.py`` (needs the ``plot`` extra). The plan is the service's
reply to the tests' sample request on the default preset; the frames are the
``foxglove.SceneUpdate`` messages of ``twinarm.log._scene`` that ``twinarm serve --foxglove``
streams on ``/scene``, five of them drawn from their own JSON (cylinders as their axes, spheres as
dots), earlier frames fainter.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from twinarm.log._scene import scene_messages
from twinarm.planner import preset
from twinarm.schemas._codec import JSON
from twinarm.service.handler import Handler

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS.parent / "tests"))
from sample_requests import SAMPLE_GOAL, SAMPLE_START  # noqa: E402

SHOWN = 5
"""Frames drawn, evenly spread over the plan."""


def axis_of(cylinder: dict) -> tuple[np.ndarray, np.ndarray]:
    """The end points (3,) of a scene cylinder's axis, from its pose and size."""
    position = cylinder["pose"]["position"]
    q = cylinder["pose"]["orientation"]
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    direction = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
    centre = np.array([position["x"], position["y"], position["z"]])
    half = cylinder["size"]["z"] / 2 * direction
    return centre - half, centre + half


def main() -> None:
    model = preset()
    request = json.dumps({"start": SAMPLE_START, "goal": SAMPLE_GOAL}).encode()
    reply = json.loads(Handler(model).plan(request, JSON).payload)
    trajectory = reply["trajectory"]
    frames = scene_messages(model, trajectory["time_from_start"], trajectory["positions"], 0)
    picks = np.linspace(0, len(frames) - 1, SHOWN).round().astype(int)
    figure = plt.figure(figsize=(7, 5))
    axes = figure.add_subplot(projection="3d")
    for rank, index in enumerate(picks):
        stamp, data = frames[index]
        alpha = 0.25 + 0.75 * rank / (SHOWN - 1)
        for entity in json.loads(data)["entities"]:
            for cylinder in entity["cylinders"]:
                a, b = axis_of(cylinder)
                colour = cylinder["color"]
                rgb = (colour["r"], colour["g"], colour["b"])
                axes.plot(*np.stack([a, b]).T, color=rgb, alpha=alpha, linewidth=5)
            centres = np.array(
                [[s["pose"]["position"][k] for k in "xyz"] for s in entity["spheres"]]
            )
            axes.scatter(*centres.T, color="0.2", alpha=alpha, s=12)
        if rank == SHOWN - 1:
            axes.set_title(
                f"/scene: {len(frames)} foxglove.SceneUpdate frames of one plan "
                f"({stamp / 1e9:.2f} s), {SHOWN} drawn"
            )
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.set_zlabel("z (m)")
    axes.set_box_aspect((1, 1, 1))
    axes.set_xlim(-0.4, 0.8)
    axes.set_ylim(-0.6, 0.6)
    axes.set_zlim(0.0, 1.2)
    figure.tight_layout()
    figure.savefig(DOCS / "live_view.png", dpi=110)
    print(f"wrote {DOCS / 'live_view.png'}")


if __name__ == "__main__":
    main()
