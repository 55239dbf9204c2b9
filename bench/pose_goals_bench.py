"""Goals as hand poses on both presets: success, pose error, checker rejections, the chosen
goal's motion against the motion to the drawn configuration, and the planning time against the
same scenarios with the joint goal (:mod:`twinarm.evaluation._pose_goals`).

    python bench/pose_goals_bench.py [--count 100] [--seed 0]

Runs in this process, one scenario at a time (the times are the planner's own, on a machine
that may be shared); prints one block per preset.
"""

from __future__ import annotations

import argparse

from twinarm.evaluation import _pose_goals as pose_goals
from twinarm.evaluation.report import machine_note
from twinarm.planner import preset

PRESETS = ("default", "paper")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=100, help="scenarios per preset")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(machine_note())
    for name in PRESETS:
        model = preset(name)
        scenarios = pose_goals.pose_scenarios(model, args.count, args.seed)
        pose_goals.evaluate(model, scenarios[0])  # warm up (imports, caches)
        outcomes = [pose_goals.evaluate(model, s) for s in scenarios]
        print(
            pose_goals.format_summary(
                f"{name} ({model.name}, seed {args.seed})", pose_goals.summarise(outcomes)
            )
        )
        for o in outcomes:
            if o.code is not None or o.violations:
                print(f"  {o.name}: {o.code} {o.message[:160]} {o.violations[:1]}")


if __name__ == "__main__":
    main()
