"""Suite files: stored and loaded back exactly; bad files refused with the reason."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from twinarm.evaluation import suite


def test_generated_suite_round_trips_exactly(tmp_path: Path) -> None:
    made = suite.generate("default", 3, seed=4)
    assert [suite.family(s) for s in made.scenarios] == ["random", "random", "crossing"]
    path = tmp_path / "suite.json"
    suite.store(made, path)
    back = suite.load(path)
    assert back.seed == 4 and back.preset == "default"
    assert back.model.to_document() == made.model.to_document()
    assert [s.name for s in back.scenarios] == [s.name for s in made.scenarios]
    for a, b in zip(back.scenarios, made.scenarios, strict=True):
        assert a.start.tobytes() == b.start.tobytes() and a.goal.tobytes() == b.goal.tobytes()


def test_same_seed_same_suite_other_seed_other_suite() -> None:
    one, two, other = (suite.generate("default", 2, seed) for seed in (1, 1, 2))
    assert one.scenarios[0].start.tolist() == two.scenarios[0].start.tolist()
    assert one.scenarios[0].start.tolist() != other.scenarios[0].start.tolist()


def test_a_bare_list_of_scenarios_takes_the_preset(tmp_path: Path) -> None:
    path = tmp_path / "list.json"
    path.write_text(
        json.dumps([{"name": "x-random-s0-0000", "start": [0.0] * 14, "goal": [0.1] * 14}])
    )
    loaded = suite.load(path, "paper")
    assert loaded.model.name == "paper" and loaded.seed is None
    assert suite.family(loaded.scenarios[0]) == "random"


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("{", "not valid JSON"),
        ('{"format": "other"}', "not a twinarm.suite file"),
        ('{"format": "twinarm.suite", "version": 9}', "version 9, expected 1"),
    ],
)
def test_bad_files_are_refused(tmp_path: Path, content: str, message: str) -> None:
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(ValueError, match=message):
        suite.load(path)
