"""The allowed contacts of an imported model: pairs of bodies the model never checks."""

from __future__ import annotations

from typing import Any

import numpy as np

from ._distance import segment_distance
from ._layout import JOINTS_PER_ARM
from ._urdf_shapes import apply


def allowed_contacts(document: dict[str, Any], arm_frames: list[np.ndarray]) -> list[list[str]]:
    """Pairs of bodies never checked: those that cannot move against each other (on the same
    frame, or arm bodies on frame 0 against the world and the other arm's frame-0 bodies), those
    one joint apart (frames k and k + 1: parts that touch at their joint by design), and link
    capsules of one arm that overlap within the safety distance at q = 0 (as a robot is built);
    consecutive links are left out (the model never checks them).

    Args:
        document: the model document so far (``arms`` with ``links`` and ``tool``, ``world``,
            ``safety_distance``).
        arm_frames: per arm, shape (8, 4, 4): its DH frames 0-7 at q = 0 (any frame common to
            the arm; only one arm's own capsules are compared with each other).

    Returns:
        ``[body id, body id]`` pairs (``<arm>.<link>``, ``<arm>.tool.<name>``, ``world.<name>``).
    """
    pairs: list[list[str]] = []
    gap = document["safety_distance"]
    bases = []
    for arm, frames in zip(document["arms"], arm_frames, strict=True):
        links = arm["links"]
        starts = np.array(
            [apply(frames[k["start"]["frame"]], np.array(k["start"]["xyz"])) for k in links]
        )
        ends = np.array(
            [apply(frames[k["end"]["frame"]], np.array(k["end"]["xyz"])) for k in links]
        )
        radii = np.array([link["radius"] for link in links])
        first, second = np.triu_indices(len(links), 2)
        distance = segment_distance(starts[first], ends[first], starts[second], ends[second])[0]
        overlapping = distance - radii[first] - radii[second] < gap
        for i, j, overlap in zip(
            first.tolist(), second.tolist(), overlapping.tolist(), strict=True
        ):
            near = abs(_frame_span(links[j]) - _frame_span(links[i])) <= 1
            if near or overlap:
                pairs.append(
                    [f"{arm['name']}.{links[i]['name']}", f"{arm['name']}.{links[j]['name']}"]
                )
        for shape in arm["tool"]:
            pairs.extend(
                [f"{arm['name']}.{link['name']}", f"{arm['name']}.tool.{shape['name']}"]
                for link in links[:-1]
                if min(link["start"]["frame"], link["end"]["frame"]) >= JOINTS_PER_ARM - 1
            )
        bases.append(
            [
                f"{arm['name']}.{link['name']}"
                for link in links
                if link["start"]["frame"] == link["end"]["frame"] == 0
            ]
        )
    for base in bases:
        pairs.extend(
            [body, f"world.{shape['name']}"] for body in base for shape in document["world"]
        )
    pairs.extend([first, second] for first in bases[0] for second in bases[1])
    return pairs


def _frame_span(link: dict[str, Any]) -> int:
    return min(link["start"]["frame"], link["end"]["frame"])


__all__ = [
    "allowed_contacts",
]
