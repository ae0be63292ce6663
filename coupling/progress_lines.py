"""Progress as plain lines, for a run whose stderr is a log file, not a terminal.

``nohup bfsim run CASE.toml > run.log 2>&1 &`` has no terminal for a progress bar, and a
bar written to a file is one long line of carriage returns.  So when stderr is not a
terminal, `bfsim run` writes a line like

    2026-12-23 15:04:10 UTC tata-d5-hybrid: 19.9/88.0 s (23 %), 12,018 parcels alive, ...;
    1.00 s per wall min, ETA 16:12 UTC (68 min)

at most once per ``every_s`` of wall time (``--log-every-min``, default 1 min), and always
the last one (the end of a dump or of a scene).  Nothing is written before ``every_s`` has
passed, so a run shorter than that writes only its final line.  The rate and the ETA count
from the first report of this process, so a resumed run's ETA is not the rate of the work
done before the stop (as with the bars, coupling/lab_progress.py).
"""

from __future__ import annotations

import sys
import time
from datetime import datetime, timedelta, timezone


def _utc_now() -> datetime:
    return datetime.now(timezone.utc)


def _span(s: float) -> str:
    """A wall-time span for the ETA: seconds under 90 s, minutes under 2 h, then hours."""
    if s < 90.0:
        return f"{s:.0f} s"
    if s < 7200.0:
        return f"{s / 60.0:.0f} min"
    return f"{s / 3600.0:.1f} h"


class ProgressLines:
    """One stream of progress lines (a scene, or the dumps of a cycle run)."""

    def __init__(self, desc: str, *, every_s: float = 60.0, file=None, clock=time.monotonic, now=_utc_now):
        if not every_s >= 0.0:
            raise ValueError(f"every_s = {every_s}: must be >= 0")
        self.desc = desc
        self.every_s = float(every_s)
        self.file = sys.stderr if file is None else file
        self.clock, self.now = clock, now
        self.t0 = self.n0 = None
        self.last = clock()                # the first line comes every_s after this
        self.lines = 0

    def begin(self, done: float) -> None:
        """Count the rate from now, at ``done`` (a run that resumes after some dumps)."""
        self.t0, self.n0 = self.clock(), done

    def restart(self) -> None:
        """Count the rate and the ETA afresh (a new dump: its own simulated seconds)."""
        self.t0 = self.n0 = None

    def report(self, done: float, total: float, unit: str, postfix: str = "", *, final: bool = False,
               fmt: str = ".1f") -> bool:
        """Write a line if ``every_s`` has passed since the last line (or since the stream was
        made), or if ``final``; True if a line was written."""
        t = self.clock()
        if self.t0 is None:
            self.t0, self.n0 = t, done
        if not final and t - self.last < self.every_s:
            return False
        self.last = t
        pct = f" ({100.0 * done / total:.0f} %)" if total > 0 else ""
        text = f"{self.now():%Y-%m-%d %H:%M:%S} UTC {self.desc}: {done:{fmt}}/{total:{fmt}} {unit}{pct}"
        if postfix:
            text += f", {postfix}"
        dt, dn = t - self.t0, done - self.n0
        if dt > 0.0 and dn > 0.0 and not final:
            rate = dn / dt                                     # units per wall second
            left_s = max(total - done, 0.0) / rate
            eta = self.now() + timedelta(seconds=left_s)
            text += f"; {60.0 * rate:.3g} {unit} per wall min, ETA {eta:%H:%M} UTC ({_span(left_s)})"
        print(text, file=self.file, flush=True)
        self.lines += 1
        return True
