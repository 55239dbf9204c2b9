"""``twinarm model import-urdf`` and ``twinarm model export-urdf``: model documents to and from
URDF files. The conversions are the planner's (pure); this module reads and writes the files,
and the mesh files of an imported robot (with the ``mesh`` extra: trimesh)."""

from __future__ import annotations

import argparse
import json
import sys
import tomllib
from pathlib import Path
from typing import Any, cast

PACKAGE_SCHEME = "package://"
FILE_SCHEME = "file://"


class ModelFileError(Exception):
    """A file or flag of these commands is wrong; the message says which."""


def add_parsers(actions: Any) -> None:
    """Add ``import-urdf`` and ``export-urdf`` to the ``model`` command's actions."""
    p = actions.add_parser(
        "import-urdf",
        help="write a model document from a URDF robot",
        description="Read two S-R-S arm chains of a URDF robot and write a model document "
        "(contract version 2): DH rows, base poses in the world link, limits, link capsules "
        "fitted to the collision geometry, tool and world shapes.",
    )
    p.add_argument("urdf", metavar="ROBOT.urdf", type=Path)
    p.add_argument(
        "--arm",
        action="append",
        required=True,
        metavar="NAME=BASE_LINK:TIP_LINK",
        help="an arm's name and the links its chain runs between (give two)",
    )
    p.add_argument(
        "--tool",
        action="append",
        default=[],
        metavar="NAME=LINK",
        help="a link fixed below the arm's tip whose collision geometry is its tool (repeatable)",
    )
    p.add_argument("--world", metavar="LINK", help="the world link (default: the URDF's root)")
    p.add_argument(
        "--acceleration-limit",
        metavar="A[,A2,...,A7]",
        help="rad/s^2 for every joint, or 7 values for joints 1-7 of both arms (default: twice "
        "each velocity limit per second, with a warning)",
    )
    p.add_argument(
        "--safety-distance", type=float, metavar="M", help="least surface gap (default 0.02 m)"
    )
    p.add_argument(
        "--tolerance",
        type=float,
        metavar="M_OR_RAD",
        help="largest miss of the S-R-S conditions taken as exact (default 1e-6)",
    )
    p.add_argument(
        "--package-path",
        action="append",
        default=[],
        type=Path,
        metavar="DIR",
        help="folder holding ROS packages, for package:// mesh names (repeatable)",
    )
    p.add_argument("--name", help="the model's name (default: the URDF robot's)")
    p.add_argument("-o", "--output", type=Path, help="model document file (.json; default stdout)")
    p.set_defaults(run=run_import)
    e = actions.add_parser(
        "export-urdf",
        help="write a URDF robot of a model document",
        description="Write a model (a preset's name or a .json/.toml model document) as a URDF "
        "robot: link k of each arm is DH frame k, capsules are cylinders with end spheres.",
    )
    e.add_argument("model", nargs="?", default="default", help="preset name or model file")
    e.add_argument("-o", "--output", type=Path, help="URDF file (default stdout)")
    e.set_defaults(run=run_export)


def run_import(args: argparse.Namespace) -> int:
    from twinarm.planner import PlanningError
    from twinarm.planner._urdf import parse_urdf
    from twinarm.planner._urdf_import import (
        CHAIN_TOLERANCE,
        DEFAULT_SAFETY_DISTANCE,
        ArmSpec,
        import_urdf,
    )

    _check_suffix(args.output, (".json",))
    text = _read(args.urdf)
    specs = _arm_specs(args.arm, args.tool)
    try:
        meshes = _mesh_vertices(parse_urdf(text), args.urdf.parent, args.package_path)
        result = import_urdf(
            text,
            [ArmSpec(*spec) for spec in specs],
            world_link=args.world,
            acceleration_limits=_accelerations(args.acceleration_limit),
            safety_distance=(
                DEFAULT_SAFETY_DISTANCE if args.safety_distance is None else args.safety_distance
            ),
            mesh_vertices=meshes,
            tolerance=CHAIN_TOLERANCE if args.tolerance is None else args.tolerance,
            name=args.name,
        )
    except PlanningError as error:
        raise ModelFileError(f"{args.urdf}: {error.message}") from error
    for warning in result.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    text_out = json.dumps(result.document, indent=2) + "\n"
    _write(args.output, text_out, (".json",))
    return 0


def run_export(args: argparse.Namespace) -> int:
    from twinarm.planner import PRESETS, PlanningError, RobotModel, preset
    from twinarm.planner._urdf_export import export_urdf

    try:
        if args.model in PRESETS:
            document = preset(args.model).to_document()
        else:
            # Validated (version 1 or 2) and written out as the planner reads it.
            document = RobotModel.from_document(_model_document(Path(args.model))).to_document()
        text = export_urdf(document)
    except PlanningError as error:
        raise ModelFileError(f"{args.model}: {error.message}") from error
    _write(args.output, text, (".urdf", ".xml"))
    return 0


def _arm_specs(arms: list[str], tools: list[str]) -> list[tuple[str, str, str, tuple[str, ...]]]:
    """(name, base, tip, tool links) of each ``--arm NAME=BASE:TIP``, with the ``--tool``s."""
    specs = []
    for text in arms:
        name, _, links = text.partition("=")
        base, _, tip = links.partition(":")
        if not (name and base and tip):
            raise ModelFileError(f"--arm {text!r}: expected NAME=BASE_LINK:TIP_LINK")
        specs.append((name, base, tip))
    if len(specs) != 2:
        raise ModelFileError(f"give --arm twice (two arms), got {len(specs)}")
    by_arm: dict[str, list[str]] = {name: [] for name, _, _ in specs}
    for text in tools:
        name, _, link = text.partition("=")
        if name not in by_arm or not link:
            raise ModelFileError(f"--tool {text!r}: expected NAME=LINK with NAME one of the arms")
        by_arm[name].append(link)
    return [(name, base, tip, tuple(by_arm[name])) for name, base, tip in specs]


def _accelerations(text: str | None) -> float | list[float] | None:
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError as error:
        raise ModelFileError(f"--acceleration-limit {text!r}: not numbers") from error
    return values[0] if len(values) == 1 else values


def _mesh_vertices(urdf: Any, folder: Path, package_paths: list[Path]) -> dict[str, Any]:
    """The vertices (N, 3) of every mesh file the URDF names, read with trimesh."""
    names = sorted(
        {g.filename for geometries in urdf.collisions.values() for g in geometries if g.filename}
    )
    if not names:
        return {}
    try:
        import trimesh
    except ImportError as error:
        raise ModelFileError(
            f"the URDF's collision geometry has meshes ({names[0]!r}, ...): reading them needs "
            "the 'mesh' extra (pip install 'twinarm[mesh]')"
        ) from error
    vertices = {}
    for name in names:
        path = _mesh_path(name, folder, package_paths)
        try:
            mesh = cast("trimesh.Trimesh", trimesh.load(str(path), force="mesh"))  # one mesh
            vertices[name] = mesh.vertices
        except (ValueError, OSError) as error:
            raise ModelFileError(f"mesh {name!r} ({path}): cannot be read: {error}") from error
    return vertices


def _mesh_path(name: str, folder: Path, package_paths: list[Path]) -> Path:
    if name.startswith(FILE_SCHEME):
        path = Path(name[len(FILE_SCHEME) :])
    elif name.startswith(PACKAGE_SCHEME):
        rest = name[len(PACKAGE_SCHEME) :]
        found = [root / rest for root in package_paths if (root / rest).is_file()]
        if not found:
            raise ModelFileError(
                f"mesh {name!r}: not found under any --package-path ({len(package_paths)} given)"
            )
        path = found[0]
    else:
        path = folder / name
    if not path.is_file():
        raise ModelFileError(f"mesh {name!r}: no such file {path}")
    return path


def _model_document(path: Path) -> dict[str, Any]:
    text = _read(path)
    try:
        document = tomllib.loads(text) if path.suffix.lower() == ".toml" else json.loads(text)
    except (ValueError, tomllib.TOMLDecodeError) as error:
        raise ModelFileError(f"{path}: not a valid model document file: {error}") from error
    if not isinstance(document, dict):
        raise ModelFileError(f"{path}: a model document must be an object")
    return document


def _read(path: Path) -> str:
    if not path.is_file():
        raise ModelFileError(f"{path}: no such file")
    return path.read_text(encoding="utf-8")


def _write(path: Path | None, text: str, suffixes: tuple[str, ...]) -> None:
    if path is None:
        sys.stdout.write(text)
        return
    _check_suffix(path, suffixes)
    path.write_text(text, encoding="utf-8")


def _check_suffix(path: Path | None, suffixes: tuple[str, ...]) -> None:
    if path is not None and path.suffix.lower() not in suffixes:
        raise ModelFileError(f"{path}: give a file name ending in {' or '.join(suffixes)}")


__all__ = [
    "FILE_SCHEME",
    "PACKAGE_SCHEME",
    "ModelFileError",
    "add_parsers",
    "run_export",
    "run_import",
]
