"""mio-1to3 runs side by side, division by division, after the sinter dump (docs/cases.md,
"The DEM without the size drift" and "The DEM on a flat initial bed").

    .venv/bin/python docs/mio_variants.py LABEL=RUN_DIR [LABEL=RUN_DIR ...]
        # e.g. shipped=results/mio-1to3 "size_drift = 0=results/mio-drift0" "flat bed=results/mio-flatbed"

Each RUN_DIR holds a whole-cycle run's `summary.json`; its last dump gives, per division of
`output.division_width_m`, d_norm (`d_norm_divisions`), the mean sinter diameter
(`division_ore_d_mean_mm`), the sinter and coke masses (`division_ore_kg`, `division_coke_kg`)
and O/C (`o_c_divisions`).  Printed: one Markdown table, a row per quantity and run, and below it
each run's seed, the dumps' wall time and particle-steps, the parcel mass balance and the
largest contact overlap.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROWS = (("d_norm", "d_norm_divisions", ".3f"), ("mean sinter d (mm)", "division_ore_d_mean_mm", ".1f"),
        ("sinter in the division (kg)", "division_ore_kg", ",.0f"), ("coke in the division (kg)", "division_coke_kg", ",.0f"),
        ("O/C", "o_c_divisions", ".2f"))


def _fmt(v, f: str) -> str:
    return "–" if v is None else format(v, f)


def table(runs: list[tuple[str, Path]]) -> str:
    sums = [(label, json.loads((d / "summary.json").read_text())) for label, d in runs]
    n = len(sums[0][1]["dumps"][-1]["d_norm_divisions"])
    lines = ["| quantity, run | " + " | ".join(str(k + 1) for k in range(n)) + " |", "|---" * (n + 1) + "|"]
    for words, key, f in ROWS:
        for label, s in sums:
            lines.append(f"| {words}, {label} | " + " | ".join(_fmt(v, f) for v in s["dumps"][-1][key]) + " |")
    lines.append("")
    for label, s in sums:
        dumps = s["dumps"]
        bal = s.get("conservation", {})
        dem = [d.get("dem", {}) for d in dumps]
        ov = max((x.get("max_overlap_ratio") or 0.0) for x in dem) if dem else None
        steps = sum((x.get("particle_steps") or 0) for x in dem)
        lines.append(f"* {label}: seed {s['seed']}, dumps' wall time {sum(d['wall_s'] for d in dumps):,.0f} s, "
                     f"{steps / 1e6:,.0f} M particle-steps, parcel mass balance "
                     f"{_fmt(bal.get('parcel_mass_rel_error'), '.1e')}, largest overlap / R {_fmt(ov, '.2f')}")
    return "\n".join(lines)


if __name__ == "__main__":
    pairs = [a.rsplit("=", 1) for a in sys.argv[1:]]   # a label may hold "="
    if not pairs or any(len(p) != 2 for p in pairs):
        sys.exit("usage: mio_variants.py LABEL=RUN_DIR [LABEL=RUN_DIR ...]")
    print(table([(label, Path(d)) for label, d in pairs]))
