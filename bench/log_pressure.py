"""Benchmark (not a test): the log under pressure: chunk compression, the lost-file check and
the resume check.

    python bench/log_pressure.py [--scenarios 300] [--seed 0] [--repeat 3]

1. Plans ``--scenarios`` scenarios of the evaluation suite (``twinarm.evaluation.suite.generate``:
   a third each random, crossing and uniform) through the service's ``Handler``, each in JSON
   and in MessagePack: real plan request and reply (or error) bytes.
2. Writes the exchanges of each encoding with the service's ``Recorder`` (one flush, so one
   chunk, per exchange, as the service does) once per compression (``none``, ``lz4``, ``zstd``),
   interleaved ``--repeat`` times. Prints the bytes per exchange (the finished file's size over
   its exchanges, opening records and summary included), the ratio against ``none``, and the
   time of ``Recorder.record`` per exchange (median, p99, max). Likewise for ``--large`` copies
   of the issue's large reply: the README's first plan at ``acceleration_scale`` 0.01 and
   ``sample_period`` 0.001 (MessagePack; its JSON is over the reply limit).
3. Times the lost-file check the recorder makes before each exchange (``os.fstat`` of the open
   file and ``os.stat`` of its path), and the folder measurement a stopped log makes at most
   once a second to see whether space came back (``folder_bytes`` over ``--files`` files).

Figures vary with the machine and its load: print, never assert.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from twinarm.evaluation.suite import generate
from twinarm.log.recorder import (
    COMPRESSIONS,
    Exchange,
    Recorder,
    RunInfo,
    folder_bytes,
    run_info,
)
from twinarm.schemas._codec import JSON, MSGPACK, encode
from twinarm.service.handler import Handler

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

ENCODINGS = {"JSON": JSON, "MessagePack": MSGPACK}
LARGE_OPTIONS = {"acceleration_scale": 0.01, "sample_period": 0.001}
"""The options of the issue's large reply (3.97 MB in MessagePack)."""
CHECK_CALLS = 200_000
"""Calls timed for the per-exchange file check."""


def exchanges_of(scenarios: int, seed: int) -> tuple[dict[str, list[Exchange]], RunInfo, str]:
    """Plan each scenario in each encoding: the exchanges by encoding name, the run's info and
    a line on the replies."""
    suite = generate("default", scenarios, seed)
    handler = Handler(suite.model)
    out: dict[str, list[Exchange]] = {name: [] for name in ENCODINGS}
    replies = errors = 0
    began = time.perf_counter()
    for index, scenario in enumerate(suite.scenarios):
        request = {"id": scenario.name, "start": scenario.start.tolist()}
        request["goal"] = scenario.goal.tolist()
        for name, encoding in ENCODINGS.items():
            payload = encode(request, encoding)
            outcome = handler.plan(payload, encoding)
            replies += outcome.ok
            errors += not outcome.ok
            now = time.time_ns()
            out[name].append(
                Exchange(
                    "plan",
                    index + 1,
                    payload,
                    encoding,
                    now,
                    outcome.payload,
                    outcome.encoding,
                    outcome.ok,
                    now,
                )
            )
    took = time.perf_counter() - began
    info = run_info(suite.model.to_document(), "twinarm", "bench", "bench", 64 * 1024)
    sizes = [len(e.reply) for e in out["JSON"]]
    line = (
        f"{scenarios} scenarios (seed {seed}) planned in each encoding in {took:.1f} s: "
        f"{replies} replies, {errors} errors; JSON reply median {statistics.median(sizes):,.0f} B, "
        f"max {max(sizes):,} B"
    )
    return out, info, line


def large_exchanges(count: int) -> list[Exchange]:
    """``count`` copies of the large MessagePack exchange (planned once)."""
    from sample_requests import SAMPLE_GOAL, SAMPLE_START
    from twinarm.planner import preset

    request = {"start": SAMPLE_START, "goal": SAMPLE_GOAL, "options": LARGE_OPTIONS}
    payload = encode(request, MSGPACK)
    outcome = Handler(preset()).plan(payload, MSGPACK)
    assert outcome.ok, outcome.payload[:200]
    now = time.time_ns()
    return [
        Exchange("plan", k + 1, payload, MSGPACK, now, outcome.payload, MSGPACK, True, now)
        for k in range(count)
    ]


def record_all(
    folder: Path, info: RunInfo, exchanges: list[Exchange], compression: str
) -> tuple[int, list[int]]:
    """Write ``exchanges`` into a fresh file: its finished size, bytes, and each record's ns."""
    times = []
    with Recorder(folder, info, rotate_bytes=1 << 40, compression=compression) as recorder:
        for exchange in exchanges:
            began = time.perf_counter_ns()
            assert recorder.record(exchange)
            times.append(time.perf_counter_ns() - began)
        path = recorder.path
    return path.stat().st_size, times


def percentile(values: list[int], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))]


def compression_table(exchanges: dict[str, list[Exchange]], info: RunInfo, repeat: int) -> None:
    print("| encoding | compression | bytes per exchange | ratio | record() median | p99 | max |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for name, logged in exchanges.items():
        sizes: dict[str, int] = {}
        times: dict[str, list[int]] = {c: [] for c in COMPRESSIONS}
        for _ in range(repeat):  # interleaved, so that the machine's load hits all alike
            for compression in COMPRESSIONS:
                with tempfile.TemporaryDirectory() as folder:
                    size, took = record_all(Path(folder), info, logged, compression)
                sizes[compression] = size
                times[compression] += took
        payload = sum(len(e.request) + len(e.reply) for e in logged) / len(logged)
        for compression in COMPRESSIONS:
            per = sizes[compression] / len(logged)
            t = times[compression]
            print(
                f"| {name} (payloads {payload:,.0f} B) | {compression} | {per:,.0f} | "
                f"{sizes['none'] / sizes[compression]:.2f}x | {percentile(t, 0.5) / 1e3:.0f} us | "
                f"{percentile(t, 0.99) / 1e3:.0f} us | {max(t) / 1e3:.0f} us |"
            )


def time_calls(call: Callable[[], object], count: int) -> float:
    """Mean seconds per call of ``call()``, over ``count`` calls."""
    began = time.perf_counter()
    for _ in range(count):
        call()
    return (time.perf_counter() - began) / count


def check_costs(files: int) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "twinarm-20260101T000000Z-1-0001.mcap"
        with open(path, "wb") as stream:
            descriptor = stream.fileno()
            fstat = time_calls(lambda: os.fstat(descriptor), CHECK_CALLS)
            stat = time_calls(lambda: os.stat(path), CHECK_CALLS)
        for index in range(2, files + 1):
            (Path(folder) / f"twinarm-20260101T000000Z-1-{index:04d}.mcap").write_bytes(b"x")
        measure = time_calls(lambda: folder_bytes(Path(folder)), 200)
    print(
        f"lost-file check per exchange: os.fstat {fstat * 1e6:.2f} us + os.stat "
        f"{stat * 1e6:.2f} us = {(fstat + stat) * 1e6:.2f} us (mean of {CHECK_CALLS:,} calls)"
    )
    print(
        f"resume check (at most once a second while stopped): folder_bytes over {files} files "
        f"{measure * 1e6:.0f} us"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=300, help="scenarios planned")
    parser.add_argument("--seed", type=int, default=0, help="suite seed")
    parser.add_argument("--repeat", type=int, default=3, help="interleaved runs per compression")
    parser.add_argument("--files", type=int, default=100, help="files of the resume check")
    parser.add_argument("--large", type=int, default=20, help="copies of the large reply")
    args = parser.parse_args()
    exchanges, info, line = exchanges_of(args.scenarios, args.seed)
    print(line)
    if args.large:
        exchanges["MessagePack, large reply"] = large_exchanges(args.large)
    compression_table(exchanges, info, args.repeat)
    check_costs(args.files)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
