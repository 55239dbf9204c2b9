"""``twinarm evaluate``: usage errors, the progress bar, what the CLI and the checker import.

The runs end to end (the report, the exit status, planted bugs) are in
``tests/evaluation/test_world_runner.py``: they need the planner's collision world."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
from twinarm.cli.main import main
from twinarm.evaluation import runner


def test_progress_bar_on_a_stream() -> None:
    import io

    stream = io.StringIO()
    bar = runner.ProgressBar("x", stream)
    for done in range(1, 21):
        bar(done, 20)
    lines = stream.getvalue().splitlines()
    assert len(lines) == 11 and lines[-1].startswith("x [") and "20/20 100.0 %" in lines[-1]


def test_usage_errors_exit_2(tmp_path: Path) -> None:
    assert main(["evaluate", "--count", "0", "--out", str(tmp_path)]) == 2
    assert (
        main(["evaluate", "--suite", str(tmp_path / "missing.json"), "--out", str(tmp_path)]) == 2
    )


def test_cli_imports_no_heavy_package() -> None:
    code = (
        "import sys, twinarm.cli.main as c; c.build_parser(); "
        "heavy = [m for m in ('matplotlib', 'toppra', 'ompl', 'scipy', 'twinarm.planner', "
        "'twinarm.evaluation') if m in sys.modules]; print(heavy); sys.exit(bool(heavy))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_checker_imports_nothing_of_the_planner() -> None:
    code = (
        "import sys, twinarm.evaluation.checker; "
        "bad = [m for m in sys.modules if m.startswith('twinarm.planner')]; print(bad); "
        "sys.exit(bool(bad))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_ompl_scenarios_are_spread_over_every_family() -> None:
    from twinarm.cli._evaluate import spread
    from twinarm.evaluation.suite import family_counts

    picked = spread(3000, 50)
    assert len(picked) == 50 and picked[0] == 0 and picked[-1] == 2999
    assert picked == sorted(set(picked))
    counts = family_counts(3000)
    bounds = np.cumsum(list(counts.values()))
    per_family = np.bincount(np.searchsorted(bounds, picked, side="right"), minlength=6)
    assert len(per_family) == 6 and per_family.min() >= 8
    assert spread(10, 50) == list(range(10))
