"""The Python client SDK: :class:`PlannerClient` asks a twinarm service for plans over Zenoh.

    with PlannerClient() as client:                      # loopback, namespace "twinarm"
        result = client.plan(start, goal, velocity_scale=0.5)
        result.positions                                 # shape (N, 14), rad

Several service instances may serve one namespace (``twinarm.service._server``). The client
watches their liveliness tokens (``twinarm.clients._instances``) and sends each query to the
own key of one of them, in turn (round robin over their session ids, sorted). If that instance
goes (its token is dropped, or Zenoh ends the query unanswered: within milliseconds when its
process dies) or does not answer within the timeout, the query is sent to the next one not
tried yet: a plan is deterministic and has no side effect but a log record, so asking twice is
safe. With no instance seen (yet), the query goes to the shared key ``<ns>/<kind>``, which one
instance answers.

Errors come back as :class:`PlannerError` carrying the service's stable ``code``; no reply
(Zenoh returns none at all, at once, when nobody serves the key or when access control denies
the query) or no reply within the timeout (a stalled or overloaded service) raises
:class:`ServiceUnavailable`, whose message says which of these most likely happened; so does
a session that cannot be opened (nothing listening, a refused user/password or TLS
certificate). numpy is imported only when a plan is returned, and the planner never is.

Anyone whom access control lets declare a queryable or a liveliness token under the namespace
can pose as an instance. Given ``trusted_instances`` (the session ids the operator gave the
instances, Zenoh's ``id`` setting), the client uses only the instances with those ids and
accepts only replies whose replier is one of them; it ignores every other reply, and says how
many it ignored, and from whom, when no trusted reply comes (docs/security.md).
"""

from __future__ import annotations

import itertools
import queue
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar, cast

import msgspec
import zenoh
from twinarm.clients._instances import GONE, Instances
from twinarm.clients._session import InvalidEndpoint, client_config, zenoh_reason
from twinarm.clients._shapes import Shape, shape_documents
from twinarm.schemas import codes, messages
from twinarm.schemas._codec import (
    ENCODINGS,
    JSON,
    JSON_ALIASES,
    MSGPACK,
    MSGPACK_ALIASES,
    codec,
    resolve_encoding,
)
from twinarm.schemas._keys import SESSION_ID, instances_selector, own_key, shared_key

T = TypeVar("T", bound=msgspec.Struct)
"""A reply's Struct type."""

if TYPE_CHECKING:
    import numpy as np

DEFAULT_NAMESPACE = "twinarm"
SDK_SCHEMA_VERSION = 2
"""The contract version this SDK speaks, sent in every plan request: version 2's
``safety_distance`` is a surface gap between bodies (version 1's was an axis distance), and its
report names the two bodies of each closest approach."""
DEFAULT_TIMEOUT_S = 5.0
"""Seconds a query waits for its reply before the service is deemed unavailable."""
ZENOH_TIMEOUT_PAYLOAD = b"Timeout"
"""Payload of the error reply Zenoh itself gives a query whose timeout passed (without a JSON
or MessagePack encoding, unlike every error reply of the service)."""
REPLY_WAIT_MARGIN_S = 1.0
"""Seconds a query waits for Zenoh's own timeout reply beyond the timeout before it gives up
on the instance by itself."""
_FINAL = object()
"""Put into a query's queue when Zenoh ends the query (after its replies, if any)."""
_TIMED_OUT = object()
"""An attempt at one instance that got no reply within the timeout."""
_IGNORED = object()
"""A reply from a replier that is not among the trusted instances."""
MAX_ENCODING_BYTES = 255
"""Longest encoding text, UTF-8 bytes, that the client sends. Zenoh writes an encoding's schema
(the text after a known MIME type's ``;``, or all of an unknown one) with a one-byte length and
zenoh-python panics (``DidntWrite``) on a longer one instead of raising."""


class PlannerError(Exception):
    """An error reply from the service, or a client-side failure.

    Attributes:
        code: the stable code (``twinarm.schemas.codes``).
        message: what is wrong and where.
        detail: machine-readable detail.
        request_id: the request's id, if any.
    """

    def __init__(
        self,
        code: str,
        message: str,
        detail: dict[str, Any] | None = None,
        request_id: str | None = None,
    ) -> None:
        super().__init__(f"{code}: {message}")
        self.code = code
        self.message = message
        self.detail: dict[str, Any] = dict(detail or {})
        self.request_id = request_id


class ServiceUnavailable(PlannerError):  # noqa: N818 - the name says what happened
    """No planning service answered within the timeout (code ``UNAVAILABLE``)."""

    def __init__(self, message: str) -> None:
        super().__init__(codes.UNAVAILABLE, message)


@dataclass(frozen=True)
class RawReply:
    """A reply as it came off the wire: ``ok`` (False for an error reply), bytes, MIME type."""

    ok: bool
    payload: bytes
    encoding: str


@dataclass(frozen=True, eq=False)
class PlanResult:
    """A plan as numpy arrays, with its report.

    Attributes:
        id: the request's id.
        joint_names: 14 names.
        time_from_start: shape (N,), s.
        positions: shape (N, 14), rad.
        velocities: shape (N, 14), rad/s.
        accelerations: shape (N, 14), rad/s^2.
        report: the plan's :class:`~twinarm.schemas.messages.Report`: ``clearance`` (the
            least surface gap of all kinds: ``gap``, ``time``, ``bodies``, ``points``,
            ``kind``), ``clearances`` (one per kind checked), waypoints, method...
    """

    id: str | None
    joint_names: tuple[str, ...]
    time_from_start: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    report: messages.Report = field(repr=False)

    @property
    def duration(self) -> float:
        """Duration of the trajectory, s."""
        return float(self.time_from_start[-1])

    @property
    def gap(self) -> float:
        """The least surface gap between any two checked bodies over the motion, model units
        (negative would be an overlap; a verified plan keeps it >= ``report.safety_distance``)."""
        return float(self.report.clearance.gap)

    @property
    def clearances(self) -> dict[str, messages.Clearance]:
        """The closest approach of each kind checked, by kind: ``arm_arm`` (always), ``world``
        (with surroundings or obstacles), ``self`` (when the model has self pairs), in that
        order."""
        return {clearance.kind: clearance for clearance in self.report.clearances}

    @classmethod
    def from_reply(cls, reply: messages.PlanReply) -> PlanResult:
        """Convert a decoded reply (lists) to arrays."""
        import numpy as np

        trajectory = reply.trajectory
        width = len(trajectory.joint_names)

        def rows(values: list[list[float]]) -> np.ndarray:
            return np.array(values, dtype=float).reshape(len(values), width)

        return cls(
            id=reply.id,
            joint_names=tuple(trajectory.joint_names),
            time_from_start=np.array(trajectory.time_from_start, dtype=float),
            positions=rows(trajectory.positions),
            velocities=rows(trajectory.velocities),
            accelerations=rows(trajectory.accelerations),
            report=reply.report,
        )

    @classmethod
    def from_msgpack(cls, payload: bytes) -> PlanResult | None:
        """Read a MessagePack reply whose arrays are plain float64 rows straight into numpy;
        ``None`` if it is laid out otherwise or breaks the contract (decode it generically)."""
        import numpy as np
        from twinarm.schemas._arrays import decode_msgpack_floats

        try:
            reply = msgspec.msgpack.decode(payload, type=_RawPlanReply)
        except msgspec.DecodeError:
            return None
        trajectory = reply.trajectory
        width = len(trajectory.joint_names)
        arrays = [decode_msgpack_floats(bytes(trajectory.time_from_start))] + [
            decode_msgpack_floats(bytes(raw), width)
            for raw in (trajectory.positions, trajectory.velocities, trajectory.accelerations)
        ]
        for array in arrays:
            if array is None or not (np.abs(array) <= messages.FLOAT_BOUND).all():
                return None  # NaN fails the comparison too
        times, positions, velocities, accelerations = cast("list[np.ndarray]", arrays)
        return cls(
            id=reply.id,
            joint_names=tuple(trajectory.joint_names),
            time_from_start=times,
            positions=positions,
            velocities=velocities,
            accelerations=accelerations,
            report=reply.report,
        )


class _RawTrajectory(msgspec.Struct, forbid_unknown_fields=True):
    """A trajectory whose arrays are left encoded (see :meth:`PlanResult.from_msgpack`)."""

    joint_names: messages.JointNames
    time_from_start: msgspec.Raw
    positions: msgspec.Raw
    velocities: msgspec.Raw
    accelerations: msgspec.Raw


class _RawPlanReply(msgspec.Struct, forbid_unknown_fields=True, kw_only=True):
    """A plan reply with a :class:`_RawTrajectory`."""

    schema_version: messages.Version = messages.SCHEMA_VERSION
    id: messages.Text | None = None
    trajectory: _RawTrajectory
    report: messages.Report


class PlannerClient:
    """A client of one twinarm service namespace (a context manager).

    Args:
        config: a Zenoh configuration; ``None`` builds a client one from ``connect`` /
            ``config_file`` (loopback, no multicast scouting, by default).
        session: an open Zenoh session to use instead (left open at :meth:`close`).
        connect: endpoints to connect to (default ``tcp/127.0.0.1:7447``).
        config_file: a Zenoh configuration file (TLS, authentication, routers).
        namespace: the service's namespace.
        timeout: seconds to wait for a reply.
        encoding: ``application/msgpack`` (default, faster) or ``application/json``.
        trusted_instances: the Zenoh session ids of the service instances to trust (each
            instance's ``id`` in its Zenoh configuration); ``None`` trusts every instance seen.
            With them, only those instances are asked and only their replies are accepted.

    Raises:
        ServiceUnavailable: if the session cannot be opened (nothing listens at ``connect``).
        InvalidEndpoint: if an endpoint of ``connect`` is malformed (a ``ValueError``).
    """

    def __init__(
        self,
        config: zenoh.Config | None = None,
        *,
        session: zenoh.Session | None = None,
        connect: Sequence[str] | None = None,
        config_file: str | Path | None = None,
        namespace: str = DEFAULT_NAMESPACE,
        timeout: float = DEFAULT_TIMEOUT_S,
        encoding: str = MSGPACK,
        trusted_instances: Sequence[str] | None = None,
    ) -> None:
        if encoding not in ENCODINGS:
            raise ValueError(f"encoding must be one of {list(ENCODINGS)}, got {encoding!r}")
        if not timeout > 0:
            raise ValueError(f"timeout must be positive, got {timeout!r}")
        self.namespace = namespace
        self.timeout = float(timeout)
        self.encoding = encoding
        self.trusted_instances = _session_ids(trusted_instances)
        """The trusted instances' session ids, or ``None``: every instance is trusted."""
        self._owns_session = session is None
        if session is None:
            settings = config or client_config(config_file, connect)
            try:
                session = zenoh.open(settings)
            except zenoh.ZError as error:
                reason = zenoh_reason(error).rstrip("!.")
                raise ServiceUnavailable(
                    f"cannot reach a Zenoh peer for the planning service: {reason}. Most "
                    f"likely nothing listens at {_endpoints(settings)}"
                    f"{_security_hint(config_file, config is not None)}"
                ) from error
        self._session = session
        self._zenoh_encoding = zenoh.Encoding(encoding)
        self._turn = itertools.count()
        if self.trusted_instances is None:
            self._query_options: dict[str, Any] = {}
        else:  # every queryable gets the query: an untrusted one cannot take it from a trusted one
            self._query_options = {
                "target": zenoh.QueryTarget.ALL,
                "consolidation": zenoh.ConsolidationMode.NONE,
            }
        try:
            self._instances = Instances(session, namespace, self.trusted_instances)
        except BaseException:
            self.close()
            raise

    @property
    def instances(self) -> list[str]:
        """The session ids of the (trusted) service instances seen up under the namespace,
        sorted."""
        return self._instances.up()

    @property
    def untrusted_instances(self) -> list[str]:
        """The session ids of the instance tokens seen up that are not trusted, sorted (always
        empty without ``trusted_instances``)."""
        return self._instances.untrusted()

    # --- the two queries ----------------------------------------------------------------------

    def plan(
        self,
        start: Sequence[float],
        goal: Sequence[float] | None = None,
        *,
        goal_poses: Sequence[Any] | None = None,
        id: str | None = None,
        safety_distance: float | None = None,
        velocity_scale: float | None = None,
        acceleration_scale: float | None = None,
        sample_period: float | None = None,
        strategy: str | None = None,
        budget: float | None = None,
        obstacles: Iterable[Shape | Mapping[str, Any]] | None = None,
        held: Sequence[Iterable[Shape | Mapping[str, Any]]] | None = None,
    ) -> PlanResult:
        """Plan from ``start`` to ``goal`` (14 joint positions each, rad), or to ``goal_poses``.

        ``goal_poses`` (instead of ``goal``): one pose of each arm's tool frame, arm order, world
        frame, each a ``(position, quaternion)`` pair (3 numbers, model units; ``[x, y, z, w]``
        unit quaternion), 7 numbers ``[x, y, z, qx, qy, qz, qw]``, or a mapping ``{"position",
        "orientation", "arm_angle"?}``; the service chooses the goal configuration (the
        report's ``goal_poses`` says which).

        Options left ``None`` keep the service's defaults. The number options mean, and are
        bounded, as :data:`twinarm.schemas._option_bounds.OPTION_BOUNDS` (the planner's table)
        says (``safety_distance``: the least surface gap to keep between any two checked
        bodies); ``strategy`` names the candidates to try, one of
        :data:`twinarm.schemas._option_bounds.STRATEGIES`.

        ``obstacles``: shapes in the model's world frame (at most 256, unique names; helpers of
        :mod:`twinarm.clients._shapes` or mappings of the contract's form), checked against every
        body of both arms; their ids are ``obstacle.<name>``. ``held``: per arm (first, then
        second) the shapes held in the hand, in that arm's flange frame (at most 8 each, no
        planes), which move with it; ids ``<arm>.held.<name>``.

        Raises :class:`PlannerError` with the service's code (``INVALID_INPUT`` naming the
        field path for a malformed shape, ``IN_COLLISION`` for a start or goal closer than the
        safety distance), or :class:`ServiceUnavailable`; ``TypeError`` for an obstacle or held
        entry that is neither a shape helper nor a mapping.
        """
        options: dict[str, Any] = {
            name: float(value)
            for name, value in (
                ("safety_distance", safety_distance),
                ("velocity_scale", velocity_scale),
                ("acceleration_scale", acceleration_scale),
                ("sample_period", sample_period),
                ("budget", budget),
            )
            if value is not None
        }
        if strategy is not None:
            options["strategy"] = str(strategy)
        request: dict[str, Any] = {"schema_version": SDK_SCHEMA_VERSION, "start": _floats(start)}
        if goal is not None:
            request["goal"] = _floats(goal)
        if goal_poses is not None:
            request["goal_poses"] = pose_documents(goal_poses, "goal_poses")
        if id is not None:
            request["id"] = id
        if options:
            request["options"] = options
        if obstacles is not None:
            request["obstacles"] = shape_documents(obstacles, "obstacles")
        if held is not None:
            request["held"] = _held_documents(held)
        raw = self.request("plan", codec(self.encoding).encode(request))
        if raw.ok and raw.encoding == MSGPACK:
            fast = PlanResult.from_msgpack(raw.payload)
            if fast is not None:
                return fast
        return PlanResult.from_reply(decode_reply(raw, messages.PlanReply))

    def ik(
        self,
        poses: Sequence[Any],
        reference: Sequence[float] | None = None,
        *,
        id: str | None = None,
    ) -> messages.IkReply:
        """The closed-form IK solutions of one tool-frame pose per arm (``poses`` as
        :meth:`plan`'s ``goal_poses``): per arm (``reply.arms[i].solutions``), within its
        limits, least straight-line duration from ``reference`` (14 joints, rad; default all
        0) first, each with ``positions`` (7, rad), ``arm_angle``, ``branch`` and ``clear``
        (of the arm itself and the world at the model's safety distance).

        Raises :class:`PlannerError` (``INVALID_INPUT`` naming the field, ``UNREACHABLE``,
        ``NO_SOLUTION_WITHIN_LIMITS``) or :class:`ServiceUnavailable`.
        """
        request: dict[str, Any] = {
            "schema_version": SDK_SCHEMA_VERSION,
            "poses": pose_documents(poses, "poses"),
        }
        if reference is not None:
            request["reference"] = _floats(reference)
        if id is not None:
            request["id"] = id
        raw = self.request("ik", codec(self.encoding).encode(request))
        return decode_reply(raw, messages.IkReply)

    def model(self) -> messages.ModelDocument:
        """The robot model document the service uses."""
        return decode_reply(self.request("model", b""), messages.ModelDocument)

    def request(self, kind: str, payload: bytes, encoding: str | None = None) -> RawReply:
        """Send ``payload`` as is to ``<ns>/<kind>`` (to one instance's own key
        ``<ns>/<kind>/<zid>`` when instances are seen) and return the first reply undecoded.

        ``encoding`` is a MIME type (default: the client's) of at most
        :data:`MAX_ENCODING_BYTES` bytes, else ``ValueError``. An instance that goes or does
        not answer within the timeout is replaced by the next one. Raises
        :class:`ServiceUnavailable` when no (trusted) instance answers.
        """
        zenoh_encoding = self._zenoh_encoding if encoding is None else _zenoh_encoding(encoding)
        ignored: list[str] = []
        tried: set[str] = set()
        while (zid := self._next_instance(tried)) is not None:
            tried.add(zid)
            answer = self._ask_instance(kind, zid, payload, zenoh_encoding, ignored)
            if isinstance(answer, RawReply):
                return answer
            if answer is _TIMED_OUT and self._next_instance(tried) is None:
                raise self._timeout(shared_key(self.namespace, kind), ignored)
        return self._ask_shared(kind, payload, zenoh_encoding, ignored)

    def _next_instance(self, tried: set[str]) -> str | None:
        """The instance to ask next, in turn among those up and not tried; ``None``: none."""
        left = [zid for zid in self._instances.up() if zid not in tried]
        return left[next(self._turn) % len(left)] if left else None

    def _ask_instance(
        self,
        kind: str,
        zid: str,
        payload: bytes,
        zenoh_encoding: zenoh.Encoding,
        ignored: list[str],
    ) -> RawReply | object:
        """Ask instance ``zid``: its reply, :data:`GONE` if it went before answering, or
        :data:`_TIMED_OUT`. Untrusted repliers' ids are appended to ``ignored``."""
        answers: queue.SimpleQueue[Any] = queue.SimpleQueue()
        if not self._instances.watch(zid, answers):
            return GONE
        try:
            self._session.get(
                own_key(self.namespace, kind, zid),
                zenoh.handlers.Callback(answers.put, lambda: answers.put(_FINAL), indirect=False),
                payload=payload or None,
                encoding=zenoh_encoding,
                timeout=self.timeout,
                **self._query_options,
            )
            deadline = time.monotonic() + self.timeout + REPLY_WAIT_MARGIN_S
            while True:
                try:
                    answer = answers.get(timeout=max(0.0, deadline - time.monotonic()))
                except queue.Empty:
                    return _TIMED_OUT
                if answer is _FINAL or answer is GONE:
                    return GONE
                verdict = self._accept(answer, ignored)
                if verdict is not _IGNORED:
                    return verdict
        finally:
            self._instances.unwatch(zid, answers)

    def _accept(self, reply: zenoh.Reply, ignored: list[str]) -> RawReply | object:
        """``reply`` as a :class:`RawReply`; :data:`_TIMED_OUT` for Zenoh's own timeout;
        :data:`_IGNORED` (its replier's id appended to ``ignored``) if its replier is not
        trusted."""
        raw = _raw(reply)
        if self.trusted_instances is not None:
            replier = reply.replier_id
            if replier is None and raw is not None:  # only Zenoh's own timeout has no replier
                ignored.append("an unnamed replier")
                return _IGNORED
            if replier is not None and str(replier.zid) not in self.trusted_instances:
                ignored.append(str(replier.zid))
                return _IGNORED
        return _TIMED_OUT if raw is None else raw

    def _timeout(self, key: str, ignored: list[str]) -> ServiceUnavailable:
        return ServiceUnavailable(
            f"no reply from {key} within the timeout of {self.timeout:g} s: a service "
            "serves this key but did not answer in time (it is stalled, overloaded, or "
            f"planning for longer than the timeout){self._untrusted_note(ignored)}"
        )

    def _untrusted_note(self, ignored: list[str]) -> str:
        """What the client left aside as untrusted, for an error message ('' if nothing)."""
        notes = []
        if ignored:
            notes.append(
                f"{len(ignored)} repl{'y' if len(ignored) == 1 else 'ies'} ignored from "
                f"sessions not in trusted_instances: {', '.join(sorted(set(ignored)))}"
            )
        untrusted = self._instances.untrusted()
        if untrusted:
            notes.append(f"instance tokens seen but not trusted: {', '.join(untrusted)}")
        return "".join(f"; {note}" for note in notes)

    def _ask_shared(
        self, kind: str, payload: bytes, zenoh_encoding: zenoh.Encoding, ignored: list[str]
    ) -> RawReply:
        """Ask the shared key ``<ns>/<kind>``, which one instance answers."""
        key = shared_key(self.namespace, kind)
        replies = self._session.get(
            key,
            payload=payload or None,
            encoding=zenoh_encoding,
            timeout=self.timeout,
            **self._query_options,
        )
        for reply in replies:
            verdict = self._accept(reply, ignored)
            if verdict is _TIMED_OUT:
                raise self._timeout(key, ignored)
            if isinstance(verdict, RawReply):  # neither timed out nor ignored
                return verdict
        note = self._untrusted_note(ignored)
        if self._instances.up() or self._instances_up():
            raise ServiceUnavailable(
                f"no reply from {key}: a twinarm service is up under {self.namespace!r} (its "
                f"liveliness token is seen) but this query got no reply"
                + (f"{note}" if note else ": access control most likely denies it to this client")
            )
        raise ServiceUnavailable(
            f"no reply from {key}: no twinarm service serves this namespace at the configured "
            f"endpoints, or access control denies the query (timeout {self.timeout:g} s){note}"
        )

    def _instances_up(self) -> bool:
        """Whether a service instance's liveliness token is seen under the namespace."""
        try:
            tokens = self._session.liveliness().get(
                instances_selector(self.namespace), timeout=min(self.timeout, 1.0)
            )
            return any(reply.ok is not None for reply in tokens)
        except zenoh.ZError:
            return False

    # --- lifecycle ----------------------------------------------------------------------------

    def close(self) -> None:
        """Close the session if this client opened it. Idempotent."""
        if self._session.is_closed():
            return
        instances = getattr(self, "_instances", None)
        if instances is not None:
            instances.close()
            del self._instances
        if self._owns_session:
            self._session.close()

    def __enter__(self) -> PlannerClient:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


def _session_ids(ids: Sequence[str] | None) -> frozenset[str] | None:
    """The trusted session ids, checked; ``None`` stays ``None``."""
    if ids is None:
        return None
    if isinstance(ids, str):
        raise ValueError(f"trusted_instances must be a list of session ids, got the text {ids!r}")
    checked = frozenset(str(zid).strip().lower() for zid in ids)
    if not checked:
        raise ValueError("trusted_instances is empty: give the instances' session ids, or None")
    malformed = sorted(zid for zid in checked if not SESSION_ID.fullmatch(zid))
    if malformed:
        raise ValueError(
            f"trusted_instances holds {', '.join(map(repr, malformed))}: a Zenoh session id is "
            f"1 to 32 hex digits without a leading zero, as Zenoh prints it (the service's "
            f"ready line names its instance id)"
        )
    return checked


def _zenoh_encoding(encoding: str) -> zenoh.Encoding:
    """``encoding`` for Zenoh; ``ValueError`` past :data:`MAX_ENCODING_BYTES`."""
    size = len(encoding.encode("utf-8", "surrogatepass"))
    if size > MAX_ENCODING_BYTES:
        raise ValueError(
            f"encoding is {size} bytes long ({encoding[:40]!r}...): Zenoh carries at most "
            f"{MAX_ENCODING_BYTES} bytes of an encoding, so the query is not sent; use a MIME "
            f"type such as {JSON!r} or {MSGPACK!r}"
        )
    return zenoh.Encoding(encoding)


def _raw(reply: zenoh.Reply) -> RawReply | None:
    """A Zenoh reply as a :class:`RawReply`; ``None`` for Zenoh's own timeout."""
    if reply.ok is not None:
        sample = reply.ok
        return RawReply(ok=True, payload=sample.payload.to_bytes(), encoding=str(sample.encoding))
    error = reply.err
    assert error is not None  # a Zenoh reply is either ok or err
    payload = error.payload.to_bytes()
    if _is_zenoh_timeout(payload, str(error.encoding)):
        return None
    return RawReply(ok=False, payload=payload, encoding=str(error.encoding))


def _is_zenoh_timeout(payload: bytes, encoding: str) -> bool:
    """Whether an error reply is Zenoh's own timeout, not an error reply of the service."""
    base = encoding.split(";", 1)[0].strip().lower()
    return payload == ZENOH_TIMEOUT_PAYLOAD and base not in JSON_ALIASES | MSGPACK_ALIASES


def _endpoints(config: zenoh.Config) -> str:
    """The endpoints a client configuration connects to, as text."""
    try:
        endpoints = msgspec.json.decode(config.get_json("connect/endpoints"))
    except (zenoh.ZError, msgspec.DecodeError):
        return "the configured endpoints"
    if isinstance(endpoints, dict):  # per mode: {"client": [...], ...}
        endpoints = endpoints.get("client", [])
    return ", ".join(map(str, endpoints)) or "the configured endpoints"


def _security_hint(config_file: str | Path | None, custom: bool) -> str:
    """What else may refuse a session opened with a Zenoh configuration of the caller's."""
    if config_file is None and not custom:
        return ""
    where = f"; see {Path(config_file).name}" if config_file is not None else ""
    return (
        f", or the peer refused this session: a user/password it does not know, a TLS "
        f"certificate it does not trust (or one that does not name its host), or another "
        f"protocol than its own (tcp/ against tls/){where}"
    )


def _floats(values: Sequence[float]) -> list[float]:
    """Plain floats from any sequence (lists, tuples, numpy arrays)."""
    return [float(v) for v in values]


POSE_NUMBERS = 7
"""Numbers of a pose given as one array: position (3), then quaternion ``[x, y, z, w]``."""


def pose_documents(poses: Sequence[Any], field: str) -> list[dict[str, Any]]:
    """The contract's pose goals from per-arm poses: 7-number arrays ``[x, y, z, qx, qy, qz,
    qw]``, ``(position, quaternion)`` pairs or mappings ``{"position", "orientation",
    "arm_angle"?}`` (the service checks the count, the quaternion's norm and the values).
    ``TypeError`` for an entry of none of these forms."""
    if isinstance(poses, str | bytes | Mapping) or not isinstance(poses, Iterable):
        raise TypeError(f"{field}: expected one pose per arm, got {type(poses).__name__}")
    out = []
    for index, pose in enumerate(poses):
        document: dict[str, Any]
        if isinstance(pose, Mapping):
            document = {"position": _floats(pose["position"])}
            document["orientation"] = _floats(pose["orientation"])
            if pose.get("arm_angle") is not None:
                document["arm_angle"] = float(pose["arm_angle"])
        elif isinstance(pose, str | bytes) or not isinstance(pose, Iterable):
            raise TypeError(f"{field}[{index}]: expected a pose, got {type(pose).__name__}")
        else:
            parts = list(pose)
            if len(parts) == POSE_NUMBERS:
                document = {"position": _floats(parts[:3]), "orientation": _floats(parts[3:])}
            elif len(parts) == 2:
                document = {"position": _floats(parts[0]), "orientation": _floats(parts[1])}
            else:
                raise TypeError(
                    f"{field}[{index}]: expected {POSE_NUMBERS} numbers or a (position, "
                    f"quaternion) pair, got {len(parts)} items"
                )
        out.append(document)
    return out


def _held_documents(held: Sequence[Iterable[Shape | Mapping[str, Any]]]) -> list[list[Any]]:
    """The ``held`` field: one list of shape objects per arm (the service checks there are
    two, and their sizes and names)."""
    if isinstance(held, str | bytes | Mapping | Shape) or not isinstance(held, Iterable):
        raise TypeError(f"held: expected one sequence of shapes per arm, got {type(held).__name__}")
    return [shape_documents(shapes, f"held[{arm}]") for arm, shapes in enumerate(held)]


def decode_reply(raw: RawReply, kind: type[T]) -> T:
    """Decode a reply as ``kind``, or raise the :class:`PlannerError` an error reply carries."""
    try:
        encoding = resolve_encoding(raw.encoding, raw.payload)
    except ValueError:
        encoding = JSON
    if not raw.ok:
        raise _error(raw.payload, encoding)
    try:
        return codec(encoding).decode(raw.payload, kind)
    except msgspec.DecodeError as error:  # ValidationError included
        raise PlannerError(
            codes.INTERNAL,
            f"the service's reply does not match the contract ({kind.__name__}): {error}",
        ) from error


def _error(payload: bytes, encoding: str) -> PlannerError:
    try:
        error = codec(encoding).decode(payload, messages.ErrorReply)
    except msgspec.DecodeError as failure:
        return PlannerError(
            codes.INTERNAL,
            f"unreadable error reply from the service: {failure}; payload {payload[:200]!r}",
        )
    return PlannerError(error.code, error.message, error.detail, error.id)


__all__ = [
    "MSGPACK",
    "InvalidEndpoint",
    "PlanResult",
    "PlannerClient",
    "PlannerError",
    "RawReply",
    "ServiceUnavailable",
]
