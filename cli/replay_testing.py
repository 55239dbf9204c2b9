"""Turn a service log into pytest cases: every logged query becomes one test.

    from twinarm.cli.replay_testing import replay_params, assert_replays

    @pytest.mark.parametrize("case", replay_params("tests/golden/run.mcap"))
    def test_logged_run_replays(case):
        assert_replays(case)

A case fails when the reply the planner gives now differs from the logged one (bit for bit,
or within ``tolerance``; ``report.timing`` excluded), and the failure lists the differences. A
log that cannot be replayed at all (written by another contract version) gives one case, which
fails with the reason, rather than an error while the tests are collected.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ._replay import ReplayCase, load_cases, replay_case_local


@dataclass(frozen=True)
class RefusedLog:
    """A log the replayer refuses as a whole: ``path`` and the ``reason``."""

    path: Path
    reason: str


def replay_params(path: str | Path) -> list[Any]:
    """``pytest.param`` objects, one per replayable query of the log ``path``, named by it; one
    :class:`RefusedLog` case named ``<stem>-refused`` if the log cannot be replayed."""
    import pytest

    try:
        cases, _ = load_cases(path)
    except ValueError as error:
        return [pytest.param(RefusedLog(Path(path), str(error)), id=f"{Path(path).stem}-refused")]
    return [pytest.param(case, id=case.name) for case in cases]


def assert_replays(case: ReplayCase | RefusedLog, tolerance: float = 0.0) -> None:
    """Replay ``case`` locally; raise ``AssertionError`` listing the differences if any, or
    saying why the log is refused."""
    if isinstance(case, RefusedLog):
        raise AssertionError(case.reason)
    result = replay_case_local(case, tolerance)
    if not result.ok:
        raise AssertionError(f"{case.path.name}: replay differs from the log\n{result.describe()}")


__all__ = [
    "RefusedLog",
    "assert_replays",
    "replay_params",
]
