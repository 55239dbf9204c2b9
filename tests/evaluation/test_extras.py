"""The install hints name an extra that pyproject.toml declares and that brings the package."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

from twinarm.evaluation import _extras as extras

PYPROJECT = Path(__file__).resolve().parents[2] / "pyproject.toml"
HIDE_MATPLOTLIB = "import sys; sys.modules['matplotlib'] = None; "
"""Makes ``import matplotlib`` fail in a child process, as where it is not installed."""


def declared_extras() -> dict[str, list[str]]:
    project = tomllib.loads(PYPROJECT.read_text(encoding="utf-8"))["project"]
    return project["optional-dependencies"]


def test_each_hinted_extra_brings_what_it_is_named_for() -> None:
    declared = declared_extras()
    assert [r.split(">")[0] for r in declared[extras.PLOT]] == ["matplotlib"]
    assert {r.split(">")[0] for r in declared[extras.EVAL]} == {"matplotlib", "toppra", "ompl"}


def test_a_hint_gives_the_installed_package_and_the_checkout_command() -> None:
    assert extras.install_hint("plot") == (
        "pip install 'twinarm[plot]' (in a source checkout: pip install -e '.[plot]')"
    )


def test_render_without_matplotlib_names_the_plot_extra(tmp_path: Path) -> None:
    code = HIDE_MATPLOTLIB + "from twinarm.cli.main import main; sys.exit(main(sys.argv[1:]))"
    done = subprocess.run(
        [sys.executable, "-c", code, "render", str(tmp_path / "plan.json")],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert (done.returncode, done.stderr.strip()) == (
        2,
        "twinarm render: matplotlib is not installed: " + extras.install_hint(extras.PLOT),
    )


def test_the_evaluations_figures_without_matplotlib_name_the_plot_extra(tmp_path: Path) -> None:
    code = (
        HIDE_MATPLOTLIB + "from pathlib import Path; from twinarm.evaluation import plots; "
        "print(plots.write_figures([], Path(sys.argv[1]), 0.1, 'm')[0])"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    assert done.stdout.strip() == (
        f"matplotlib is not installed ({extras.install_hint(extras.PLOT)}): no PNG figures."
    )


def test_ompls_hint_names_the_eval_extra() -> None:
    code = "import sys; sys.modules['ompl'] = None; from twinarm.evaluation import ompl_rrt; "
    code += "print(ompl_rrt.available())"
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    )
    assert done.stdout.strip().endswith("; " + extras.install_hint(extras.EVAL))
