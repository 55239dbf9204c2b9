"""Write docs/evaluation.md from evaluations' report.json files (the report's own Markdown writer).

    python docs/make_evaluation.py default/report.json paper/report.json  # store, then write
    python docs/make_evaluation.py                                        # rewrite from the store

``docs/evaluation.json`` keeps the runs' reports without their per-scenario outcomes (the
figures the Markdown shows, a few KB each) as ``{"runs": [report, ...]}`` (a single stored
report is read as one run); ``tests/test_docs.py`` fails when docs/evaluation.md is not what
this script writes from it. The page opens with the runs' families side by side, then each run's
report.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from twinarm.evaluation import report

DOCS = Path(__file__).resolve().parent
STORED = DOCS / "evaluation.json"
PAGE = DOCS / "evaluation.md"
INTRO = """\
# Evaluation

`twinarm evaluate` (the `eval` extra: matplotlib, toppra and OMPL) plans a suite of scenarios
(default 3000 of the default preset, a sixth each of six families: random and crossing around
a ready posture, uniform over the whole joint ranges, and among obstacles a box on the table,
clutter of 4-12 boxes and spheres, and a shelf with goals in its compartments; every start and
goal valid in the model's collision world; `--count`, `--seed`, `--preset`, `--families` for
some of them only, each family's scenarios the same as in a run of all; `--write-suite
FILE.json` stores the suite with its model so that `--suite FILE.json` repeats the run
exactly). It checks every returned plan with the independent checker
`twinarm.evaluation.checker` (its own kinematics and its own geometry of the collision world:
link capsules, tools, held objects, surroundings, obstacles, self; it imports nothing from the
planner), runs a naive baseline on every scenario (both arms on the straight joint-space line,
one quintic rest-to-rest law at the limits, checked by the same checker), TOPP-RA along
twinarm's own paths, and OMPL RRT-Connect in the 14-D joint space on `--ompl` scenarios spread
evenly over the suite (default 50; `--ompl-budget` 1 s per query; the checker's collision world
and hand angle as state and motion validity, simplified, TOPP-RA time law, run twice with the
same seed to test repeatability). It writes `report.md`, `report.json` and PNG histograms into
`--out`; any plan the checker rejects is a planner bug, listed first with its scenario, and the
exit status is then 1.

Each scenario twinarm fails is then given to OMPL with a long budget (`--witness-budget`,
10 s): a failure OMPL solves there is a motion that exists and twinarm missed; the aim is at
least 99.5 % of each family where a motion exists, and twinarm's success at least OMPL's at 1 s
on every family (the same queries).

This page is written by `python docs/make_evaluation.py DEFAULT.json PAPER.json` from the
latest runs' `report.json` files, one per preset; earlier runs, the 3000-scenario run of the
version-1 world of bare link axes among them, are in [history.md](history.md). Planning times
are wall clock on the machine named below, a shared one (the latest runs, 2026-12-24 at
commits e28be1e and 0205d96, the same planner, with the compiled kernels, shared its two cores
with light other work, load average about 1 to 2): read them as orders of magnitude, and the
fallback's successes as those of a 2 s budget on a shared machine. The latest runs are small
(240 scenarios per preset, OMPL on all of them): the checker's scenario generation in the
collision world takes about a second per crossing scenario.

Both presets plan every scenario (240/240 each; the run before the compiled kernels missed one
clutter scenario of the default preset, `dual-iiwa14-clutter-s0-0029`, whose fallback then
needed a 20 s budget on the loaded machine: it now plans within the default 2 s).

**Again with every kernel, without OMPL** (`twinarm evaluate --preset default|paper --count 240
--seed 0 --jobs 1 --ompl 0`, commit `ae75c78`, 2026-12-24 04:56-04:58 UTC, load average about
1, nothing else running): default **240/240**, paper **240/240**, **0 rejected by the checker**
on both; planning time median / p99: default **20.6 ms / 597 ms** (direct 0.481 / 1.56 ms,
paper 39.5 / 317 ms, fallback 59.4 / 678 ms, coordinated 32.4 / 38.4 ms), paper preset 1.01 ms
/ 408 ms (direct 0.822 / 1.52 ms); on the default preset the methods returned were direct 99,
fallback 79, paper 58, coordinated 4, and where the straight line is clear the duration over
its bang-bang duration is a median of 1.011 (max 1.016), as before. With the peers in the same
run (`twinarm evaluate --preset default --count 240 --seed 0 --jobs 1 --ompl 240 --ompl-budget 1
--ompl-seed 1 --witness-budget 10`, commit `6950085`, 05:30-05:34 UTC, quiet machine): twinarm
240/240, 0 checker rejections, planning 21.3 ms / 589 ms; OMPL RRT-Connect + TOPP-RA 195/240
(shelf 0/40, clutter 35/40), planning 109 ms / 1.53 s; on the 195 both solved, durations 1.77 s
against 2.26 s (ratio 0.782) and planning time ratio 0.143. The tables below are the run before.

"""


def summary(document: dict[str, Any]) -> dict[str, Any]:
    """The report without its per-scenario outcomes."""
    return {key: value for key, value in document.items() if key != "outcomes"}


def runs(document: dict[str, Any]) -> list[dict[str, Any]]:
    """The stored runs: ``document["runs"]``, or the document itself as the one run."""
    return document.get("runs", [document])


def side_by_side(reports: list[dict[str, Any]]) -> list[str]:
    """Per preset and family: twinarm's success, OMPL's on the same queries, and the failures
    that OMPL's long-budget witnesses solved."""
    lines = [
        "## Side by side",
        "",
        "| preset | family | twinarm | twinarm / OMPL, same queries | twinarm failures "
        "OMPL solves (long budget) |",
        "| --- | --- | ---: | ---: | ---: |",
    ]
    for run in reports:
        p, o = run["planner"], run["ompl"]
        w = run.get("witnesses") or {}
        ompl = o.get("by_family", {}) if "skipped" not in o else {}
        witnessed = w.get("by_family", {}) if "skipped" not in w else None
        for name, fam in p["by_family"].items():
            same = ompl.get(name)
            paired = (
                f"{same['twinarm']} / {same['success']} of {same['scenarios']}" if same else "-"
            )
            mine = (witnessed or {}).get(name, {"failures": 0, "solved": 0})
            witness = "-" if witnessed is None else f"{mine['solved']} of {mine['failures']}"
            lines.append(
                f"| {run['suite']['preset']} | {name} | {fam['success']}/{fam['scenarios']} | "
                f"{paired} | {witness} |"
            )
    ompl = sorted({r["ompl"]["budget"] for r in reports if "skipped" not in r["ompl"]})
    long = sorted({r["witnesses"]["budget"] for r in reports if "budget" in r.get("witnesses", {})})
    lines += [
        "",
        f"OMPL RRT-Connect at {', '.join(f'{b:g}' for b in ompl) or '-'} s per query on the "
        "same queries as twinarm; the witnesses: OMPL at "
        f"{', '.join(f'{b:g}' for b in long) or '-'} s on each of twinarm's failures (a failure "
        "it solves is a motion twinarm missed).",
        "",
    ]
    return lines


def page(document: dict[str, Any]) -> str:
    """docs/evaluation.md for the stored ``document``: the intro, the runs side by side, then
    each run's report under "The <preset> preset", each heading one level down, without its
    figures."""
    reports = runs(document)
    parts = [INTRO.rstrip("\n") + "\n", *side_by_side(reports)]
    for run in reports:
        body = report.markdown(run, ["The run's PNG histograms are in its `--out` folder."])
        rest = body.splitlines()[1:]  # the report's own title gives way to this page's
        lines = [("#" + line) if line.startswith("#") else line for line in rest]
        parts += [f"## The {run['suite']['preset']} preset", *lines]
    return "\n".join(parts).rstrip("\n") + "\n"


def main(arguments: list[str]) -> int:
    if arguments:
        stored = [summary(json.loads(Path(a).read_text(encoding="utf-8"))) for a in arguments]
        STORED.write_text(json.dumps({"runs": stored}, indent=1) + "\n", encoding="utf-8")
    document = json.loads(STORED.read_text(encoding="utf-8"))
    PAGE.write_text(page(document), encoding="utf-8")
    print(f"wrote {PAGE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
