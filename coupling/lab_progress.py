"""The progress bar of a lab scene under ``bfsim run`` (delivery, pile, bed).

A delivery scene counts simulated seconds against the charge time plus the longest drain
(``delivery.drain_s``; the drain may end sooner, when nothing has crossed the plane for 2 s),
with the parcels alive and the tonnes inserted and delivered; a pile or bed scene counts
engine steps against its stages' sum.  tqdm supplies the rate and the ETA.  Quiet when
stderr is not a terminal, as the cycle's bar is (coupling.writers.ProgressWriter).
"""

from __future__ import annotations

import sys


class LabProgress:
    """Callable handed to ``charging.dem.lab.run_lab_case(progress=...)``."""

    def __init__(self, case, enabled: bool | None = None, file=None):
        self.case = case
        self.file = sys.stderr if file is None else file
        self.enabled = self.file.isatty() if enabled is None else enabled
        self.bar = None

    def _open(self, total: float, unit: str, initial: float = 0) -> None:
        """``initial``: where a resumed scene starts (tqdm's rate and ETA count from there)."""
        from tqdm import tqdm
        self.bar = tqdm(total=total, unit=unit, file=self.file, desc=self.case.scene.name, dynamic_ncols=True,
                        initial=initial)

    def __call__(self, *args) -> None:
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

    def close(self, summary: dict | None = None) -> None:
        """Close the bar; with the scene's summary, first show where it ended (the last report
        can be up to a second of wall time old, and a drain may end before its limit)."""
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
