"""The generated pages of docs/ are up to date with what they are generated from."""

from __future__ import annotations

import importlib.util
import json
import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parent.parent / "docs"


def test_the_evaluation_page_is_written_from_the_stored_report() -> None:
    spec = importlib.util.spec_from_file_location("make_evaluation", DOCS / "make_evaluation.py")
    assert spec and spec.loader
    generator = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(generator)
    stored = json.loads((DOCS / "evaluation.json").read_text(encoding="utf-8"))
    assert "outcomes" not in stored
    expected = generator.page(stored)
    assert (DOCS / "evaluation.md").read_text(encoding="utf-8") == expected, (
        "docs/evaluation.md is out of date: python docs/make_evaluation.py"
    )
    for run in generator.runs(stored):
        assert f"| scenarios | {run['planner']['scenarios']} |" in expected


ROOT = DOCS.parent
README_MAX_LINES = 300
"""The README is a user guide: method, figures and history live in docs/."""
LINK = re.compile(r"\]\(([^)#\s]+)(#[^)\s]*)?\)")
"""A Markdown link or image: its target and optional anchor."""


def test_the_readme_test_command_is_the_one_ci_runs() -> None:
    lines = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    (ci,) = [line for line in lines if line.startswith("python3 -m venv .venv && ")]
    assert f"```sh\n{ci}\n```" in (ROOT / "README.md").read_text(encoding="utf-8")


def test_the_readme_is_a_short_guide() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(readme.splitlines()) <= README_MAX_LINES
    assert not re.search(r"\b(?:commit|at) [0-9a-f]{7,40}\b", readme), "no commit hashes"


def anchors(page: Path) -> set[str]:
    """The anchors of ``page``'s headings as GitHub makes them: lower case, punctuation other
    than ``-`` and ``_`` dropped, spaces as ``-``."""
    headings = re.findall(r"^#+ (.*)$", page.read_text(encoding="utf-8"), re.M)
    return {re.sub(r"[^\w\- ]", "", h.lower()).replace(" ", "-") for h in headings}


@pytest.mark.parametrize(
    "page",
    [ROOT / "README.md", ROOT / "CHANGELOG.md", *sorted(DOCS.glob("*.md"))],
    ids=lambda page: page.name,
)
def test_every_relative_link_points_at_a_file_and_heading(page: Path) -> None:
    links = [m.groups() for m in LINK.finditer(page.read_text(encoding="utf-8"))]
    broken = []
    for target, anchor in links:
        if "://" in target:
            continue
        path = (page.parent / target).resolve()
        if not path.exists() or (anchor and anchor[1:] not in anchors(path)):
            broken.append(target + (anchor or ""))
    assert broken == []


def test_the_plan_options_table_is_written_from_the_planners() -> None:
    from twinarm.planner._options import OPTION_BOUNDS, STRATEGIES

    rows = ["| option | type | meaning |", "| --- | --- | --- |"]
    rows += [
        f"| `options.{name}` | number in {bound.interval()} | {bound.describe()} |"
        for name, bound in OPTION_BOUNDS.items()
    ]
    choices = ", ".join(f"`{name}`" for name in STRATEGIES)
    rows.append(f"| `options.strategy` | {choices} | which candidates to try (default: `auto`) |")
    contract = (DOCS / "contract.md").read_text(encoding="utf-8")
    assert "\n## Plan options\n" in contract
    assert "\n" + "\n".join(rows) + "\n\n" in contract
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "](docs/contract.md#plan-options)" in readme
    assert "`options.velocity_scale`" not in readme, "the bounds are stated once, in docs/"
