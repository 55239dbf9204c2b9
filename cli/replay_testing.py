"""Turn a service log into pytest cases: every logged query becomes one test.

    from twinarm.cli.replay_testing import replay_params, assert_replays

    @pytest.mark.parametrize("case", replay_params("tests/golden/run.mcap"))
    def test_logged_run_replays(case):
        assert_replays(case)

A case fails when the reply the planner gives now differs from the logged one (bit for bit,
or within ``tolerance``; ``report.timing`` excluded), and the failure lists the differences.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .replay import ReplayCase, load_cases, replay_case_local


def replay_params(path: str | Path) -> list[Any]:
    """``pytest.param`` objects, one per replayable query of the log ``path``, named by it."""
    import pytest

    cases, _ = load_cases(path)
    return [pytest.param(case, id=case.name) for case in cases]


def assert_replays(case: ReplayCase, tolerance: float = 0.0) -> None:
    """Replay ``case`` locally; raise ``AssertionError`` listing the differences if any."""
    result = replay_case_local(case, tolerance)
    if not result.ok:
        raise AssertionError(f"{case.path.name}: replay differs from the log\n{result.describe()}")
