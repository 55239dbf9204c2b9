"""A second, independent reader of the service's logs: the TypeScript ``@mcap/core`` via Node.

Skipped, with the reason shown, where Node.js or npm is missing or ``@mcap/core`` cannot be
installed. The package is installed on first use into ``ts_reader/node_modules`` from the
committed lock file.
"""

from __future__ import annotations

import base64
import json
import subprocess
from pathlib import Path

import pytest
from mcap import records
from mcap.stream_reader import StreamReader
from node_packages import node_with
from twinarm.log.reader import LogContents, read_log
from twinarm.log.recorder import COMPRESSIONS
from twinarm.schemas._codec import JSON, MSGPACK, encode

pytestmark = pytest.mark.node

READER = Path(__file__).parent / "ts_reader"
NODE_TIMEOUT_S = 60


@pytest.fixture(scope="module")
def node() -> str:
    for package in ("@mcap/core", "lz4js"):  # and fzstd: each installs all if missing
        node_with(READER, package)
    return node_with(READER, "fzstd")


def ts_read(node: str, path: Path, stream: bool = False) -> dict:
    args = [node, str(READER / "read_log.mjs"), str(path)] + (["--stream"] if stream else [])
    done = subprocess.run(args, capture_output=True, text=True, timeout=NODE_TIMEOUT_S)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def python_messages(contents: LogContents) -> list[tuple]:
    return [
        (
            channel.topic,
            message.sequence,
            message.log_time,
            message.publish_time,
            bytes(message.data),
        )
        for channel, message in contents.messages
    ]


def ts_messages(found: dict) -> list[tuple]:
    return [
        (
            m["topic"],
            m["sequence"],
            int(m["logTime"]),
            int(m["publishTime"]),
            base64.b64decode(m["data"]),
        )
        for m in found["messages"]
    ]


@pytest.fixture(params=sorted(COMPRESSIONS))
def service_log(start_service, client_factory, request) -> Path:
    """A service's log in each chunk compression."""
    service = start_service(log_compression=request.param)
    json_client, msgpack_client = client_factory(encoding=JSON), client_factory()
    for index in range(5):
        json_client.request("plan", encode({"id": f"j{index}", "start": [0.0]}, JSON))
        msgpack_client.request("plan", encode({"id": f"m{index}", "goal": []}, MSGPACK))
        msgpack_client.model()
    service.stop()
    return service.log_paths[0]


def test_the_typescript_reader_reads_the_same_log(node: str, service_log: Path) -> None:
    contents = read_log(service_log)
    found = ts_read(node, service_log)
    assert found["header"] == {"profile": "twinarm", "library": contents.library}
    assert sorted(ts_messages(found)) == sorted(python_messages(contents))
    assert found["messageCount"] == len(contents.messages) == 30
    assert found["metadata"] == {"twinarm": contents.run}
    model = found["attachments"]["model.json"]
    assert (model["mediaType"], base64.b64decode(model["data"])) == (
        "application/json",
        contents.model_document,
    )
    schemas = {
        (s["name"], s["encoding"], base64.b64decode(s["data"])) for s in found["schemas"].values()
    }
    assert schemas == {(s.name, s.encoding, bytes(s.data)) for s in contents.schemas.values()}
    channels = {(c["topic"], c["messageEncoding"]) for c in found["channels"].values()}
    assert channels == {
        ("plan/request", "json"),
        ("plan/error", "json"),
        ("plan/request", "msgpack"),
        ("plan/error", "msgpack"),
        ("model/request", "msgpack"),
        ("model/reply", "msgpack"),
    }


def test_the_typescript_stream_reader_agrees_on_a_cut_short_log(
    node: str, service_log: Path, tmp_path: Path
) -> None:
    data = service_log.read_bytes()
    with open(service_log, "rb") as stream:
        (footer,) = [r for r in StreamReader(stream).records if isinstance(r, records.Footer)]
    summary_start = footer.summary_start
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(data[: summary_start - 100])  # inside the last records
    contents = read_log(broken)
    found = ts_read(node, broken, stream=True)
    assert found["error"] and contents.error
    assert ts_messages(found) == python_messages(contents)
    assert 0 < len(contents.messages) < 30
