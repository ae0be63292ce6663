"""The progress bar of a lab scene under ``bfsim run`` (delivery, pile, bed).

A delivery scene counts simulated seconds against the charge time plus the longest drain
(``delivery.drain_s``; the drain may end sooner, when nothing has crossed the plane for 2 s),
with the parcels alive and the tonnes inserted and delivered; a pile or bed scene counts
engine steps against its stages' sum.  tqdm supplies the rate and the ETA.  When stderr is
not a terminal (a log file) the same figures come as plain lines, at most one per minute of
wall time (coupling/progress_lines.py), as for the cycle's bar (coupling.writers.ProgressWriter).
"""

from __future__ import annotations

import sys

from .progress_lines import ProgressLines


class LabProgress:
    """Callable handed to ``charging.dem.lab.run_lab_case(progress=...)``."""

    def __init__(self, case, enabled: bool | None = None, file=None, every_s: float = 60.0):
        """enabled: True a bar, False nothing, None (the default) a bar on a terminal and plain
        lines every ``every_s`` of wall time otherwise."""
        self.case = case
        self.file = sys.stderr if file is None else file
        self.enabled = self.file.isatty() if enabled is None else enabled
        self.lines = (ProgressLines(case.scene.name, every_s=every_s, file=self.file)
                      if enabled is None and not self.enabled else None)
        self.bar = None
        self._last = None                  # the last report's (done, total, unit, postfix, fmt)

    def _open(self, total: float, unit: str, initial: float = 0) -> None:
        """``initial``: where a resumed scene starts (tqdm's rate and ETA count from there)."""
        from tqdm import tqdm
        self.bar = tqdm(total=total, unit=unit, file=self.file, desc=self.case.scene.name, dynamic_ncols=True,
                        initial=initial)

    def __call__(self, *args) -> None:
        if self.lines is not None:
            self._line(*args)
            return
        if not self.enabled:
            return
        if len(args) == 1:                 # delivery: a dict of the stream's state
            d = args[0]
            if self.bar is None:              # a resumed scene's first report is past 0 s
                total = round(d["charge_s"] + self.case.delivery.drain_s, 1)
                self._open(total, "s", initial=min(round(d["time_s"], 1), total))
            self.bar.n = min(round(d["time_s"], 1), self.bar.total)
            self.bar.set_postfix_str(f"{d['alive']:,} parcels alive, {d['inserted_kg'] / 1e3:.2f} t in, "
                                     f"{d['delivered_kg'] / 1e3:.2f} t delivered", refresh=False)
        else:                              # pile or bed: (stage, engine)
            stage, eng = args
            if self.bar is None:
                if self.case.scene.kind == "pile":
                    steps = self.case.pile.settle_steps + self.case.pile.collapse_steps
                else:
                    steps = self.case.bed.damped_steps + self.case.bed.free_steps
                self._open(steps, "step")
            self.bar.n = min(eng.steps_done, self.bar.total)
            self.bar.set_postfix_str(f"{stage}, {len(eng.particles):,} particles", refresh=False)
        self.bar.refresh()

    def _line(self, *args) -> None:
        if len(args) == 1:
            d = args[0]
            rep = (d["time_s"], d["charge_s"] + self.case.delivery.drain_s, "s",
                   f"{d['alive']:,} parcels alive, {d['inserted_kg'] / 1e3:.2f} t in, "
                   f"{d['delivered_kg'] / 1e3:.2f} t delivered", ".1f")
        else:
            stage, eng = args
            if self.case.scene.kind == "pile":
                steps = self.case.pile.settle_steps + self.case.pile.collapse_steps
            else:
                steps = self.case.bed.damped_steps + self.case.bed.free_steps
            rep = (eng.steps_done, steps, "steps", f"{stage}, {len(eng.particles):,} particles", ",d")
        self._last = rep
        done, total, unit, post, fmt = rep
        self.lines.report(done, total, unit, post, fmt=fmt)

    def _close_line(self, summary: dict | None) -> None:
        """The final line: where the scene ended (or the last report, if it stopped early)."""
        if self._last is None:
            if summary is None or self.case.scene.kind != "delivery":
                return
            self._last = (0.0, 0.0, "s", "", ".1f")   # a scene that ended before its first report
        done, total, unit, post, fmt = self._last
        if summary is not None:
            if self.case.scene.kind == "delivery":
                done = total = summary["simulated_time_s"]
                m = summary.get("mass", {})
                if "inserted_kg" in m and "delivered_kg" in m:
                    post = f"{m['inserted_kg'] / 1e3:.2f} t in, {m['delivered_kg'] / 1e3:.2f} t delivered, done"
            else:
                done = min(summary["steps"], total)
                post += ", done"
        self.lines.report(done, total, unit, post, final=True, fmt=fmt)
        self._last = None

    def close(self, summary: dict | None = None) -> None:
        """Close the bar; with the scene's summary, first show where it ended (the last report
        can be up to a second of wall time old, and a drain may end before its limit)."""
        if self.lines is not None:
            self._close_line(summary)
            return
        if self.bar is not None:
            if summary is not None:
                if self.case.scene.kind == "delivery":
                    self.bar.total = self.bar.n = round(summary["simulated_time_s"], 1)
                    m = summary.get("mass", {})
                    if "inserted_kg" in m and "delivered_kg" in m:
                        self.bar.set_postfix_str(f"{m['inserted_kg'] / 1e3:.2f} t in, "
                                                 f"{m['delivered_kg'] / 1e3:.2f} t delivered", refresh=False)
                else:
                    self.bar.n = min(summary["steps"], self.bar.total)
                self.bar.refresh()
            self.bar.close()
            self.bar = None
