"""One table of plan-option bounds: the contract's copy is current, and the contract and the
planner accept and refuse alike at both edges of every option."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import msgspec
import pytest
from twinarm.planner import PlanningError
from twinarm.planner._options import OPTION_BOUNDS, STRATEGIES, Bound, PlanOptions
from twinarm.schemas import _option_bounds as option_bounds
from twinarm.schemas import messages
from twinarm.schemas._codec import JSON, decode, encode

HERE = Path(__file__).resolve().parent


def _generator():
    spec = importlib.util.spec_from_file_location(
        "make_option_bounds", HERE / "make_option_bounds.py"
    )
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_contracts_copy_is_the_planners_table() -> None:
    generator = _generator()
    assert generator.TARGET.read_text(encoding="utf-8") == generator.render(), (
        "schemas/_option_bounds.py is stale: python tests/schemas/make_option_bounds.py"
    )
    assert option_bounds.STRATEGIES == STRATEGIES


def _edges(bound: Bound) -> list[tuple[float, bool]]:
    """Values at and just beyond each end, with whether the option takes them."""
    below, above = math.nextafter(bound.low, -math.inf), math.nextafter(bound.low, math.inf)
    low = (
        [(bound.low, False), (above, True)]
        if bound.low_open
        else [(bound.low, True), (below, False)]
    )
    return [*low, (bound.high, True), (math.nextafter(bound.high, math.inf), False)]


CASES = [
    (name, value, taken) for name, bound in OPTION_BOUNDS.items() for value, taken in _edges(bound)
]


@pytest.mark.parametrize(("name", "value", "taken"), CASES)
def test_the_contract_takes_an_option_exactly_where_the_planner_does(
    name: str, value: float, taken: bool
) -> None:
    data = encode({"start": [0.0] * 14, "goal": [0.0] * 14, "options": {name: value}}, JSON)
    try:
        decoded = decode(data, messages.PlanRequest, JSON)
        wire = True
    except msgspec.ValidationError:
        wire = False
    try:
        PlanOptions(**{name: value})
        planner = True
    except PlanningError as error:
        assert error.code == "INVALID_INPUT" and error.detail["field"] == f"options.{name}"
        planner = False
    assert (wire, planner) == (taken, taken)
    if taken:
        assert getattr(decoded.options, name) == value
