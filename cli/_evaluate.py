"""``twinarm evaluate`` (a suite planned, every plan checked independently) and ``render``.

    twinarm evaluate [--preset default] [--count 3000] [--seed 0] [--suite FILE.json]
                     [--families NAME ...] [--write-suite FILE.json] [--out twinarm-eval]
                     [--jobs 1] [--ompl 50] [--ompl-budget 1.0] [--witness-budget 10]
                     [--no-toppra]

Writes ``report.md``, ``report.json`` and PNG histograms into ``--out``. Exit status 0 when the
independent checker accepted every plan, 1 when it rejected one (a planner bug: listed first in
the report), 2 for bad usage. The planner, the evaluation package, matplotlib, toppra and OMPL
are imported only when the command runs.

    twinarm render PLAN.json -o plan.png [--model default]
    twinarm render --log LOG.mcap --index 0 -o plan.png

draws a plan reply (:mod:`twinarm.evaluation.render`).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any

from twinarm.schemas._text import printable

EXIT_OK = 0
EXIT_BUG = 1
EXIT_USAGE = 2


def add_parser(commands: Any) -> None:
    """Register ``evaluate`` on the ``twinarm`` subcommands."""
    p = commands.add_parser(
        "evaluate",
        help="plan a seeded suite, check every plan, write a report",
        description="Run the planner over a suite of scenarios (random, crossing, "
        "uniform over the joint ranges, and among obstacles: a box, clutter, a shelf; of a "
        "preset, or a stored suite), check every plan with the independent checker, compare "
        "with a naive straight-line motion, TOPP-RA and OMPL RRT-Connect, and write "
        "report.md, report.json and PNG figures. Exits 1 if the checker rejects a "
        "plan.",
    )
    p.add_argument(
        "--preset", default="default", help="model preset of a generated suite (default: default)"
    )
    p.add_argument(
        "--count",
        type=int,
        default=3000,
        help="scenarios to generate: a sixth each crossing, uniform, box, clutter and shelf, "
        "the rest random (default 3000)",
    )
    p.add_argument("--seed", type=int, default=0, help="suite seed (default 0)")
    p.add_argument(
        "--families",
        nargs="+",
        metavar="NAME",
        help="generate only these families (random crossing uniform box clutter shelf, or pose: "
        "goals given as hand poses), --count split evenly among them (default: the first six)",
    )
    p.add_argument(
        "--suite",
        type=Path,
        metavar="FILE.json",
        help="run a stored suite instead of generating one",
    )
    p.add_argument(
        "--write-suite",
        type=Path,
        metavar="FILE.json",
        help="store the suite run, so the run can be repeated exactly",
    )
    p.add_argument(
        "--out",
        "-o",
        type=Path,
        default=Path("twinarm-eval"),
        help="report folder (default ./twinarm-eval)",
    )
    p.add_argument(
        "--jobs",
        "-j",
        type=int,
        default=1,
        help="worker processes (default 1: timings are the planner's own)",
    )
    p.add_argument(
        "--no-toppra",
        dest="toppra",
        action="store_false",
        help="skip the TOPP-RA durations along twinarm's paths",
    )
    p.add_argument(
        "--ompl",
        type=int,
        default=50,
        metavar="N",
        help="scenarios (N spread evenly over the suite) for OMPL RRT-Connect; 0 skips "
        "(default 50)",
    )
    p.add_argument(
        "--ompl-budget",
        type=float,
        default=1.0,
        metavar="S",
        help="OMPL time budget per query, s (default 1)",
    )
    p.add_argument("--ompl-seed", type=int, default=1, help="OMPL random seed (default 1)")
    p.add_argument(
        "--witness-budget",
        type=float,
        default=10.0,
        metavar="S",
        help="OMPL budget per query, s, on every scenario twinarm failed: a solved one "
        "witnesses that a motion exists; 0 skips (default 10)",
    )
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run the evaluation described by ``args``; returns the exit status."""
    from twinarm.evaluation import plots, report, runner, suite
    from twinarm.evaluation.scenarios import ScenarioError
    from twinarm.planner import PlanningError

    if args.count < 1 or args.jobs < 1 or args.ompl < 0 or args.ompl_budget <= 0:
        return _usage("--count and --jobs must be >= 1, --ompl >= 0, --ompl-budget > 0")
    if args.witness_budget < 0:
        return _usage("--witness-budget must be >= 0")
    families = tuple(args.families or suite.FAMILIES)
    try:
        chosen = (
            suite.load(args.suite, args.preset)
            if args.suite
            else suite.generate(args.preset, args.count, args.seed, families)
        )
    except (OSError, ValueError, KeyError, PlanningError, ScenarioError) as error:
        return _usage(str(error))
    if args.write_suite:
        suite.store(chosen, args.write_suite)
    args.out.mkdir(parents=True, exist_ok=True)
    model = chosen.model
    toppra_note = ""
    with_toppra = args.toppra
    if with_toppra:
        from twinarm.evaluation import toppra_ratio

        try:
            toppra_ratio.load()
        except toppra_ratio.ToppraUnavailableError as error:
            toppra_note, with_toppra = str(error), False
    else:
        toppra_note = "skipped (--no-toppra)"
    bar = None if args.quiet else runner.ProgressBar("twinarm")
    outcomes = runner.run(
        model, chosen.scenarios, jobs=args.jobs, with_toppra=with_toppra, progress=bar
    )
    ompl = None
    if args.ompl:
        from twinarm.evaluation import ompl_rrt

        picked = spread(len(chosen.scenarios), args.ompl)

        ompl = ompl_rrt.evaluate(
            model,
            [chosen.scenarios[i] for i in picked],
            [outcomes[i] for i in picked],
            budget=args.ompl_budget,
            seed=args.ompl_seed,
            progress=None if args.quiet else runner.ProgressBar("ompl   "),
        )
    witnesses = None
    if args.witness_budget > 0:
        from twinarm.evaluation import ompl_rrt

        failed = [s for s, o in zip(chosen.scenarios, outcomes, strict=True) if not o.ok]
        witnesses = ompl_rrt.witnesses(
            model, failed, budget=args.witness_budget, seed=args.ompl_seed
        )
    drawn: dict[str, int] = {}
    for outcome in outcomes:
        drawn[outcome.family] = drawn.get(outcome.family, 0) + 1
    described = {
        "model": model.name,
        "preset": chosen.preset,
        "seed": chosen.seed,
        "scenarios": len(chosen.scenarios),
        "families": drawn,
        "safety_distance": model.safety_distance,
        "units": model.units,
        "file": str(args.suite) if args.suite else None,
    }
    command = _command(args)
    document = report.summarise(outcomes, described, command, ompl, toppra_note, witnesses)
    figures = plots.write_figures(outcomes, args.out, model.safety_distance, model.units)
    report.write_json(document, args.out / "report.json")
    (args.out / "report.md").write_text(report.markdown(document, figures), encoding="utf-8")
    p = document["planner"]
    print(
        f"twinarm: {p['success']}/{p['scenarios']} planned, {p['checker_rejections']} "
        f"rejected by the checker; naive baseline collides in "
        f"{document['baseline']['collisions']}; report in {args.out / 'report.md'}"
    )
    for bug in document["checker_rejections"]:
        print(f"CHECKER REJECTS {bug['scenario']}: {bug['violations'][0]}", file=sys.stderr)
    return EXIT_BUG if document["checker_rejections"] else EXIT_OK


def _command(args: argparse.Namespace) -> str:
    """The command line that repeats this run (every option spelled out)."""
    words = ["twinarm", "evaluate"]
    if args.suite:
        words += ["--suite", str(args.suite)]
    else:
        words += ["--preset", args.preset, "--count", str(args.count), "--seed", str(args.seed)]
        if args.families:
            words += ["--families", *args.families]
    words += ["--jobs", str(args.jobs), "--ompl", str(args.ompl)]
    if args.ompl:
        words += ["--ompl-budget", f"{args.ompl_budget:g}", "--ompl-seed", str(args.ompl_seed)]
    words += ["--witness-budget", f"{args.witness_budget:g}"]
    if not args.toppra:
        words.append("--no-toppra")
    return shlex.join(words)


def spread(total: int, count: int) -> list[int]:
    """``count`` indices (at most ``total``) spread evenly over ``range(total)``, first and
    last included, so that every family of a generated suite is among them (the evaluation's
    :func:`twinarm.evaluation.suite.spread`, imported when called)."""
    from twinarm.evaluation.suite import spread as evenly

    return evenly(total, count)


def _usage(message: str, command: str = "evaluate") -> int:
    """Print ``message`` (escaped: it may quote a log or a file) and return the usage status."""
    print(f"twinarm {command}: {printable(message)}", file=sys.stderr)
    return EXIT_USAGE


# --- render -----------------------------------------------------------------------------------


def add_render_parser(commands: Any) -> None:
    """Register ``render`` on the ``twinarm`` subcommands."""
    p = commands.add_parser(
        "render",
        help="draw a plan reply as a PNG",
        description="Draw both arms' link capsules, tools and held objects at several "
        "instants with the surroundings and the request's obstacles, the wrist paths and the "
        "intermediate points in 3D, and the least surface gap of each kind over time "
        "against the safety distance. The plan is a reply as JSON (twinarm plan "
        "--json) or the --index-th plan reply of a service log (--log).",
    )
    p.add_argument("plan", nargs="?", type=Path, metavar="PLAN.json", help="a plan reply as JSON")
    p.add_argument("--log", type=Path, metavar="LOG.mcap", help="take the reply from a log")
    p.add_argument(
        "--index", type=int, default=0, help="which plan reply of the log, from 0 (default 0)"
    )
    p.add_argument(
        "--model",
        "-m",
        help="model preset or .json/.toml file (default: the log's model, else the default preset)",
    )
    p.add_argument(
        "--scene",
        type=Path,
        metavar="FILE",
        help="scene file of the request (as for twinarm plan --scene): its obstacles and held "
        "objects are drawn and checked (default: the logged request's)",
    )
    p.add_argument("--instants", type=int, default=5, help="instants drawn (default 5)")
    p.add_argument(
        "--output", "-o", type=Path, default=Path("plan.png"), help="PNG file (default plan.png)"
    )
    p.set_defaults(run=run_render)


def run_render(args: argparse.Namespace) -> int:
    """Draw the plan described by ``args``; returns the exit status."""
    from twinarm.evaluation import _extras as extras
    from twinarm.evaluation import plots, render

    if (args.plan is None) == (args.log is None):
        return _usage("give PLAN.json or --log LOG.mcap (one of them)", "render")
    if not plots.available():
        return _usage(f"matplotlib is not installed: {extras.install_hint(extras.PLOT)}", "render")
    try:
        if args.log is not None:
            reply, model_doc, scene = render.load_logged_reply(args.log, args.index)
        else:
            reply, model_doc, scene = render.load_reply(args.plan), None, {}
        if args.scene is not None:
            from ._scene_file import read_scene

            scene = read_scene(args.scene)
        if args.model or model_doc is None:
            model_doc = _model_document(args.model or "default")
        out = render.draw(model_doc, reply, args.output, args.instants, scene=scene)
    except (OSError, ValueError, KeyError) as error:
        return _usage(str(error), "render")
    print(f"wrote {out}")
    return EXIT_OK


def _model_document(name: str) -> dict[str, Any]:
    from twinarm.planner import PRESETS, PlanningError, load_model, preset

    try:
        model = preset(name) if name in PRESETS else load_model(name)
    except PlanningError as error:
        raise ValueError(error.message) from error
    return model.to_document()


__all__ = [
    "EXIT_BUG",
    "EXIT_OK",
    "EXIT_USAGE",
    "add_parser",
    "add_render_parser",
    "run",
    "run_render",
    "spread",
]
