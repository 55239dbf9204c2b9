"""URDF export: the exported robot's links are the model's DH frames (read back independently),
and export then import gives the document back: DH rows, base, limits, capsules, tool, world."""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest
from twinarm.planner import PlanningError, preset
from twinarm.planner._urdf_export import export_urdf
from twinarm.planner._urdf_import import ArmSpec, import_urdf
from urdf_robots import (
    dh_frames,
    iiwa_with_gripper,
    kinematics_errors,
    rotation_angle,
    rotation_rpy,
    two_arm_urdf,
    urdf_frames,
    version_1_iiwa,
)

EXACT = 1e-12
"""Model units / rad: what a round trip through repr-written numbers keeps."""
FK_BOUND = 1e-9
"""m and rad: the issue's bound for kinematics."""


DOCUMENTS = {
    "dual-iiwa14": lambda: preset("dual-iiwa14").to_document(),
    "paper": lambda: preset("paper").to_document(),
    "dual-iiwa14-gripper": iiwa_with_gripper,
    "dual-iiwa14-version-1": version_1_iiwa,
}


def specs(document: dict[str, Any], tools: bool = False) -> list[ArmSpec]:
    return [
        ArmSpec(n, f"{n}_link_0", f"{n}_link_7", (f"{n}_tool",) if tools else ())
        for n in (arm["name"] for arm in document["arms"])
    ]


@pytest.mark.parametrize("name", DOCUMENTS)
def test_the_exported_links_are_the_models_dh_frames(name: str) -> None:
    document = DOCUMENTS[name]()
    text = export_urdf(document)
    rng = np.random.default_rng(0)
    for arm in document["arms"]:
        for q in rng.uniform(-math.pi, math.pi, (30, 7)):
            expected = dh_frames(arm, q)
            links = urdf_frames(text, "world", f"{arm['name']}_link_7", q).links
            for k in range(8):
                got = links[f"{arm['name']}_link_{k}"]
                scale = max(1.0, float(np.abs(np.array(arm["dh"])[:, 2]).sum()))
                assert np.linalg.norm(got[:3, 3] - expected[k][:3, 3]) <= EXACT * scale
                assert rotation_angle(got[:3, :3], expected[k][:3, :3]) <= EXACT


@pytest.mark.parametrize("name", DOCUMENTS)
def test_export_then_import_gives_the_rows_base_limits_and_capsules_back(name: str) -> None:
    document = DOCUMENTS[name]()
    text = export_urdf(document)
    result = import_urdf(text, specs(document, tools=True), world_link="world")
    back = result.document
    assert back["joint_names"] == document["joint_names"]
    assert position_and_angle(back, text, document) <= (FK_BOUND, FK_BOUND)
    for original, arm in zip(document["arms"], back["arms"], strict=True):
        np.testing.assert_allclose(arm["dh"], original["dh"], rtol=0, atol=EXACT)
        np.testing.assert_allclose(arm["base"]["xyz"], original["base"]["xyz"], atol=EXACT)
        np.testing.assert_allclose(arm["base"]["rpy"], original["base"]["rpy"], atol=EXACT)
        assert arm["position_limits"] == original["position_limits"]
        assert arm["velocity_limits"] == original["velocity_limits"]
        # Both presets assume twice the speed limit per second: the import's default.
        np.testing.assert_allclose(
            arm["acceleration_limits"], original["acceleration_limits"], rtol=1e-15
        )
        assert_same_capsules(arm, original)
        assert [s["name"] for s in arm["tool"]] == [s["name"] for s in original.get("tool", [])]
        for got, want in zip(arm["tool"], original.get("tool", []), strict=True):
            assert got["type"] == want["type"]
            for key in ("center", "half_sizes", "rpy", "a", "b", "radius"):
                if key in want:
                    assert np.allclose(got[key], want[key], atol=EXACT), key
    # A half-space has no URDF shape: drawn as a visual slab, it does not come back; the
    # other surroundings (the paper's torso, neck and head) do, as they were.
    solids = [s for s in document.get("world", []) if s["type"] != "plane"]
    assert [(s["type"], s["name"]) for s in back["world"]] == [
        (s["type"], s["name"]) for s in solids
    ]
    for got, want in zip(back["world"], solids, strict=True):
        for key in ("center", "half_sizes", "rpy", "a", "b", "radius"):
            if key in want:
                assert np.allclose(got[key], want[key], rtol=0, atol=EXACT), key


def position_and_angle(back: dict[str, Any], text: str, document: dict[str, Any]):
    tips = [f"{arm['name']}_link_7" for arm in document["arms"]]
    return kinematics_errors(back, text, "world", tips, 40)


def capsules_in_space(arm: dict[str, Any]) -> list[tuple[str, list[float], float]]:
    """Each capsule's name, end points at a fixed generic configuration, and radius; version 1
    arms as the four capsules of that version."""
    links = arm.get("links") or [
        {"name": n, "start": {"frame": s}, "end": {"frame": e}, "radius": arm["link_radius"]}
        for n, s, e in (("column", 0, 1), ("upper_arm", 2, 3), ("forearm", 3, 5), ("hand", 5, 7))
    ]
    frames = dh_frames(arm, np.array([0.4, -0.9, 1.2, 0.7, -0.3, 1.1, -0.6]))
    out = []
    for link in links:
        ends = [
            (frames[end["frame"]] @ [*end.get("xyz", [0, 0, 0]), 1])[:3].tolist()
            for end in (link["start"], link["end"])
        ]
        out.append((link["name"], ends[0] + ends[1], link["radius"]))
    return out


def assert_same_capsules(arm: dict[str, Any], original: dict[str, Any]) -> None:
    got, want = capsules_in_space(arm), capsules_in_space(original)
    assert [c[0] for c in got] == [c[0] for c in want]
    np.testing.assert_allclose([c[1] for c in got], [c[1] for c in want], rtol=0, atol=EXACT)
    assert [c[2] for c in got] == [c[2] for c in want]


def test_an_imported_robot_exports_and_imports_back_to_the_same_document() -> None:
    text, _ = two_arm_urdf(21)
    names = ("left", "right")
    first = import_urdf(text, [ArmSpec(n, f"{n}_base", f"{n}_tip") for n in names]).document
    exported = export_urdf(first)
    second = import_urdf(exported, specs(first, tools=True)).document
    for a, b in zip(first["arms"], second["arms"], strict=True):
        np.testing.assert_allclose(b["dh"], a["dh"], atol=EXACT)
        assert (
            rotation_angle(
                rotation_rpy(np.array(b["base"]["rpy"])), rotation_rpy(np.array(a["base"]["rpy"]))
            )
            <= EXACT
        )
        assert [link["name"] for link in b["links"]] == [link["name"] for link in a["links"]]
        assert_same_capsules(b, a)
    (table,) = second["world"]
    assert table["center"] == pytest.approx(first["world"][0]["center"], abs=EXACT)
    assert table["half_sizes"] == pytest.approx(first["world"][0]["half_sizes"], abs=EXACT)


def test_a_capsule_that_no_link_can_carry_is_refused_naming_it() -> None:
    document = iiwa_with_gripper()
    document["arms"][1]["links"][1] = {
        "name": "bent",
        "start": {"frame": 0, "xyz": [0.1, 0, 0]},
        "end": {"frame": 3, "xyz": [0, 0.05, 0]},
        "radius": 0.1,
    }
    with pytest.raises(PlanningError) as error:
        export_urdf(document)
    assert error.value.message == (
        "$.arms[1].links: capsule 'bent' from frame 0 to frame 3 moves with the joints between "
        "them in every frame of that range: no URDF link can carry it"
    )


def test_a_row_with_a_link_length_is_refused() -> None:
    document = copy.deepcopy(iiwa_with_gripper())
    document["arms"][0]["dh"][2][0] = 0.01
    with pytest.raises(
        PlanningError, match=r"\$\.arms\[0\]\.dh\[2\] a = 0.01: only rows with a = 0"
    ):
        export_urdf(document)
