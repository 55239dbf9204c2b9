"""The live view (``--foxglove``): a client speaking the Foxglove WebSocket protocol
(``foxglove.sdk.v1``, formerly ``foxglove.websocket.v1``) sees the advertised channels with
their schemas, and a served plan's request and reply summaries, scene updates and joint
states."""

from __future__ import annotations

import json
import struct
import time
from typing import Any

import numpy as np
import pytest
from sample_requests import SAMPLE_GOAL, SAMPLE_START
from twinarm.log._scene import scene_messages

SUBPROTOCOL = "foxglove.sdk.v1"
"""The WebSocket subprotocol of foxglove-sdk >= 0.30 (formerly foxglove.websocket.v1)."""
MESSAGE_DATA = 0x01
"""The binary opcode of a message on a subscription."""
TOPICS = {
    "/scene": "foxglove.SceneUpdate",
    "/joint_states": "twinarm.JointState",
    "/plan/request": "twinarm.PlanRequestSummary",
    "/plan/reply": "twinarm.PlanReplySummary",
}
WAIT_S = 5.0
"""Longest wait (s) for a message beyond the plan's own duration."""
BALL = {"type": "sphere", "name": "ball", "center": [2.5, 2.5, 0.5], "radius": 0.1}
"""An obstacle of the request, far from both arms (m)."""
CUP = {"type": "sphere", "name": "cup", "center": [0.0, 0.0, 0.3], "radius": 0.04}
"""An object the first arm holds, in its flange frame (m)."""


def advertised(ws: Any) -> dict[str, dict[str, Any]]:
    """The channels advertised after connecting, by topic (reads the server's first texts)."""
    channels: dict[str, dict[str, Any]] = {}
    deadline = time.monotonic() + WAIT_S
    while set(channels) != set(TOPICS) and time.monotonic() < deadline:
        message = json.loads(ws.recv(timeout=WAIT_S))
        if message["op"] == "advertise":
            channels.update({channel["topic"]: channel for channel in message["channels"]})
    return channels


def test_a_viewer_sees_the_channels_and_a_plans_messages(start_service, client_factory) -> None:
    from loopback import free_port

    pytest.importorskip("foxglove", reason="the 'live' extra (foxglove-sdk) is not installed")
    websocket_client = pytest.importorskip("websockets.sync.client")

    port = free_port()
    service = start_service(foxglove=f"127.0.0.1:{port}", log=False)
    url = f"ws://127.0.0.1:{port}"
    with websocket_client.connect(url, subprotocols=[SUBPROTOCOL]) as ws:
        channels = advertised(ws)
        assert {topic: c["schemaName"] for topic, c in channels.items()} == TOPICS
        for channel in channels.values():
            assert channel["encoding"] == "json" and channel["schemaEncoding"] == "jsonschema"
            assert json.loads(channel["schema"])["type"] == "object"
        ids = {channel["id"]: topic for topic, channel in channels.items()}
        subscriptions = [{"id": n, "channelId": cid} for n, cid in enumerate(ids)]
        ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))
        topic_of = {s["id"]: ids[s["channelId"]] for s in subscriptions}
        time.sleep(0.2)  # the server takes the subscription before the plan's messages
        plan = client_factory().plan(
            SAMPLE_START, SAMPLE_GOAL, id="live", obstacles=[BALL], held=[[CUP], []]
        )
        received = receive(ws, topic_of, expected_frames(service.model, plan), plan)
    (request,) = received["/plan/request"]
    assert request["id"] == "live" and request["start"] == SAMPLE_START
    assert request["goal"] == SAMPLE_GOAL and request["skipped"] == 0
    (reply,) = received["/plan/reply"]
    assert reply["ok"] and reply["id"] == "live"
    assert reply["samples"] == len(plan.time_from_start)
    assert reply["method"] == plan.report.method
    assert reply["duration"] == pytest.approx(plan.report.duration)
    scenes, joints = received["/scene"], received["/joint_states"]
    assert len(scenes) == len(joints) == expected_frames(service.model, plan)
    left, right, world = scenes[0]["entities"]
    assert (left["id"], right["id"], world["id"]) == ("left", "right", "world")
    # The preset's table and the request's ball (drawn at its centre, 2 radii across).
    assert len(world["cubes"]) == 1
    (ball,) = world["spheres"]
    assert [ball["pose"]["position"][k] for k in "xyz"] == BALL["center"]
    assert [ball["size"][k] for k in "xyz"] == [2 * BALL["radius"]] * 3
    cup_size = {"x": 2 * CUP["radius"], "y": 2 * CUP["radius"], "z": 2 * CUP["radius"]}
    assert [s["size"] for s in left["spheres"]].count(cup_size) == 1
    assert cup_size not in [s["size"] for s in right["spheres"]]
    drawn = scene_messages(
        service.model,
        plan.time_from_start,
        plan.positions,
        0,
        obstacles=[BALL],
        held=[[CUP], []],
    )
    assert [without_stamps(scene) for scene in scenes] == [
        without_stamps(json.loads(message)) for _, message in drawn
    ]
    assert joints[0]["name"] == list(plan.joint_names)
    np.testing.assert_allclose(joints[0]["position"], plan.positions[0], atol=1e-12)
    np.testing.assert_allclose(joints[-1]["position"], plan.positions[-1], atol=1e-12)


def expected_frames(model: Any, plan: Any) -> int:
    """The number of scene frames of ``plan`` (twinarm.log._scene's sampling)."""
    return len(scene_messages(model, plan.time_from_start, plan.positions, 0))


def without_stamps(scene: dict[str, Any]) -> dict[str, Any]:
    """A ``foxglove.SceneUpdate`` without its entities' timestamps (the view stamps its frames
    when it plays them)."""
    entities = [{k: v for k, v in e.items() if k != "timestamp"} for e in scene["entities"]]
    return {**scene, "entities": entities}


def receive(ws: Any, topic_of: dict[int, str], frames: int, plan: Any) -> dict[str, list[Any]]:
    """The JSON messages received per topic until the plan's last frame (or a timeout)."""
    received: dict[str, list[Any]] = {topic: [] for topic in TOPICS}
    deadline = time.monotonic() + float(plan.time_from_start[-1]) + WAIT_S
    while len(received["/joint_states"]) < frames and time.monotonic() < deadline:
        try:
            message = ws.recv(timeout=max(0.01, deadline - time.monotonic()))
        except TimeoutError:
            break
        if isinstance(message, bytes) and message[0] == MESSAGE_DATA:
            subscription, _ = struct.unpack_from("<IQ", message, 1)
            received[topic_of[subscription]].append(json.loads(message[13:]))
    return received


def test_a_bad_address_is_refused_naming_the_setting(capsys) -> None:
    from twinarm.cli.main import EXIT_USAGE, main
    from twinarm.service.config import ConfigError, ServiceConfig

    with pytest.raises(ConfigError, match=r"expected \[HOST:\]PORT"):
        ServiceConfig(foxglove="localhost:http").validated()
    assert ServiceConfig(foxglove="8765").validated().foxglove == "8765"
    assert main(["serve", "--foxglove", "0", "--no-log"]) == EXIT_USAGE
    assert (
        "foxglove: expected [HOST:]PORT with PORT in 1..65535, got '0'" in capsys.readouterr().err
    )
