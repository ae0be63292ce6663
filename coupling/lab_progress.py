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
        self._last = None                  # the last report's (done, total, unit, postfix), for the last line

    def _open(self, total: float, unit: str, initial: float = 0) -> None:
        """``initial``: where a resumed scene starts (tqdm's rate and ETA count from there)."""
        from tqdm import tqdm
        self.bar = tqdm(total=total, unit=unit, file=self.file, desc=self.case.scene.name, dynamic_ncols=True,
                        initial=initial)

    def _figures(self, *args) -> tuple[float, float, str, str]:
        """(done, total, unit, postfix) of a report: a delivery's dict of the stream's state, or a
        pile's or bed's (stage, engine).  The bar and the lines show the same figures."""
        if len(args) == 1:
            d = args[0]
            return (d["time_s"], d["charge_s"] + self.case.delivery.drain_s, "s",
                    f"{d['alive']:,} parcels alive, {d['inserted_kg'] / 1e3:.2f} t in, "
                    f"{d['delivered_kg'] / 1e3:.2f} t delivered")
        stage, eng = args
        if self.case.scene.kind == "pile":
            steps = self.case.pile.settle_steps + self.case.pile.collapse_steps
        else:
            steps = self.case.bed.damped_steps + self.case.bed.free_steps
        return eng.steps_done, steps, "step", f"{stage}, {len(eng.particles):,} particles"

    def _final(self, summary: dict, total: float, postfix: str) -> tuple[float, float, str | None]:
        """(done, total, postfix or None to keep the last) where the scene ended, from its summary."""
        if self.case.scene.kind == "delivery":
            m = summary.get("mass", {})
            post = (f"{m['inserted_kg'] / 1e3:.2f} t in, {m['delivered_kg'] / 1e3:.2f} t delivered"
                    if "inserted_kg" in m and "delivered_kg" in m else None)
            return summary["simulated_time_s"], summary["simulated_time_s"], post
        return min(summary["steps"], total), total, None

    def __call__(self, *args) -> None:
        if self.lines is None and not self.enabled:
            return
        done, total, unit, post = self._figures(*args)
        if self.lines is not None:
            self._last = (done, total, unit, post)
            self.lines.report(done, total, unit, post, fmt=".1f" if unit == "s" else ",d")
            return
        if unit == "s":
            done, total = round(done, 1), round(total, 1)
        if self.bar is None:                  # a resumed scene's first report is past 0 s
            self._open(total, unit, initial=min(done, total) if unit == "s" else 0)
        self.bar.n = min(done, self.bar.total)
        self.bar.set_postfix_str(post, refresh=False)
        self.bar.refresh()

    def close(self, summary: dict | None = None) -> None:
        """Close the bar, or write the last line; with the scene's summary, first show where it
        ended (the last report can be up to a second of wall time old, and a drain may end
        before its limit)."""
        if self.lines is not None:
            last = self._last
            if last is None and summary is not None and self.case.scene.kind == "delivery":
                last = (0.0, 0.0, "s", "")    # a scene that ended before its first report
            if last is not None:
                done, total, unit, post = last
                if summary is not None:
                    done, total, new = self._final(summary, total, post)
                    post = (new if new is not None else post) + ", done"
                self.lines.report(done, total, unit, post, final=True, fmt=".1f" if unit == "s" else ",d")
            self._last = None
            return
        if self.bar is not None:
            if summary is not None:
                done, total, post = self._final(summary, self.bar.total, "")
                if self.case.scene.kind == "delivery":
                    self.bar.total = round(total, 1)
                self.bar.n = round(done, 1) if self.case.scene.kind == "delivery" else done
                if post is not None:
                    self.bar.set_postfix_str(post, refresh=False)
                self.bar.refresh()
            self.bar.close()
            self.bar = None
