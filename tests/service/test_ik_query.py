"""The ``<ns>/ik`` query and pose goals over real loopback Zenoh sessions, logged and replayed."""

from __future__ import annotations

import numpy as np
import pytest
from drawn_poses import poses
from twinarm.cli._replay import replay
from twinarm.clients import PlannerError
from twinarm.evaluation import _forward_kinematics as checker_fk
from twinarm.log.reader import exchanges, read_log
from twinarm.planner import preset
from twinarm.schemas import codes
from twinarm.schemas._codec import JSON, MSGPACK, decode, encode
from twinarm.service.handler import Handler


@pytest.mark.network
def test_ik_and_pose_goal_plans_round_trip_are_logged_and_replay(
    start_service, client_factory
) -> None:
    service = start_service()
    assert service.ik_key == "twinarm/ik"
    client = client_factory()
    reply = client.ik(poses(), id="ik-1")
    assert reply.id == "ik-1" and [arm.arm for arm in reply.arms] == ["left", "right"]
    document = preset().to_document()
    for i, arm in enumerate(reply.arms):
        assert len(arm.solutions) > 100 and any(s.clear for s in arm.solutions)
        durations = [s.duration for s in arm.solutions]
        assert durations == sorted(durations)
        first = arm.solutions[0]
        flange = checker_fk.frames(document["arms"][i], np.array(first.positions))[0, 7]
        assert np.linalg.norm(flange[:3, 3] - poses()[i][0]) <= 1e-9
        assert set(first.branch) <= {-1, 1}
    plan = client_factory(encoding=JSON).plan(
        [0.0] * 14, goal_poses=[[*p, *q] for p, q in poses()], id="pose"
    )
    assert plan.report.goal_poses is not None and len(plan.report.goal_poses) == 2
    assert max(c.position_error for c in plan.report.goal_poses) <= 1e-9
    with pytest.raises(PlannerError) as error:
        client.ik([poses()[0], (poses()[1][0], [0.0, 0.0, 0.0, 2.0])])
    assert error.value.code == codes.INVALID_INPUT and "poses[1].orientation" in error.value.message
    with pytest.raises(PlannerError) as error:
        client.ik([poses()[0]])
    assert error.value.code == codes.INVALID_INPUT and error.value.detail["path"] == "$.poses"
    service.stop()
    (path,) = service.log_paths
    logged = exchanges(read_log(path))
    assert [e.kind for e in logged] == ["ik", "plan", "ik", "ik"]
    (report,) = replay([path])
    assert report.ok and len(report.cases) == 4


def test_the_ik_reply_is_the_same_bytes_in_each_encoding_as_the_local_handlers() -> None:
    handler = Handler(preset())
    request = {"poses": [{"position": p, "orientation": q} for p, q in poses()]}
    for encoding in (JSON, MSGPACK):
        first = handler.ik(encode(request, encoding), encoding)
        second = handler.ik(encode(request, encoding), encoding)
        assert first.ok and first.payload == second.payload
    reply = decode(first.payload, dict, MSGPACK)
    assert len(reply["arms"]) == 2
