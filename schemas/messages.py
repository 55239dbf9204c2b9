"""The messages of the wire contract (design section 3) as msgspec Structs.

Every float is bounded with ``Meta(ge=..., le=...)``: NaN fails any bound and infinities fail
these ones, so a decoded message holds finite numbers only, in JSON and in MessagePack alike
(msgspec's MessagePack decoder would otherwise accept NaN and inf). Every Struct refuses unknown
fields. Struct constructors do not validate: build messages from untrusted values with
``msgspec.convert`` or by decoding.

Units: joint positions rad, velocities rad/s, accelerations rad/s^2, times s, lengths in the
model's ``units``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Annotated, Any, Literal, TypeAlias

import msgspec
from msgspec import Meta

from ._option_bounds import OPTION_BOUNDS, STRATEGIES

SCHEMA_VERSION = 2
"""Version of this contract; a request may name it, every reply and error carries it. Version 2
made ``safety_distance`` the least surface gap between bodies (version 1: an axis-to-axis
distance between links) and added the collision world (shapes, obstacles, held objects)."""
VERSION_1_REFUSAL = (
    "schema_version 1 is no longer served: its safety_distance was an axis-to-axis distance "
    "between links, version 2's is the least surface gap between bodies (link capsules, tools, "
    "surroundings, obstacles); send schema_version 2 (or none) with a gap"
)
"""The message of the ``INVALID_INPUT`` error for a request that names schema_version 1."""

ARM_COUNT = 2
ARM_JOINTS = 7
JOINT_COUNT = ARM_COUNT * ARM_JOINTS
"""Joints of both arms: the first arm's 7, then the second's. The wire contract's own statement
of the layout (the planner's is ``twinarm.planner._layout``; the contract imports no planner)."""

JOINT_POSITION_BOUND = 100.0
"""Largest |joint position| (rad) the contract admits; the model's limits are checked later."""
FLOAT_BOUND = 1e12
"""Largest |value| of any other float on the wire; only there to refuse NaN and infinities."""
DISTANCE_BOUND = 1e6
"""Largest length (model units) admitted in a request option, and largest |coordinate| of a
shape."""
SHAPE_SIZE_BOUND = 1e4
"""Largest radius or half size (model units) of a shape."""
MAX_OBSTACLES = 256
"""Most obstacles in a plan request."""
MAX_HELD = 8
"""Most shapes held by one arm."""
MAX_LINKS = 16
"""Most link capsules of an arm."""
ANGLE_BOUND = 100.0
"""Largest |roll|, |pitch| or |yaw| (rad) of a box."""
TEXT_LIMIT = 256
"""Longest request id or name, characters."""

Real = Annotated[float, Meta(ge=-FLOAT_BOUND, le=FLOAT_BOUND)]
JointPosition = Annotated[float, Meta(ge=-JOINT_POSITION_BOUND, le=JOINT_POSITION_BOUND)]
Positive = Annotated[float, Meta(gt=0.0, le=FLOAT_BOUND)]
Distance = Annotated[float, Meta(ge=0.0, le=DISTANCE_BOUND)]
Text = Annotated[str, Meta(max_length=TEXT_LIMIT)]
Name = Annotated[str, Meta(min_length=1, max_length=TEXT_LIMIT)]
Vector3 = Annotated[list[Real], Meta(min_length=3, max_length=3)]
Joints = Annotated[list[JointPosition], Meta(min_length=JOINT_COUNT, max_length=JOINT_COUNT)]
JointRow = Annotated[list[Real], Meta(min_length=JOINT_COUNT, max_length=JOINT_COUNT)]
JointNames = Annotated[list[Name], Meta(min_length=JOINT_COUNT, max_length=JOINT_COUNT)]
Version = Annotated[int, Meta(ge=1, le=SCHEMA_VERSION)]
if TYPE_CHECKING:  # built at run time from the generated table, which msgspec reads then
    Strategy: TypeAlias = str
    Method: TypeAlias = str
    SafetyDistance: TypeAlias = float
    VelocityScale: TypeAlias = float
    AccelerationScale: TypeAlias = float
    SamplePeriod: TypeAlias = float
    Budget: TypeAlias = float
    Timeout: TypeAlias = float
else:
    Strategy = Literal[STRATEGIES]
    """The candidates a request may ask for (:data:`~._option_bounds.STRATEGIES`)."""
    Method = Literal[STRATEGIES[1:]]
    """The candidates a plan may come from: the strategies but ``auto``."""

    def _option(name: str) -> Any:
        """The type of plan option ``name``: a float bounded as
        :data:`~._option_bounds.OPTION_BOUNDS` says."""
        bound = OPTION_BOUNDS[name]
        low = {"gt": bound["low"]} if bound["low_open"] else {"ge": bound["low"]}
        what = f"{bound['description']}, in {bound['interval']}"
        return Annotated[float, Meta(**low, le=bound["high"], description=what)]

    SafetyDistance = _option("safety_distance")
    VelocityScale = _option("velocity_scale")
    AccelerationScale = _option("acceleration_scale")
    SamplePeriod = _option("sample_period")
    Budget = _option("budget")
    Timeout = _option("timeout")
HandForearmAngle = Annotated[float, Meta(gt=0.0, le=math.pi)]
"""A least hand-forearm angle, rad, in (0, pi]."""


class _Message(msgspec.Struct, forbid_unknown_fields=True, kw_only=True):
    """Common settings: unknown fields refused, fields passed by name."""


# --- shapes -----------------------------------------------------------------------------------

Coordinate = Annotated[float, Meta(ge=-DISTANCE_BOUND, le=DISTANCE_BOUND)]
Point = Annotated[list[Coordinate], Meta(min_length=3, max_length=3)]
Size = Annotated[float, Meta(gt=0.0, le=SHAPE_SIZE_BOUND)]
Angle = Annotated[float, Meta(ge=-ANGLE_BOUND, le=ANGLE_BOUND)]
ShapeName = Annotated[str, Meta(pattern="^[A-Za-z0-9_.-]{1,64}$")]
"""A shape's name: 1-64 characters of ``[A-Za-z0-9_.-]`` (unique within its list)."""


class Sphere(_Message, tag="sphere", tag_field="type"):
    """A ball: ``center`` (model units) and ``radius``."""

    name: ShapeName
    center: Point
    radius: Size


class Capsule(_Message, tag="capsule", tag_field="type"):
    """The segment ``a``-``b`` swept by a ball of ``radius`` (``a == b`` is a sphere)."""

    name: ShapeName
    a: Point
    b: Point
    radius: Size


class Box(_Message, tag="box", tag_field="type", omit_defaults=True):
    """A box: ``center``, ``half_sizes`` (model units) and fixed-axis roll-pitch-yaw ``rpy``
    (rad, as in URDF: ``R = Rz(yaw) Ry(pitch) Rx(roll)``; default none)."""

    name: ShapeName
    center: Point
    half_sizes: Annotated[list[Size], Meta(min_length=3, max_length=3)]
    rpy: Annotated[list[Angle], Meta(min_length=3, max_length=3)] = msgspec.field(
        default_factory=lambda: [0.0, 0.0, 0.0]
    )


class Plane(_Message, tag="plane", tag_field="type"):
    """A half-space: ``{x : (x - point) . normal <= 0}`` is solid, the normal (nonzero, not
    necessarily unit) points to the free side. Not in tools or held objects."""

    name: ShapeName
    point: Point
    normal: Point


Shape = Sphere | Capsule | Box | Plane
"""Any shape, tagged by ``type``."""
Solid = Sphere | Capsule | Box
"""A shape of a tool or a held object (no half-spaces)."""


# --- request ----------------------------------------------------------------------------------


class PlanOptions(_Message, omit_defaults=True):
    """Options of a plan request; an absent option keeps the planner's default.

    Each number option's bounds, unit, meaning and default are those of
    :data:`~._option_bounds.OPTION_BOUNDS` (the planner's table); ``strategy`` is one of
    :data:`~._option_bounds.STRATEGIES` (default ``auto``: least intervention first).
    """

    safety_distance: SafetyDistance | None = None
    velocity_scale: VelocityScale | None = None
    acceleration_scale: AccelerationScale | None = None
    sample_period: SamplePeriod | None = None
    strategy: Strategy | None = None
    budget: Budget | None = None
    timeout: Timeout | None = None


QUATERNION_NORM_TOLERANCE = 1e-6
"""Largest | |orientation| - 1 | of a pose goal's quaternion (the planner checks it; the planner's
``twinarm.planner._pose_goals.QUATERNION_NORM_TOLERANCE`` is the same)."""
ArmAngle = Annotated[float, Meta(ge=-ANGLE_BOUND, le=ANGLE_BOUND)]
"""An arm angle, rad (the elbow's angle about the shoulder-wrist axis)."""
Quaternion = Annotated[list[Real], Meta(min_length=4, max_length=4)]
"""A rotation as a unit quaternion ``[x, y, z, w]`` (the ROS order)."""
Branch = Annotated[list[Annotated[int, Meta(ge=-1, le=1)]], Meta(min_length=3, max_length=3)]
"""The IK branch of an S-R-S arm: the signs (+1 or -1) of sin(theta) of joints 2, 4 and 6."""


class PoseGoal(_Message, omit_defaults=True):
    """Where one arm's tool frame is to go (the flange, or the arm's ``tool_frame`` of the model).

    Attributes:
        position: the tool frame's origin, world frame, model units.
        orientation: its rotation in the world frame, unit quaternion ``[x, y, z, w]`` (norm
            within 1e-6 of 1).
        arm_angle: optional arm angle, rad, that pins the elbow; absent: the planner chooses.
    """

    position: Point
    orientation: Quaternion
    arm_angle: ArmAngle | None = None


PoseGoals = Annotated[list[PoseGoal], Meta(min_length=ARM_COUNT, max_length=ARM_COUNT)]
"""One pose per arm, in arm order."""


class PlanRequest(_Message, omit_defaults=True, kw_only=True):
    """A query on ``<ns>/plan``.

    Attributes:
        id: optional caller's id, echoed in the reply or error.
        start: 14 joint positions, rad, in the model's ``joint_names`` order.
        goal: 14 joint positions, rad, same order; exactly one of ``goal`` and ``goal_poses``.
        goal_poses: one :class:`PoseGoal` per arm (arm order): the planner chooses the goal
            configuration (closed-form IK, least straight-line duration, clear).
        options: optional :class:`PlanOptions`.
        obstacles: at most 256 shapes, world frame, names unique (ids ``obstacle.<name>``).
        held: absent, or exactly 2 lists (first arm, second arm) of at most 8 shapes each (no
            planes) held in the hand, in the arm's flange frame (ids ``<arm>.held.<name>``).
        schema_version: the contract version the caller speaks (default: this one; 1 is
            refused).
    """

    id: Text | None = None
    start: Joints
    goal: Joints | msgspec.UnsetType = msgspec.UNSET
    goal_poses: PoseGoals | msgspec.UnsetType = msgspec.UNSET
    options: PlanOptions | None = None
    obstacles: Annotated[list[Shape], Meta(max_length=MAX_OBSTACLES)] = []
    held: (
        Annotated[
            list[Annotated[list[Solid], Meta(max_length=MAX_HELD)]],
            Meta(min_length=ARM_COUNT, max_length=ARM_COUNT),
        ]
        | None
    ) = None
    schema_version: Version = SCHEMA_VERSION

    def __post_init__(self) -> None:
        """Exactly one of ``goal`` and ``goal_poses`` (msgspec reports this as a
        ``ValidationError`` of decoding)."""
        if self.goal is msgspec.UNSET and self.goal_poses is msgspec.UNSET:
            raise ValueError("Object missing required field `goal` (or `goal_poses`) - at `$`")
        if self.goal is not msgspec.UNSET and self.goal_poses is not msgspec.UNSET:
            raise ValueError(
                "give exactly one of `goal` (14 joints) and `goal_poses` (one pose per arm), "
                "not both - at `$.goal_poses`"
            )


# --- reply ------------------------------------------------------------------------------------


class Trajectory(_Message):
    """The time-parameterised joint trajectory of both arms, N samples.

    Attributes:
        joint_names: 14 names, the model's order.
        time_from_start: shape (N,), s.
        positions: shape (N, 14), rad.
        velocities: shape (N, 14), rad/s.
        accelerations: shape (N, 14), rad/s^2.
    """

    joint_names: JointNames
    time_from_start: list[Real]
    positions: list[JointRow]
    velocities: list[JointRow]
    accelerations: list[JointRow]


class Waypoint(_Message):
    """An intermediate point of one arm's wrist path.

    Attributes:
        path_parameter: the paper's conditional time t in [0, 1].
        time: s from the start.
        wrist, elbow, hand: points in the world frame, model units.
    """

    path_parameter: Real
    time: Real
    wrist: Vector3
    elbow: Vector3
    hand: Vector3


ClearanceKind = Literal["arm_arm", "world", "self"]
"""Arm against arm, against the surroundings and obstacles, an arm against itself."""


class Clearance(_Message):
    """The closest approach of one kind of pair of bodies.

    Attributes:
        kind: ``arm_arm``, ``world`` or ``self``.
        gap: least surface gap, model units (negative when overlapping).
        time: s from the start where it occurs.
        bodies: the two bodies' ids (e.g. ``left.forearm``, ``obstacle.box``).
        points: the two closest points, world frame, model units.
    """

    kind: ClearanceKind
    gap: Real
    time: Real
    bodies: Annotated[list[Name], Meta(min_length=2, max_length=2)]
    points: Annotated[list[Vector3], Meta(min_length=2, max_length=2)]


class Timing(_Message):
    """Wall-clock planning time, s: the only non-deterministic part of a reply."""

    total: Real
    stages: dict[Name, Real] = {}


class Attempt(_Message, omit_defaults=True):
    """One candidate tried for a plan.

    Attributes:
        method: the candidate.
        outcome: ``VERIFIED``, or the error code that refused it.
        message: what refused it (absent when verified).
        duration: s, of the verified motion (absent when refused).
    """

    method: Method
    outcome: Annotated[str, Meta(pattern="^[A-Z][A-Z_]*$")]
    message: str = ""
    duration: Real | None = None


class PoseGoalChoice(_Message):
    """The goal configuration chosen for one arm's pose goal.

    Attributes:
        arm_angle: the chosen arm angle, rad.
        branch: the chosen IK branch (signs of sin(theta) of joints 2, 4, 6).
        position_error: distance of the reached tool frame from the goal's, model units.
        angle_error: rotation angle between the reached and the goal orientation, rad.
        solutions: IK solutions within limits considered for the arm.
        checked: of those, the ones checked for clearance (the solutions of the pairs ranked
            up to the chosen one; the others could not have been quicker).
    """

    arm_angle: Real
    branch: Branch
    position_error: Real
    angle_error: Real
    solutions: Annotated[int, Meta(ge=0)]
    checked: Annotated[int, Meta(ge=0)]


class Report(_Message, omit_defaults=True):
    """How the plan was made and what it guarantees (see the planner's ``Report``).

    ``clearance`` is the least gap of all kinds, ``clearances`` the least of each kind that has
    a checked pair (``arm_arm``, ``world``, ``self``, in that order); ``safety_distance`` the
    gap kept. ``method`` is the candidate returned and ``tried`` every candidate tried, in
    order.
    """

    clearance: Clearance
    clearances: Annotated[list[Clearance], Meta(max_length=3)]
    safety_distance: Real
    intermediate_points: Annotated[
        list[list[Waypoint]], Meta(min_length=ARM_COUNT, max_length=ARM_COUNT)
    ]
    pushes: Annotated[int, Meta(ge=0)]
    push_distance: Real
    duration: Real
    goal_transition: Annotated[list[bool], Meta(min_length=ARM_COUNT, max_length=ARM_COUNT)]
    arm_angle_adjusted: Annotated[list[bool], Meta(min_length=ARM_COUNT, max_length=ARM_COUNT)]
    planner_version: Name
    timing: Timing
    method: Method
    tried: list[Attempt]
    goal_poses: (
        Annotated[list[PoseGoalChoice], Meta(min_length=ARM_COUNT, max_length=ARM_COUNT)]
        | msgspec.UnsetType
    ) = msgspec.UNSET
    """Per arm, the goal configuration chosen for ``goal_poses`` (absent for a joint goal)."""


class PlanReply(_Message, kw_only=True):
    """The reply to a plan request.

    Attributes:
        schema_version: the contract version of this reply.
        id: the request's id (``None`` if it had none).
        trajectory: the :class:`Trajectory`.
        report: the :class:`Report`.
    """

    schema_version: Version = SCHEMA_VERSION
    id: Text | None = None
    trajectory: Trajectory
    report: Report


# --- inverse kinematics query -----------------------------------------------------------------


class IkRequest(_Message, omit_defaults=True, kw_only=True):
    """A query on ``<ns>/ik``: the closed-form IK solutions of one pose per arm.

    Attributes:
        id: optional caller's id, echoed in the reply or error.
        poses: one :class:`PoseGoal` per arm, in arm order.
        reference: optional 14 joint positions, rad: each solution's joints are taken within a
            turn of it and the solutions are sorted by their straight-line duration from it
            (default: every joint at 0, clipped to its limits).
        schema_version: the contract version the caller speaks.
    """

    id: Text | None = None
    poses: PoseGoals
    reference: Joints | None = None
    schema_version: Version = SCHEMA_VERSION


class IkSolution(_Message):
    """One IK solution of one arm.

    Attributes:
        positions: the arm's 7 joint positions, rad.
        arm_angle: its arm angle, rad.
        branch: its IK branch (signs of sin(theta) of joints 2, 4, 6).
        clear: whether it keeps the model's safety distance to the arm itself and the world.
        duration: s, of the time-optimal straight joint line from the reference (this arm).
    """

    positions: Annotated[list[Real], Meta(min_length=ARM_JOINTS, max_length=ARM_JOINTS)]
    arm_angle: Real
    branch: Branch
    clear: bool
    duration: Real


class IkArm(_Message):
    """The IK solutions of one arm, within the joint and hand limits, least duration first.

    Attributes:
        arm: the arm's name.
        solutions: the solutions.
    """

    arm: Name
    solutions: list[IkSolution]


class IkReply(_Message, kw_only=True):
    """The reply to an IK request: per arm, its solutions.

    Attributes:
        schema_version: the contract version of this reply.
        id: the request's id (``None`` if it had none).
        arms: per arm (arm order), its :class:`IkArm`.
    """

    schema_version: Version = SCHEMA_VERSION
    id: Text | None = None
    arms: Annotated[list[IkArm], Meta(min_length=ARM_COUNT, max_length=ARM_COUNT)]


class ErrorReply(_Message, kw_only=True):
    """A Zenoh error reply.

    Attributes:
        schema_version: the contract version of this error.
        id: the request's id when it could be read, else ``None``.
        code: a stable upper-case word (see the README's contract section).
        message: what is wrong and where (which field, which joint).
        detail: machine-readable detail (JSON-compatible values).
    """

    schema_version: Version = SCHEMA_VERSION
    id: Text | None = None
    code: Annotated[str, Meta(pattern="^[A-Z][A-Z_]*$")]
    message: str
    detail: dict[str, Any] = {}


# --- model document ---------------------------------------------------------------------------


class Base(_Message):
    """Pose of an arm's base: ``xyz`` (model units) and fixed-axis ``rpy`` (rad), as in URDF."""

    xyz: Vector3
    rpy: Vector3


class ToolFrame(_Message):
    """An arm's tool frame in its flange frame: ``xyz`` (model units) and fixed-axis ``rpy``
    (rad)."""

    xyz: Point
    rpy: Annotated[list[Angle], Meta(min_length=3, max_length=3)]


DhRow = Annotated[list[Real], Meta(min_length=4, max_length=4)]
Limits = Annotated[list[Real], Meta(min_length=2, max_length=2)]


class LinkEnd(_Message, omit_defaults=True):
    """One end of a link capsule: a point at offset ``xyz`` (model units) in ``frame`` (0 the
    arm's base frame, k the frame after DH row k, 7 the flange)."""

    frame: Annotated[int, Meta(ge=0, le=ARM_JOINTS)]
    xyz: Point = msgspec.field(default_factory=lambda: [0.0, 0.0, 0.0])


class Link(_Message):
    """A capsule of an arm's chain: the segment ``start``-``end`` swept by ``radius``."""

    name: Annotated[str, Meta(pattern="^[A-Za-z0-9_]+$", max_length=64)]
    start: LinkEnd
    end: LinkEnd
    radius: Size


class Arm(_Message, omit_defaults=True):
    """One S-R-S arm of the model document.

    Attributes:
        name: the arm's name.
        base: the base pose.
        dh: 7 standard DH rows ``[a, alpha, d, theta_offset]``.
        position_limits: 7 ``[lo, hi]`` pairs, rad.
        velocity_limits: 7 values, rad/s.
        acceleration_limits: 7 values, rad/s^2.
        links: 1-16 capsules along the chain (ids ``<arm>.<name>``).
        tool: shapes fixed to the flange, flange frame, no planes (ids ``<arm>.tool.<name>``).
        tool_frame: the frame a pose goal places, in the flange frame; absent: the flange.
        min_hand_forearm_angle: least angle between forearm and hand, rad, in (0, pi] (pi minus
            the angle between the elbow->wrist and wrist->hand-end directions); absent: no
            limit beyond the joint limits (``UNSET``, never null).
    """

    name: Name
    base: Base
    dh: Annotated[list[DhRow], Meta(min_length=ARM_JOINTS, max_length=ARM_JOINTS)]
    position_limits: Annotated[list[Limits], Meta(min_length=ARM_JOINTS, max_length=ARM_JOINTS)]
    velocity_limits: Annotated[list[Positive], Meta(min_length=ARM_JOINTS, max_length=ARM_JOINTS)]
    acceleration_limits: Annotated[
        list[Positive], Meta(min_length=ARM_JOINTS, max_length=ARM_JOINTS)
    ]
    links: Annotated[list[Link], Meta(min_length=1, max_length=MAX_LINKS)]
    tool: Annotated[list[Solid], Meta(max_length=16)] = []
    tool_frame: ToolFrame | msgspec.UnsetType = msgspec.UNSET
    min_hand_forearm_angle: HandForearmAngle | msgspec.UnsetType = msgspec.UNSET


BodyPair = Annotated[list[Name], Meta(min_length=2, max_length=2)]


class ModelDocument(_Message):
    """The robot model document (design section 3), also what ``<ns>/model`` returns.

    ``safety_distance`` is the least surface gap (model units, >= 0); ``world`` the robot's
    surroundings (world frame, ids ``world.<name>``); ``allowed_contacts`` pairs of body ids that
    are never checked (parts that touch by design)."""

    name: Name
    units: Name
    safety_distance: Distance
    joint_names: JointNames
    arms: Annotated[list[Arm], Meta(min_length=ARM_COUNT, max_length=ARM_COUNT)]
    world: Annotated[list[Shape], Meta(max_length=MAX_OBSTACLES)] = []
    allowed_contacts: list[BodyPair] = []


MESSAGES: dict[str, type[msgspec.Struct]] = {
    "plan_request": PlanRequest,
    "plan_reply": PlanReply,
    "error_reply": ErrorReply,
    "model": ModelDocument,
    "ik_request": IkRequest,
    "ik_reply": IkReply,
}
"""Each message of the contract by the stem of its JSON Schema file."""

__all__ = [
    "ANGLE_BOUND",
    "ARM_COUNT",
    "ARM_JOINTS",
    "DISTANCE_BOUND",
    "FLOAT_BOUND",
    "JOINT_COUNT",
    "JOINT_POSITION_BOUND",
    "MAX_HELD",
    "MAX_LINKS",
    "MAX_OBSTACLES",
    "MESSAGES",
    "SCHEMA_VERSION",
    "SHAPE_SIZE_BOUND",
    "TEXT_LIMIT",
    "VERSION_1_REFUSAL",
    "Angle",
    "Arm",
    "Attempt",
    "Base",
    "BodyPair",
    "Box",
    "Budget",
    "Capsule",
    "Clearance",
    "ClearanceKind",
    "Coordinate",
    "DhRow",
    "Distance",
    "ErrorReply",
    "HandForearmAngle",
    "JointNames",
    "JointPosition",
    "JointRow",
    "Joints",
    "Limits",
    "Link",
    "LinkEnd",
    "Method",
    "ModelDocument",
    "Name",
    "PlanOptions",
    "PlanReply",
    "PlanRequest",
    "Plane",
    "Point",
    "Positive",
    "Real",
    "Report",
    "SamplePeriod",
    "Shape",
    "ShapeName",
    "Size",
    "Solid",
    "Sphere",
    "Strategy",
    "Text",
    "Timeout",
    "Timing",
    "Trajectory",
    "Vector3",
    "Version",
    "Waypoint",
]
