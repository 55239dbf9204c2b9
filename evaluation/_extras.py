"""The optional dependency groups ("extras") of the package, and how to install one.

``plot`` (matplotlib) draws: ``twinarm render`` and the evaluation's histograms. ``eval``
(matplotlib, toppra, OMPL) runs the evaluation's comparisons. ``bench`` (toppra) serves the
benchmark scripts of a source checkout.
"""

from __future__ import annotations

PLOT = "plot"
"""matplotlib: ``twinarm render`` and the evaluation's PNG histograms."""
EVAL = "eval"
"""matplotlib, toppra and OMPL: ``twinarm evaluate`` with its comparisons and figures."""


def install_hint(extra: str) -> str:
    """The commands that install ``extra``: for the installed package, then for a checkout."""
    return f"pip install 'twinarm[{extra}]' (in a source checkout: pip install -e '.[{extra}]')"


__all__ = [
    "EVAL",
    "PLOT",
    "install_hint",
]
