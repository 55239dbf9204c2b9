"""A robot model to URDF and back: the dual-iiwa14 preset exported, imported, compared.

Run ``python examples/07_urdf_round_trip.py [OUTPUT_FOLDER]`` (default: a temporary folder). It
writes ``dual-iiwa14.urdf`` (open it in RViz or Foxglove: link k of each arm is DH frame k, every
capsule a cylinder with two end spheres), reads it back into ``dual-iiwa14.json`` as
``twinarm model import-urdf`` does, and prints how far the imported DH rows and the flanges'
forward kinematics are from the preset's (both at rounding level). The same with the command
line::

    twinarm model export-urdf dual-iiwa14 -o dual-iiwa14.urdf
    twinarm model import-urdf dual-iiwa14.urdf --arm left=left_link_0:left_link_7 \\
        --arm right=right_link_0:right_link_7 -o dual-iiwa14.json
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np
from twinarm.planner import preset
from twinarm.planner.urdf import ArmSpec, export_urdf, import_urdf, pose

CONFIGURATIONS = 1000
"""Random joint vectors at which the flanges are compared."""


def flange(arm: dict, q: np.ndarray) -> np.ndarray:
    """Shape (4, 4): the arm's flange (DH frame 7) in the world at joints ``q`` (7,) rad."""
    frame = pose(np.array(arm["base"]["xyz"]), np.array(arm["base"]["rpy"]))
    for value, (a, alpha, d, offset) in zip(q, arm["dh"], strict=True):
        c, s, ca, sa = np.cos(value + offset), np.sin(value + offset), np.cos(alpha), np.sin(alpha)
        frame = frame @ np.array(
            [[c, -s * ca, s * sa, a * c], [s, c * ca, -c * sa, a * s], [0, sa, ca, d], [0, 0, 0, 1]]
        )
    return frame


def main(folder: Path) -> None:
    document = preset("dual-iiwa14").to_document()
    urdf = folder / "dual-iiwa14.urdf"
    urdf.write_text(export_urdf(document), encoding="utf-8")
    arms = [ArmSpec(name, f"{name}_link_0", f"{name}_link_7") for name in ("left", "right")]
    result = import_urdf(urdf.read_text(encoding="utf-8"), arms)
    model = folder / "dual-iiwa14.json"
    model.write_text(json.dumps(result.document, indent=2), encoding="utf-8")
    print(f"wrote {urdf.name} and {model.name}")
    for warning in result.warnings:
        print(f"warning: {warning}")
    rows = max(
        float(np.abs(np.subtract(back["dh"], original["dh"])).max())
        for back, original in zip(result.document["arms"], document["arms"], strict=True)
    )
    print(f"largest DH row difference: {rows:.1e}")
    rng = np.random.default_rng(0)
    worst = 0.0
    for back, original in zip(result.document["arms"], document["arms"], strict=True):
        for q in rng.uniform(-np.pi, np.pi, (CONFIGURATIONS, 7)):
            worst = max(worst, float(np.abs(flange(back, q) - flange(original, q)).max()))
    print(f"largest flange difference over {CONFIGURATIONS} configurations: {worst:.1e}")
    print("capsules: " + ", ".join(link["name"] for link in result.document["arms"][0]["links"]))


if __name__ == "__main__":
    if len(sys.argv) > 1:
        main(Path(sys.argv[1]))
    else:
        with tempfile.TemporaryDirectory() as folder:
            main(Path(folder))
