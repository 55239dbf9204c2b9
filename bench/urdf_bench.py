"""URDF import and export: kinematics error of imported documents and the cost of each step.

For every test robot (the presets exported, including dual-iiwa14 laid out as contract version 2;
generated two-arm robots on tilted bases with other lengths, mirrored axes and offsets; one with
flipped axes on joints 1, 2, 4 and 6; one whose tips are not DH frames), prints the largest
position (m) and angle (rad) error between the imported document's kinematics and the URDF's,
both composed independently (tests/urdf_robots.py), over ``--configurations`` random joint
vectors (default 10,000). Then the cost (best of ``--repeat`` runs, ms) of parsing the URDF text
with the standard library's ElementTree, of loading it with yourdfpy (when installed, to choose
the parser by measurement), of the whole import and of the export.

    python bench/urdf_bench.py [--configurations 10000] [--repeat 20]
"""

from __future__ import annotations

import argparse
import io
import math
import sys
import time
import xml.etree.ElementTree as ElementTree
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from twinarm.planner import preset
from twinarm.planner._urdf import parse_urdf
from twinarm.planner._urdf_export import export_urdf
from twinarm.planner._urdf_import import ArmSpec, import_urdf

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from urdf_robots import (
    iiwa_with_gripper,
    kinematics_errors,
    rotation_rpy,
    two_arm_urdf,
    version_1_iiwa,
)


def robots() -> list[tuple[str, str, list[ArmSpec], list[str]]]:
    """(label, URDF text, arm specs, tip links) of every test robot."""
    out = []
    for label, document in (
        ("dual-iiwa14 exported", preset("dual-iiwa14").to_document()),
        ("paper exported", preset("paper").to_document()),
        ("dual-iiwa14 + gripper exported", iiwa_with_gripper()),
        ("dual-iiwa14 version 1 exported", version_1_iiwa()),
    ):
        names = [arm["name"] for arm in document["arms"]]
        specs = [ArmSpec(n, f"{n}_link_0", f"{n}_link_7", (f"{n}_tool",)) for n in names]
        out.append((label, export_urdf(document), specs, [f"{n}_link_7" for n in names]))
    generated = [ArmSpec(n, f"{n}_base", f"{n}_tip") for n in ("left", "right")]
    tips = ["left_tip", "right_tip"]
    for seed in (1, 2, 3):
        out.append((f"two arms, tilted, seed {seed}", two_arm_urdf(seed)[0], generated, tips))
    out.append(("flipped axes 1, 2, 4, 6", two_arm_urdf(4, flip=(0, 1, 3, 5))[0], generated, tips))
    turn = rotation_rpy(np.array([0.0, -math.pi / 2, 0.0]))
    out.append(("tips not DH frames", two_arm_urdf(5, tip_turn=turn)[0], generated, tips))
    return out


def best_ms(run: Callable[[], Any], repeat: int) -> float:
    best = math.inf
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configurations", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args()
    try:
        import yourdfpy
    except ImportError:
        yourdfpy = None
    print(f"{'robot':34} {'max position error':>19} {'max angle error':>16}")
    for label, text, specs, tips in robots():
        result = import_urdf(text, specs)
        position, angle = kinematics_errors(
            result.document, text, "world", tips, args.configurations, 0, result.tool_frames
        )
        print(f"{label:34} {position:17.2e} m {angle:12.2e} rad")
    print(f"\nover {args.configurations} random configurations per arm (uniform in [-pi, pi])\n")
    columns = "ElementTree  yourdfpy    parse     import    export"
    print(f"{'cost, ms (best of ' + str(args.repeat) + ')':34} {columns}")
    for label, text, specs, _ in robots()[:4]:
        document = import_urdf(text, specs).document
        urdf_library = (
            best_ms(
                lambda t=text: yourdfpy.URDF.load(
                    io.StringIO(t), build_scene_graph=False, load_meshes=False
                ),
                args.repeat,
            )
            if yourdfpy
            else math.nan
        )
        figures = (
            best_ms(lambda t=text: ElementTree.fromstring(t), args.repeat),
            urdf_library,
            best_ms(lambda t=text: parse_urdf(t), args.repeat),
            best_ms(lambda t=text, s=specs: import_urdf(t, s), args.repeat),
            best_ms(lambda d=document: export_urdf(d), args.repeat),
        )
        print(f"{label:34} " + " ".join(f"{v:9.3f}" for v in figures) + f"  ({len(text)} B)")
    print(
        "\nElementTree: the XML tree only; parse: twinarm.planner._urdf.parse_urdf (tree, joints, "
        "geometry); import: the whole import_urdf; export: export_urdf of the imported document."
        + ("" if yourdfpy else " yourdfpy is not installed (nan).")
    )


if __name__ == "__main__":
    main()
