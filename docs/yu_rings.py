"""Seed 001 §4.3.2's ring coverage, from yu-1to10 runs' summary.json.

    .venv/bin/python docs/yu_rings.py RESULTS_DIR [RESULTS_DIR ...]     # e.g. results/yu-1to10

Per run: the coke after dump 2 and the pellets after dumps 3 and 4 as mass per area of each
division (kg/m², from `dumps[k].division_coke_kg` / `division_ore_kg` over the division's
annulus area), and the share of the charged pellet mass that lies in the divisions of the outer
third of the radius (inner edge ≥ 2R/3; seed 001: the first pellet ring "covers about a third of the radius") and
in those of the outer half (inner edge ≥ R/2; the second ring extends the cover "to about half").
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np


def coverage(summary: dict) -> dict:
    d = summary["dumps"]
    e = np.asarray(d[0]["division_edges_m"], float)
    area = np.pi * (e[1:] ** 2 - e[:-1] ** 2)
    inner = e[:-1]
    radius = e[-1]
    out = {"edges_m": e, "coke_after_2": np.asarray(d[1]["division_coke_kg"], float) / area}
    for k in (2, 3):
        ore = np.asarray(d[k]["division_ore_kg"], float)
        out[f"ore_after_{k + 1}"] = ore / area
        out[f"outer_third_after_{k + 1}"] = float(ore[inner >= 2.0 * radius / 3.0 - 1e-9].sum() / ore.sum())
        out[f"outer_half_after_{k + 1}"] = float(ore[inner >= radius / 2.0 - 1e-9].sum() / ore.sum())
    return out


def main(dirs: list[Path]) -> None:
    for d in dirs:
        c = coverage(json.loads((d / "summary.json").read_text()))
        e = c["edges_m"]
        print(f"`{d}` (`docs/yu_rings.py`)\n")
        print("| r (m) | " + " | ".join(f"{a:.2f}–{b:.2f}" for a, b in zip(e[:-1], e[1:])) + " |")
        print("|---|" + "---|" * (len(e) - 1))
        for key, label in (("coke_after_2", "coke after dump 2 (kg/m²)"), ("ore_after_3", "pellets after dump 3 (kg/m²)"),
                           ("ore_after_4", "pellets after dump 4 (kg/m²)")):
            print(f"| {label} | " + " | ".join(f"{v:.1f}" for v in c[key]) + " |")
        print(f"\npellet mass in the divisions of the outer third (r ≥ 2R/3): {c['outer_third_after_3']:.2f} after dump 3, "
              f"{c['outer_third_after_4']:.2f} after dump 4; in the outer half (r ≥ R/2): "
              f"{c['outer_half_after_3']:.2f} after dump 3, {c['outer_half_after_4']:.2f} after dump 4\n")


if __name__ == "__main__":
    main([Path(a) for a in sys.argv[1:]])
