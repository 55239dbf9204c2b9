"""A scene file for ``twinarm plan --scene FILE``: a request's obstacles and held objects.

    {"obstacles": [{"type": "box", "name": "crate", "center": [0.5, 0, 0.2],
                    "half_sizes": [0.1, 0.2, 0.05]}],
     "held": [[{"type": "sphere", "name": "cup", "center": [0, 0, 0.12], "radius": 0.04}], []]}

JSON, or TOML for a ``.toml`` file (the same keys: ``obstacles = [{type = "box", ...}]``), as the
model files. Both keys are optional; no other is allowed. The shapes are checked here against the
contract's own types (``twinarm.schemas.messages.PlanRequest``'s ``obstacles`` and ``held``), so
that a malformed file is refused before anything is sent, with the file's name and the field's
path (``scene.json: Expected `float` > 0.0 - at `$.obstacles[0].radius` ``); what only
the planner checks (unique names) is still refused by the service, naming the same path.
"""

from __future__ import annotations

import json
import math
import tomllib
import typing
from pathlib import Path
from typing import Any

import msgspec
from twinarm.schemas import messages

SCENE_FIELDS = ("obstacles", "held")
"""The keys of a scene file: the plan request's fields it sets."""


class SceneFileError(ValueError):
    """A scene file that cannot be read or breaks the contract; the message names the file
    and, where there is one, the field path."""


def read_scene(path: str | Path) -> dict[str, Any]:
    """The ``obstacles`` and ``held`` of a scene file, as plain JSON values (what is sent).

    Raises :class:`SceneFileError` for a missing or unreadable file, text that is not JSON (or
    TOML), a top level that is not an object, an unknown key, or a shape that breaks the
    contract.
    """
    path = Path(path)
    if not path.is_file():
        raise SceneFileError(f"{path}: no such file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise SceneFileError(f"{path}: cannot be read: {error}") from error
    scene = _parse(text, path)
    if not isinstance(scene, dict):
        raise SceneFileError(
            f"{path}: a scene file must be an object with 'obstacles' and/or 'held', "
            f"got {type(scene).__name__}"
        )
    unknown = sorted(set(scene) - set(SCENE_FIELDS))
    if unknown:
        raise SceneFileError(
            f"{path}: unknown field `$.{unknown[0]}` (a scene file has only "
            f"{', '.join(SCENE_FIELDS)})"
        )
    _check_against_contract(scene, path)
    return scene


def _parse(text: str, path: Path) -> Any:
    """JSON (TOML for a ``.toml`` file); NaN and infinities are kept for the contract's bounds
    to refuse with their path."""
    if path.suffix.lower() == ".toml":
        try:
            return tomllib.loads(text)
        except tomllib.TOMLDecodeError as error:
            raise SceneFileError(f"{path}: not valid TOML: {error}") from error
    try:
        return json.loads(text)
    except json.JSONDecodeError as error:
        raise SceneFileError(f"{path}: not valid JSON: {error}") from error


def _check_against_contract(scene: dict[str, Any], path: Path) -> None:
    """Convert ``scene`` with the request's own field types; the error names the field path."""
    try:
        msgspec.convert(scene, type=_scene_type())
    except msgspec.ValidationError as error:
        raise SceneFileError(f"{path}: {error}") from error
    for where, value in _numbers(scene, "$"):
        if not math.isfinite(value):  # refused by the bounds above; kept as a second net
            raise SceneFileError(f"{path}: {value!r} is not a finite number - at `{where}`")


def _scene_type() -> type[msgspec.Struct]:
    """A Struct with the ``obstacles`` and ``held`` fields of the contract's ``PlanRequest``."""
    hints = typing.get_type_hints(messages.PlanRequest, include_extras=True)
    missing = [name for name in SCENE_FIELDS if name not in hints]
    if missing:
        raise SceneFileError(
            f"this installation's contract (schema version {messages.SCHEMA_VERSION}) has no "
            f"{' or '.join(missing)} in a plan request"
        )
    return msgspec.defstruct(
        "Scene",
        [(name, hints[name] | None, None) for name in SCENE_FIELDS],
        forbid_unknown_fields=True,
        kw_only=True,
    )


def _numbers(value: Any, where: str) -> list[tuple[str, float]]:
    """Every float in ``value`` with its path."""
    if isinstance(value, float):
        return [(where, value)]
    if isinstance(value, dict):
        return [n for key, v in value.items() for n in _numbers(v, f"{where}.{key}")]
    if isinstance(value, list):
        return [n for i, v in enumerate(value) for n in _numbers(v, f"{where}[{i}]")]
    return []


__all__ = [
    "SCENE_FIELDS",
    "SceneFileError",
    "read_scene",
]
