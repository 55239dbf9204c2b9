"""PNG histograms of an evaluation: min clearance, duration, planning time (matplotlib, lazily).

matplotlib is the ``plot`` extra (also in ``eval``); :func:`available` tells whether it can be
imported, and :func:`write_figures` returns a note instead of files when it cannot.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ._extras import PLOT, install_hint
from .runner import Outcome

BINS = 40
DPI = 80
"""Figures are small (a few tens of KB)."""


def available() -> bool:
    """matplotlib can be imported."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def pyplot() -> Any:
    """matplotlib.pyplot on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_figures(
    outcomes: list[Outcome], folder: Path, safety_distance: float, units: str
) -> list[str]:
    """Write the three histograms into ``folder``; returns their file names, or a one-item list
    with a note when matplotlib is missing."""
    if not available():
        return [f"matplotlib is not installed ({install_hint(PLOT)}): no PNG figures."]
    plt = pyplot()
    ok = [o for o in outcomes if o.ok]
    specs = [
        (
            "min_clearance.png",
            f"least link distance over the motion ({units})",
            [o.min_clearance for o in ok],
            [o.baseline_min_clearance for o in outcomes],
            safety_distance,
        ),
        (
            "duration.png",
            "trajectory duration (s)",
            [o.duration for o in ok],
            [o.baseline_duration for o in outcomes],
            None,
        ),
        (
            "planning_time.png",
            "planning time (ms, wall clock)",
            [o.wall * 1e3 for o in ok],
            None,
            None,
        ),
    ]
    names = []
    for name, label, mine, naive, line in specs:
        figure, axes = plt.subplots(figsize=(6, 3.2), dpi=DPI)
        data = [v for v in mine if v is not None]
        if data:
            axes.hist(data, bins=BINS, alpha=0.7, label=f"twinarm (n={len(data)})")
        if naive:
            axes.hist(naive, bins=BINS, alpha=0.5, label=f"naive straight line (n={len(naive)})")
        if line is not None:
            axes.axvline(line, color="red", linestyle="--", label="safety distance")
        axes.set_xlabel(label)
        axes.set_ylabel("scenarios")
        if data or naive:
            axes.legend(fontsize=8)
        else:
            axes.text(0.5, 0.5, "no successful plan", ha="center", transform=axes.transAxes)
        figure.tight_layout()
        figure.savefig(folder / name)
        plt.close(figure)
        names.append(name)
    return names


__all__ = [
    "BINS",
    "DPI",
    "available",
    "pyplot",
    "write_figures",
]
