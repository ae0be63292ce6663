"""When a writer rewrites a file that grows with the run: a share of the wall time.

summary.json and the ParaView collections (.pvd) list every dump so far, so rewriting them
after every dump costs O(n) at dump n and O(n^2) over a run: at 320 dumps of the demo the
summary alone took 23 of 56 s (under cProfile), and at 20,000 dumps (`case.cycles`' top) it
would take about a day (extrapolated, not run).  A `WallShare` schedule makes such a rewrite due only when the wall time since the last one
ended is at least its cost divided by `share`, so these rewrites take at most about `share` of
the run's wall time however long the run.  A short run (each rewrite a millisecond, each dump
tens of them) still rewrites after every dump.  What is written does not depend on the
schedule, only how often; every writer writes its file in full at the end of the run, at a
stop and at a checkpoint stop, so only a run killed outright (SIGKILL, a second Ctrl-C) can
leave one behind its checkpoints, and `--resume` writes it in full again.
"""

from __future__ import annotations

import time
from contextlib import contextmanager


class WallShare:
    """Due when (now - end of the last rewrite) >= (its wall cost) / share; due at first."""

    def __init__(self, share: float = 0.02, clock=time.perf_counter):
        if not 0.0 < share <= 1.0:
            raise ValueError(f"share {share}: must be in (0, 1]")
        self.share = share
        self.clock = clock
        self.cost_s = 0.0
        self.ended_s: float | None = None

    def due(self) -> bool:
        return self.ended_s is None or self.clock() - self.ended_s >= self.cost_s / self.share

    @contextmanager
    def timed(self):
        """Time a rewrite (the schedule's next due time follows from its cost)."""
        t0 = self.clock()
        yield
        self.ended_s = self.clock()
        self.cost_s = self.ended_s - t0
