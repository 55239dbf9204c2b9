"""An ik exchange in the log: its own topics and schemas, counted by the summary, replayed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from twinarm.cli._replay import replay
from twinarm.evaluation._pose_goals import goal_poses
from twinarm.log.reader import exchanges, read_log, summarize
from twinarm.log.recorder import Exchange, Recorder, run_info
from twinarm.planner import preset
from twinarm.schemas._codec import JSON, encode
from twinarm.schemas.generate import load_schema_bytes
from twinarm.service.handler import Handler

DRAWN = np.array([0.4, 0.6, 0.2, -1.3, 0.3, 0.9, 0.5, -0.4, 0.6, -0.2, -1.3, -0.3, 0.9, -0.5])


def test_an_ik_exchange_is_logged_on_its_topics_and_replays(tmp_path: Path) -> None:
    model = preset()
    handler = Handler(model)
    request = encode({"id": "k", "poses": goal_poses(model.to_document(), DRAWN)}, JSON)
    bad = encode({"poses": goal_poses(model.to_document(), DRAWN)[:1]}, JSON)
    info = run_info(model.to_document(), "twinarm", "9.9.9", "0.3.0", 65536, 1 << 26)
    with Recorder(tmp_path, info, 1 << 30) as recorder:
        for sequence, payload in enumerate((request, bad), start=1):
            outcome = handler.ik(payload, JSON)
            recorder.record(
                Exchange(
                    "ik",
                    sequence,
                    payload,
                    JSON,
                    sequence,
                    outcome.payload,
                    JSON,
                    outcome.ok,
                    sequence + 1,
                )
            )
        path = recorder.path
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        schemas = {s.name: s for s in reader.get_summary().schemas.values()}
        topics = sorted({c.topic for c in reader.get_summary().channels.values()})
    assert topics == ["ik/error", "ik/reply", "ik/request"]
    assert schemas["twinarm.IkRequest"].data == load_schema_bytes("ik_request")
    assert schemas["twinarm.IkReply"].data == load_schema_bytes("ik_reply")
    contents = read_log(path)
    assert [(e.kind, e.ok) for e in exchanges(contents)] == [("ik", True), ("ik", False)]
    assert summarize(contents)["queries"]["ik"] == {"total": 2, "errors": 1, "replies": 1}
    (report,) = replay([path])
    assert report.ok and [case.name for case in report.cases] == ["ik-0001-k", "ik-0002"]


def test_a_log_without_ik_queries_counts_none() -> None:
    golden = Path(__file__).parent.parent / "cli" / "golden" / "golden.mcap"
    assert "ik" not in summarize(read_log(golden))["queries"]
