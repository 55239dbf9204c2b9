"""The caller's deadline for one request, checked while it is planned.

Planning stops when the deadline passes: :meth:`Meter.check` is called between candidates, before
each level of the verification's subdivision, in every validity call of the searches and between
the rounds of the time law, and raises ``DEADLINE_EXCEEDED``. The deadline is an absolute
``time.monotonic()`` value (s); on Linux that clock is system-wide, so a deadline set by one
process holds in another. A meter without a deadline never stops anything.

The arithmetic work of a request is bounded without a clock, by constants of the modules that
do it (each a count of configurations, 14 joints whose 16 link pairs are measured):

* a motion has at most :data:`~._samples.MAX_SAMPLES` samples (``WORK_LIMIT`` beyond, naming
  the scales and the sample period), and a request whose straight line already needs more is
  refused before any candidate runs;
* one motion's check subdivides into at most :data:`~._verification.MAX_REFINED_ROWS` more,
  :data:`~._verification.MAX_SUBDIVISION_DEPTH` levels deep (``WORK_LIMIT`` beyond, naming the
  safety distance);
* one search's validity checker certifies at most :data:`~._validity.MAX_CERTIFY_ROWS` between
  edge ends; the fallback's search (:mod:`._search`) has six such checkers, runs at most
  :data:`~._search.MAX_ROUNDS` rounds of bounded iterations, and stops at ``options.budget``;
* a request verifies a bounded number of motions (a candidate each, the paper's push
  distances and their blended and sharp variants, the shortened paths).
"""

from __future__ import annotations

import time

from ._errors import DEADLINE_EXCEEDED, PlanningError


class Meter:
    """The deadline of one request and what is running under it.

    Attributes:
        deadline: ``time.monotonic()`` value (s) after which planning stops; ``None``: never.
        started: ``time.monotonic()`` value (s) when planning began.
        candidate: the candidate running (see :data:`~._result.STRATEGIES`), for the message.
    """

    __slots__ = ("candidate", "deadline", "started")

    def __init__(self, deadline: float | None = None, started: float | None = None) -> None:
        self.deadline = deadline
        self.started = time.monotonic() if started is None else started
        self.candidate = "start"

    def check(self) -> None:
        """Raise ``DEADLINE_EXCEEDED`` if the deadline has passed."""
        if self.deadline is None:
            return
        now = time.monotonic()
        if now > self.deadline:
            raise deadline_exceeded(now - self.started, self.candidate)


def deadline_exceeded(elapsed: float, candidate: str) -> PlanningError:
    """The refusal of a request whose deadline passed after ``elapsed`` s of planning, while
    ``candidate`` ran."""
    return PlanningError(
        DEADLINE_EXCEEDED,
        f"planning stopped after {elapsed:.3f} s, past the request's deadline, while the "
        f"{candidate} candidate ran",
        {"elapsed": elapsed, "candidate": candidate},
    )


__all__ = [
    "Meter",
    "deadline_exceeded",
]
