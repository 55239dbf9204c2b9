"""The ``twinarm`` command line: serve, plan, model [import-urdf|export-urdf], replay, log
info|recover, evaluate, render.

Exit status: 0 success; 1 the service refused the plan, or a replay differs; 2 bad usage or an
unreadable file; 3 the service is unavailable. ``serve`` and local ``replay`` import the service
and the planner when they run; the other commands need only the client.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import typing
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

import msgspec
from twinarm.clients._client import (
    DEFAULT_NAMESPACE,
    DEFAULT_TIMEOUT_S,
    POSE_NUMBERS,
    PlannerClient,
    PlannerError,
    ServiceUnavailable,
    decode_reply,
    pose_documents,
)
from twinarm.clients._session import InvalidEndpoint, zenoh_reason
from twinarm.schemas import codes, messages
from twinarm.schemas._codec import JSON, MSGPACK, codec
from twinarm.schemas._option_bounds import OPTION_BOUNDS
from twinarm.schemas._text import printable
from twinarm.schemas.messages import ARM_COUNT, ARM_JOINTS, JOINT_COUNT

from ._model_files import ModelFileError
from ._scene_file import SCENE_FIELDS, SceneFileError, read_scene
from ._usage import UsageError

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_UNAVAILABLE = 3

ENCODING_NAMES = {"json": JSON, "msgpack": MSGPACK}
STRATEGY_NAMES = typing.get_args(messages.Strategy)
PLAN_FLAGS = tuple(name for name in OPTION_BOUNDS if name != "timeout")
"""The number options ``twinarm plan`` takes as flags (``--velocity-scale``, ...): all of the
table's but ``timeout`` (``--timeout`` is how long the client waits; a request file may give
``options.timeout``)."""
"""The values of ``--strategy``: the contract's."""


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "run", None):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        return int(args.run(args))
    except (UsageError, ModelFileError) as error:
        print(f"twinarm {args.command}: {printable(str(error))}", file=sys.stderr)
        return EXIT_USAGE
    except ServiceUnavailable as error:
        print(
            f"twinarm {args.command}: service unavailable: {printable(error.message)}",
            file=sys.stderr,
        )
        return EXIT_UNAVAILABLE
    except PlannerError as error:  # the service's text: escaped before it reaches a terminal
        print(
            f"twinarm {args.command}: error {printable(error.code)}: {printable(error.message)}",
            file=sys.stderr,
        )
        return EXIT_FAILED
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # output piped into a command that stopped reading (e.g. head)
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silences the flush at exit
        return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="twinarm", description="Dual-arm motion planning served over Zenoh, logged to MCAP."
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    from ._serve import add_parser as _serve_parser

    _serve_parser(commands)
    _plan_parser(commands)
    _model_parser(commands)
    _replay_parser(commands)
    _log_parser(commands)
    from ._ik import add_parser as _ik_parser

    _ik_parser(commands)
    from ._evaluate import add_parser as _evaluate_parser
    from ._evaluate import add_render_parser as _render_parser

    _evaluate_parser(commands)
    _render_parser(commands)
    return parser


# --- shared options ---------------------------------------------------------------------------


def _connection_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("connection")
    group.add_argument(
        "--connect",
        "-e",
        metavar="ENDPOINT",
        action="append",
        help="Zenoh endpoint of the service (repeatable; default tcp/127.0.0.1:7447)",
    )
    group.add_argument(
        "--zenoh-config",
        metavar="FILE",
        type=Path,
        help="Zenoh configuration file (TLS, authentication, routers)",
    )
    group.add_argument(
        "--namespace",
        "-n",
        default=DEFAULT_NAMESPACE,
        help=f"the service's namespace (default {DEFAULT_NAMESPACE})",
    )
    group.add_argument(
        "--timeout",
        type=float,
        default=DEFAULT_TIMEOUT_S,
        help=f"seconds to wait for a reply (default {DEFAULT_TIMEOUT_S:g})",
    )


def _client(args: argparse.Namespace, encoding: str = JSON) -> PlannerClient:
    import zenoh

    try:
        return PlannerClient(
            connect=args.connect,
            config_file=args.zenoh_config,
            namespace=args.namespace,
            timeout=args.timeout,
            encoding=encoding,
        )
    except (FileNotFoundError, InvalidEndpoint) as error:
        raise UsageError(str(error)) from error
    except zenoh.ZError as error:  # a Zenoh file that Zenoh cannot read
        raise UsageError(f"invalid Zenoh configuration: {zenoh_reason(error)}") from error


def _print_json(value: Any, out: TextIO | None = None) -> None:
    text = json.dumps(value, indent=2) if not isinstance(value, bytes) else value.decode()
    print(text, file=out or sys.stdout)


# --- plan -------------------------------------------------------------------------------------


def _plan_parser(commands: Any) -> None:
    p = commands.add_parser(
        "plan",
        help="ask the service for a plan",
        description="Send a plan request (from a JSON file, or from "
        "--start/--goal) and print the reply.",
    )
    p.add_argument(
        "--request", "-r", metavar="FILE", help="JSON PlanRequest file ('-' for standard input)"
    )
    p.add_argument(
        "--start",
        type=float,
        nargs=JOINT_COUNT,
        metavar="Q",
        help=f"{JOINT_COUNT} start joints, rad",
    )
    p.add_argument(
        "--goal", type=float, nargs=JOINT_COUNT, metavar="Q", help=f"{JOINT_COUNT} goal joints, rad"
    )
    p.add_argument(
        "--goal-pose",
        type=float,
        nargs=POSE_NUMBERS,
        action="append",
        metavar=("X", "Y", "Z", "QX", "QY", "QZ", "QW"),
        help="instead of --goal: a tool-frame pose (world frame, unit quaternion x y z w), "
        "given once per arm, in arm order",
    )
    p.add_argument("--id", help="request id, echoed in the reply")
    p.add_argument(
        "--scene",
        metavar="FILE",
        type=Path,
        help='JSON (or .toml) scene file {"obstacles": [shapes], "held": [[shapes], '
        "[shapes]]}: the request's obstacles (world frame) and held objects (flange "
        "frames), replacing any the request file has",
    )
    for name in PLAN_FLAGS:
        p.add_argument(f"--{name.replace('_', '-')}", type=float, help=_option_help(name))
    p.add_argument(
        "--strategy",
        choices=STRATEGY_NAMES,
        help="candidates to try (default auto: least intervention first)",
    )
    p.add_argument(
        "--encoding",
        choices=sorted(ENCODING_NAMES),
        default="json",
        help="wire encoding (default json)",
    )
    p.add_argument("--json", action="store_true", help="print the reply as JSON")
    _connection_options(p)
    p.set_defaults(run=_run_plan)


def _option_help(name: str) -> str:
    """A plan flag's help: the option's meaning, unit, bounds and default, from the table."""
    bound = OPTION_BOUNDS[name]
    return f"{bound['description']}, in {bound['interval']}"


def _plan_request(args: argparse.Namespace) -> dict[str, Any]:
    if args.request:
        text = sys.stdin.read() if args.request == "-" else _read_text(args.request)
        try:
            request = json.loads(text)
        except json.JSONDecodeError as error:
            raise UsageError(f"{args.request}: not valid JSON: {error}") from error
        if not isinstance(request, dict):
            raise UsageError(f"{args.request}: a plan request must be a JSON object")
    elif args.start is not None and args.goal is not None and not args.goal_pose:
        request = {"start": args.start, "goal": args.goal}
    elif args.start is not None and args.goal is None and args.goal_pose:
        if len(args.goal_pose) != ARM_COUNT:
            raise UsageError(f"give --goal-pose once per arm ({ARM_COUNT} times)")
        request = {"start": args.start, "goal_poses": pose_documents(args.goal_pose, "goal_poses")}
    else:
        raise UsageError(
            f"give --request FILE, or --start and one of --goal ({JOINT_COUNT} values) and "
            f"--goal-pose (twice, once per arm)"
        )
    if args.id is not None:
        request["id"] = args.id
    options = {
        name: getattr(args, name)
        for name in (*PLAN_FLAGS, "strategy")
        if getattr(args, name) is not None
    }
    if options:
        request["options"] = {**request.get("options", {}), **options}
    if args.scene is not None:
        try:
            request.update(read_scene(args.scene))
        except SceneFileError as error:
            raise UsageError(str(error)) from error
    return request


def _run_plan(args: argparse.Namespace) -> int:
    request = _plan_request(args)
    encoding = ENCODING_NAMES[args.encoding]
    with _client(args, encoding) as client:
        raw = client.request("plan", codec(encoding).encode(request))
    try:
        reply = decode_reply(raw, messages.PlanReply)  # raises PlannerError for an error reply
    except PlannerError as error:
        raise _from_scene(error, args.scene) from None
    if args.json:
        _print_json(msgspec.json.encode(reply))
    else:
        print(format_plan(reply))
    return EXIT_OK


def _from_scene(error: PlannerError, scene: Path | None) -> PlannerError:
    """``error``, saying which file a refused obstacle or held object came from."""
    if scene is None or error.code != codes.INVALID_INPUT:
        return error
    if not any(f"$.{name}" in error.message for name in SCENE_FIELDS):
        return error
    return PlannerError(
        error.code, f"{error.message} (from {scene})", error.detail, error.request_id
    )


def format_plan(reply: messages.PlanReply) -> str:
    """A readable summary of a plan reply."""
    trajectory, report = reply.trajectory, reply.report
    points = ", ".join(str(len(arm)) for arm in report.intermediate_points)
    lines = [
        f"plan{f' {reply.id!r}' if reply.id else ''}: {len(trajectory.time_from_start)} "
        f"samples over {report.duration:.3f} s, {len(trajectory.joint_names)} joints",
        f"least gap {report.clearance.gap:.4g} (safety distance {report.safety_distance:.4g})",
        *(f"  {format_clearance(clearance)}" for clearance in report.clearances),
        f"intermediate points per arm: {points}; pushes {report.pushes}",
        f"goal transition {report.goal_transition}, arm angle adjusted {report.arm_angle_adjusted}",
        f"method {report.method} (tried: "
        f"{', '.join(f'{a.method} {a.outcome}' for a in report.tried)})",
        f"planner {printable(report.planner_version)}, planned in "
        f"{report.timing.total * 1e3:.3f} ms",
    ]
    for arm, choice in enumerate(report.goal_poses or ()):
        lines.append(
            f"goal pose {arm}: arm angle {choice.arm_angle:.4f} rad, branch {choice.branch}, "
            f"error {choice.position_error:.2g} / {choice.angle_error:.2g} rad, "
            f"{choice.checked} checked of {choice.solutions} solutions"
        )
    return "\n".join(lines)


def format_clearance(clearance: messages.Clearance) -> str:
    """One closest approach: its kind, gap, time and the two bodies."""
    first, second = (printable(body) for body in clearance.bodies)
    return (
        f"{clearance.kind:<8} gap {clearance.gap:.4g} at t = {clearance.time:.3f} s, "
        f"{first} / {second}"
    )


# --- model ------------------------------------------------------------------------------------


def _model_parser(commands: Any) -> None:
    from ._model_files import add_parsers

    p = commands.add_parser(
        "model",
        help="print the model the service uses, or convert models to and from URDF",
        description="Without an action: print the model the service uses. import-urdf and "
        "export-urdf convert model documents to and from URDF files (no service needed).",
    )
    p.add_argument("--json", action="store_true", help="print the model document as JSON")
    _connection_options(p)
    p.set_defaults(run=_run_model)
    add_parsers(p.add_subparsers(dest="model_command", metavar="ACTION"))


def _run_model(args: argparse.Namespace) -> int:
    with _client(args) as client:
        document = client.model()
    if args.json:
        _print_json(msgspec.json.encode(document))
        return EXIT_OK
    print(
        f"model {document.name!r} (units {printable(document.units)}), safety distance "
        f"(least surface gap) {document.safety_distance:g}"
    )
    for index, arm in enumerate(document.arms):
        names = document.joint_names[ARM_JOINTS * index : ARM_JOINTS * (index + 1)]
        print(f"arm {arm.name!r}: base xyz {arm.base.xyz}, rpy {arm.base.rpy}")
        for name, (lo, hi), v in zip(names, arm.position_limits, arm.velocity_limits, strict=True):
            print(f"    {printable(name):<16} [{lo:+.3f}, {hi:+.3f}] rad, {v:.3f} rad/s")
        links = ", ".join(f"{printable(link.name)} r {link.radius:g}" for link in arm.links)
        print(f"    links: {links}")
        if arm.tool:
            print(f"    tool: {', '.join(_shape_line(shape) for shape in arm.tool)}")
    if document.world:
        print(f"world: {', '.join(_shape_line(shape) for shape in document.world)}")
    for first, second in document.allowed_contacts:
        print(f"allowed contact: {printable(first)} / {printable(second)}")
    return EXIT_OK


def _shape_line(shape: Any) -> str:
    """A shape of the model document as ``name (type)``."""
    kind = msgspec.to_builtins(shape).get("type", type(shape).__name__.lower())
    return f"{printable(shape.name)} ({printable(str(kind))})"


# --- replay -----------------------------------------------------------------------------------


def _replay_parser(commands: Any) -> None:
    p = commands.add_parser(
        "replay",
        help="re-plan the requests of a log and compare",
        description="Re-plan every logged request (locally, or --remote "
        "through the running service) and compare with the "
        "logged replies, bit for bit or within --tolerance; "
        "report.timing is excluded. Exits 1 on any difference.",
    )
    p.add_argument("logs", nargs="+", metavar="LOG.mcap", type=Path)
    p.add_argument("--remote", action="store_true", help="replay through the service")
    p.add_argument(
        "--tolerance",
        type=float,
        default=0.0,
        help="largest absolute difference accepted (default 0: bit for bit)",
    )
    p.add_argument("--verbose", "-v", action="store_true", help="list every case")
    _connection_options(p)
    p.set_defaults(run=_run_replay)


def _run_replay(args: argparse.Namespace) -> int:
    from ._replay import replay

    if args.tolerance < 0:
        raise UsageError(f"--tolerance must not be negative, got {args.tolerance}")
    for path in args.logs:
        _require_file(path)
    client = _client(args) if args.remote else None
    status = EXIT_OK
    try:
        for report in replay(args.logs, client=client, tolerance=args.tolerance):
            print(report.summary(args.verbose))
            status = status if report.ok else EXIT_FAILED
    except ValueError as error:
        raise UsageError(str(error)) from error
    finally:
        if client is not None:
            client.close()
    return status


# --- log --------------------------------------------------------------------------------------


def _log_parser(commands: Any) -> None:
    p = commands.add_parser("log", help="inspect or repair service logs")
    sub = p.add_subparsers(dest="log_command", metavar="ACTION", required=True)
    info = sub.add_parser("info", help="summarise logs")
    info.add_argument("logs", nargs="+", metavar="FILE", type=Path)
    info.add_argument("--json", action="store_true", help="print the summaries as JSON")
    info.set_defaults(run=_run_log_info)
    fix = sub.add_parser("recover", help="rewrite a cut-short log into a complete one")
    fix.add_argument("broken", metavar="BROKEN.mcap", type=Path)
    fix.add_argument("fixed", metavar="FIXED.mcap", type=Path)
    fix.set_defaults(run=_run_log_recover)


def _run_log_info(args: argparse.Namespace) -> int:
    from twinarm.log.reader import format_summary, read_log, summarize

    summaries = []
    for path in args.logs:
        _require_file(path)
        summaries.append(summarize(read_log(path)))
    if args.json:
        _print_json(summaries if len(summaries) > 1 else summaries[0])
    else:
        print("\n\n".join(format_summary(summary) for summary in summaries))
    return EXIT_OK


def _run_log_recover(args: argparse.Namespace) -> int:
    from twinarm.log.reader import recover

    _require_file(args.broken)
    if args.fixed.exists():
        raise UsageError(f"{args.fixed} exists; give a new file name")
    result = recover(args.broken, args.fixed)
    state = "was complete" if result.source_complete else f"was cut short ({result.source_error})"
    print(
        f"wrote {printable(str(args.fixed))}: {result.messages} messages recovered; "
        f"{printable(args.broken.name)} {printable(state)}"
    )
    return EXIT_OK


def _require_file(path: Path) -> None:
    if not path.is_file():
        raise UsageError(f"{path}: no such file")


def _read_text(name: str) -> str:
    path = Path(name)
    _require_file(path)
    return path.read_text(encoding="utf-8")


if __name__ == "__main__":
    sys.exit(main())

__all__ = [
    "ENCODING_NAMES",
    "EXIT_FAILED",
    "EXIT_OK",
    "EXIT_UNAVAILABLE",
    "EXIT_USAGE",
    "STRATEGY_NAMES",
    "UsageError",
    "build_parser",
    "format_clearance",
    "format_plan",
    "main",
]
