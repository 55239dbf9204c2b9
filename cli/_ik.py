"""``twinarm ik``: ask the service for the closed-form IK solutions of one pose per arm."""

from __future__ import annotations

import argparse
from typing import Any

import msgspec
from twinarm.clients._client import POSE_NUMBERS, decode_reply, pose_documents
from twinarm.schemas import messages
from twinarm.schemas._codec import codec
from twinarm.schemas.messages import ARM_COUNT, JOINT_COUNT

SHOWN_SOLUTIONS = 5
"""Solutions per arm printed (the least duration first) without ``--json``."""


def add_parser(commands: Any) -> None:
    """Add the ``ik`` subcommand."""
    from .main import ENCODING_NAMES, _connection_options

    p = commands.add_parser(
        "ik",
        help="ask the service for the IK solutions of one pose per arm",
        description="Send an ik request and print, per arm, the solutions within limits "
        "(least straight-line duration from the reference first), their arm angle, branch "
        "and whether they are clear of the arm itself and the world.",
    )
    p.add_argument(
        "--pose",
        type=float,
        nargs=POSE_NUMBERS,
        action="append",
        required=True,
        metavar=("X", "Y", "Z", "QX", "QY", "QZ", "QW"),
        help="a tool-frame pose (world frame, unit quaternion x y z w), once per arm",
    )
    p.add_argument(
        "--reference",
        type=float,
        nargs=JOINT_COUNT,
        metavar="Q",
        help=f"{JOINT_COUNT} reference joints, rad (default all 0)",
    )
    p.add_argument("--id", help="request id, echoed in the reply")
    p.add_argument(
        "--encoding", choices=sorted(ENCODING_NAMES), default="json", help="wire encoding"
    )
    p.add_argument("--json", action="store_true", help="print the reply as JSON")
    _connection_options(p)
    p.set_defaults(run=run_ik)


def ik_request(args: argparse.Namespace) -> dict[str, Any]:
    """The ik request of the command line."""
    from .main import UsageError

    if len(args.pose) != ARM_COUNT:
        raise UsageError(f"give --pose once per arm ({ARM_COUNT} times)")
    request: dict[str, Any] = {"poses": pose_documents(args.pose, "poses")}
    if args.reference is not None:
        request["reference"] = args.reference
    if args.id is not None:
        request["id"] = args.id
    return request


def run_ik(args: argparse.Namespace) -> int:
    """Send the request, print the reply."""
    from .main import ENCODING_NAMES, EXIT_OK, _client, _print_json

    encoding = ENCODING_NAMES[args.encoding]
    request = ik_request(args)  # a usage error before any connection
    with _client(args, encoding) as client:
        raw = client.request("ik", codec(encoding).encode(request))
    reply = decode_reply(raw, messages.IkReply)
    if args.json:
        _print_json(msgspec.json.encode(reply))
    else:
        print(format_ik(reply))
    return EXIT_OK


def format_ik(reply: messages.IkReply) -> str:
    """A readable summary: per arm, the count and the first solutions."""
    lines = []
    for arm in reply.arms:
        clear = sum(solution.clear for solution in arm.solutions)
        lines.append(f"arm {arm.arm!r}: {len(arm.solutions)} solutions, {clear} clear")
        for solution in arm.solutions[:SHOWN_SOLUTIONS]:
            joints = " ".join(f"{v:+.4f}" for v in solution.positions)
            lines.append(
                f"  arm angle {solution.arm_angle:+.4f} branch {solution.branch} "
                f"{'clear' if solution.clear else 'COLLIDES'} {solution.duration:.3f} s: {joints}"
            )
    return "\n".join(lines)


__all__ = [
    "SHOWN_SOLUTIONS",
    "add_parser",
    "format_ik",
    "ik_request",
    "run_ik",
]
