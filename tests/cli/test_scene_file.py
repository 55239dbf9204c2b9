"""``twinarm plan --scene FILE``: the scene file's obstacles and held objects, read from JSON or
TOML, checked against the contract with the file's name and the field path, and sent as they
are (seen by an echo queryable on loopback, which needs neither planner nor service)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import msgspec
import pytest
from echo_queryable import Echo, echo_on
from twinarm.cli._scene_file import SceneFileError, read_scene
from twinarm.cli.main import main

SCENE = {
    "obstacles": [
        {"type": "box", "name": "crate", "center": [0.5, 0.0, 0.2], "half_sizes": [0.1, 0.2, 0.05]},
        {"type": "sphere", "name": "ball", "center": [0.6, -0.2, 0.5], "radius": 0.07},
    ],
    "held": [[{"type": "sphere", "name": "cup", "center": [0.0, 0.0, 0.12], "radius": 0.04}], []],
}
SCENE_TOML = """
held = [[{type = "sphere", name = "cup", center = [0.0, 0.0, 0.12], radius = 0.04}], []]

[[obstacles]]
type = "box"
name = "crate"
center = [0.5, 0.0, 0.2]
half_sizes = [0.1, 0.2, 0.05]

[[obstacles]]
type = "sphere"
name = "ball"
center = [0.6, -0.2, 0.5]
radius = 0.07
"""
ZEROS = ["0"] * 14


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_json_and_toml_scene_files_read_the_same(tmp_path: Path) -> None:
    from_json = read_scene(write(tmp_path, "scene.json", json.dumps(SCENE)))
    from_toml = read_scene(write(tmp_path, "scene.toml", SCENE_TOML))
    assert from_json == from_toml == SCENE


@pytest.mark.parametrize(
    ("name", "text", "message"),
    [
        ("scene.json", "{", "not valid JSON: Expecting property name enclosed in double quotes"),
        ("scene.toml", "obstacles = [", "not valid TOML"),
        (
            "scene.json",
            "[]",
            "a scene file must be an object with 'obstacles' and/or 'held', got list",
        ),
        (
            "scene.json",
            '{"obstacles": [], "walls": []}',
            "unknown field `$.walls` (a scene file has only obstacles, held)",
        ),
    ],
)
def test_an_unreadable_scene_file_is_named(
    tmp_path: Path, name: str, text: str, message: str
) -> None:
    path = write(tmp_path, name, text)
    with pytest.raises(SceneFileError) as error:
        read_scene(path)
    assert str(error.value).startswith(f"{path}: {message}")


def test_a_missing_scene_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(SceneFileError) as error:
        read_scene(tmp_path / "nowhere.json")
    assert str(error.value) == f"{tmp_path / 'nowhere.json'}: no such file"


BAD_SHAPES = [
    (
        {"obstacles": [{"type": "sphere", "name": "s", "center": [0, 0, 0], "radius": -0.1}]},
        "$.obstacles[0].radius",
    ),
    (
        {"obstacles": [{"type": "sphere", "name": "s", "center": [0, 0, 0], "radius": 0}]},
        "$.obstacles[0].radius",
    ),
    (
        {"obstacles": [{"type": "sphere", "name": "s", "center": [0, 0], "radius": 1}]},
        "$.obstacles[0].center",
    ),
    ({"obstacles": [{"type": "cone", "name": "s"}]}, "$.obstacles[0]"),
    ({"obstacles": [{"type": "box", "name": "b", "center": [0, 0, 0]}]}, "$.obstacles[0]"),
    (
        {
            "obstacles": [
                {
                    "type": "box",
                    "name": "b",
                    "center": [0, 0, 0],
                    "half_sizes": [1, 1, float("nan")],
                }
            ]
        },
        "$.obstacles[0].half_sizes[2]",
    ),
    (
        {"obstacles": [{"type": "sphere", "name": "has space", "center": [0, 0, 0], "radius": 1}]},
        "$.obstacles[0].name",
    ),
    ({"held": [[]]}, "$.held"),
    (
        {"held": [[{"type": "plane", "name": "p", "point": [0, 0, 0], "normal": [0, 0, 1]}], []]},
        "$.held[0][0]",
    ),
    (
        {
            "obstacles": [
                {"type": "sphere", "name": f"s{k}", "center": [0, 0, 0], "radius": 1}
                for k in range(257)
            ]
        },
        "$.obstacles",
    ),
]
"""Shapes that break the contract (version 2), and the path the error must name (or a path
inside it, such as the ``type`` of a plane in the hand)."""


@pytest.mark.parametrize(("scene", "path"), BAD_SHAPES)
def test_a_shape_that_breaks_the_contract_is_refused_with_its_path(
    tmp_path: Path, scene: dict, path: str
) -> None:
    """Needs the contract's version 2 types (``PlanRequest.obstacles`` and ``held``)."""
    file = write(tmp_path, "scene.json", json.dumps(scene))
    with pytest.raises(SceneFileError) as error:
        read_scene(file)
    text = str(error.value)
    assert text.startswith(f"{file}: ")
    assert text.endswith("`") and text.rsplit(" - at `", 1)[1].startswith(path), text


@pytest.fixture
def echo(endpoint: str) -> Iterator[Echo]:
    with echo_on(endpoint) as echo:
        yield echo


@pytest.mark.parametrize("encoding", ["json", "msgpack"])
def test_plan_sends_the_scenes_shapes(
    capsys, echo: Echo, endpoint: str, tmp_path: Path, encoding: str
) -> None:
    """Needs the contract's version 2 types."""
    file = write(tmp_path, "scene.toml", SCENE_TOML)
    status = main(
        [
            "plan",
            "-e",
            endpoint,
            "--start",
            *ZEROS,
            "--goal",
            *ZEROS,
            "--scene",
            str(file),
            "--encoding",
            encoding,
        ]
    )
    _, err = capsys.readouterr()
    assert (status, err) == (1, "twinarm plan: error ECHOED: echoed\n")
    payload, _ = echo.last()
    request = json.loads(payload) if encoding == "json" else msgspec.msgpack.decode(payload)
    assert request == {"start": [0.0] * 14, "goal": [0.0] * 14, **SCENE}


def test_the_scene_replaces_the_request_files_obstacles(
    capsys, echo: Echo, endpoint: str, tmp_path: Path
) -> None:
    """Needs the contract's version 2 types."""
    request = write(
        tmp_path,
        "request.json",
        json.dumps({"start": [0.0] * 14, "goal": [0.0] * 14, "obstacles": [{"type": "sphere"}]}),
    )
    scene = write(tmp_path, "scene.json", json.dumps({"obstacles": SCENE["obstacles"]}))
    assert main(["plan", "-e", endpoint, "-r", str(request), "--scene", str(scene)]) == 1
    assert json.loads(echo.last()[0])["obstacles"] == SCENE["obstacles"]


def test_a_bad_scene_file_exits_2_and_sends_nothing(
    capsys, echo: Echo, endpoint: str, tmp_path: Path
) -> None:
    file = write(tmp_path, "scene.json", '{"obstacles": [], "walls": []}')
    status = main(
        ["plan", "-e", endpoint, "--start", *ZEROS, "--goal", *ZEROS, "--scene", str(file)]
    )
    _, err = capsys.readouterr()
    assert (status, err) == (
        2,
        f"twinarm plan: {file}: unknown field `$.walls` (a scene file has only obstacles, held)\n",
    )
    assert echo.received == []


def test_the_services_refusal_of_a_scene_shape_names_the_file(
    capsys, endpoint: str, tmp_path: Path
) -> None:
    """A duplicate name is the planner's to refuse; the CLI adds which file it came from.
    Needs the contract's version 2 types."""
    refusal = {
        "code": "INVALID_INPUT",
        "message": "invalid plan request: duplicate name 'ball' - at `$.obstacles[1].name`",
        "detail": {"field": "$.obstacles[1].name"},
    }
    twice = {"obstacles": [SCENE["obstacles"][1], SCENE["obstacles"][1]]}
    file = write(tmp_path, "scene.json", json.dumps(twice))
    with echo_on(endpoint, error=refusal):
        status = main(
            ["plan", "-e", endpoint, "--start", *ZEROS, "--goal", *ZEROS, "--scene", str(file)]
        )
    _, err = capsys.readouterr()
    assert (status, err) == (
        1,
        "twinarm plan: error INVALID_INPUT: invalid plan request: duplicate name 'ball' - at "
        f"`$.obstacles[1].name` (from {file})\n",
    )
