"""The stock line of a sector run and of a full-furnace run read by one estimator
(docs/validation.md, "Off the axis: the surface estimate, then the descent").

    .venv/bin/python docs/sector_surface.py --sector-run results/demo-dem --full-run results/demo-dem-360

For every dump both runs hold, the parcels of the runs' checkpoints (`checkpoints/dem_0000k.h5`)
are read by `charging.dem_surface.polar_surface` with two cell rules: 12 azimuthal cells
over the run's angle (every run before 2026-12-24) and cells about 30 deg wide
(`surface_sectors`, the rule since).  Printed per dump: the volume above the throat's set
point (−1.5 m here: `--base-m`) under each estimate, binned over the 24 surface bins
(`--bins`), and the mean difference of the stock lines at r = 1.0–3.9 m (`--r-lo-m`,
`--r-hi-m`).  The sector's angle is read from the run's case (`case_file`).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def estimates(checkpoint: Path, sector_deg: float, r_max_m: float, n_bins: int) -> dict[str, np.ndarray]:
    """z(r) at the bin centres of a checkpoint's parcels by the old and the current cell rule."""
    from charging.dem_surface import polar_surface, surface_sectors
    with h5py.File(checkpoint, "r") as f:
        pos, rad = f["particles/position_m"][:], f["particles/radius_m"][:]
    centres, old, _ = polar_surface(pos, rad, r_max_m, n_bins, 12, sector_deg)
    _, new, _ = polar_surface(pos, rad, r_max_m, n_bins, surface_sectors(sector_deg), sector_deg)
    return {"r_m": centres, "12 cells": old, "30-deg cells": new}


def volume_above_m3(r_m: np.ndarray, z_m: np.ndarray, base_m: float, r_max_m: float) -> float:
    """Σ 2π r Δr (z − base) over the bins (NaN bins, inside a sector's pole, count as base)."""
    dr = r_max_m / len(r_m)
    return float(np.sum(2.0 * math.pi * r_m * dr * np.nan_to_num(z_m - base_m, nan=0.0)))


def read_run(path: Path) -> dict:
    """A `bfsim run` folder: its summary, its case's sector angle and throat radius."""
    from cases import load_case
    s = json.loads((path / "summary.json").read_text())
    case = load_case(ROOT / s["case_file"])
    return {"path": path, "name": path.name, "summary": s, "sector_deg": case.dem.sector_deg,
            "r_max_m": case.furnace.throat_radius_m}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sector-run", required=True)
    ap.add_argument("--full-run", required=True)
    ap.add_argument("--base-m", type=float, default=-1.5)
    ap.add_argument("--bins", type=int, default=24)
    ap.add_argument("--r-lo-m", type=float, default=1.0)
    ap.add_argument("--r-hi-m", type=float, default=3.9)
    a = ap.parse_args(argv)
    runs = {}
    for key, path in (("sector", Path(a.sector_run)), ("full", Path(a.full_run))):
        run = read_run(path)
        runs[key] = (path, run["sector_deg"], run["r_max_m"], len(run["summary"]["dumps"]))
    n = min(v[3] for v in runs.values())
    r_max = runs["full"][2]
    print(f"volume above z = {a.base_m:g} m [m3] (12 cells / 30-deg cells) and the full run minus the sector run, "
          f"mean over r = {a.r_lo_m:g}-{a.r_hi_m:g} m [m]")
    for k in range(1, n + 1):
        est = {key: estimates(p / "checkpoints" / f"dem_{k:05d}.h5", sec, r_max, a.bins)
               for key, (p, sec, _r, _n) in runs.items()}
        r = est["full"]["r_m"]
        band = (r >= a.r_lo_m) & (r <= a.r_hi_m)
        line = [f"dump {k}:"]
        for key in ("sector", "full"):
            v = [volume_above_m3(r, est[key][rule], a.base_m, r_max) for rule in ("12 cells", "30-deg cells")]
            line.append(f"{key} {v[0]:.1f} / {v[1]:.1f}")
        for rule in ("12 cells", "30-deg cells"):
            d = est["full"][rule] - est["sector"][rule]
            line.append(f"full − sector, {rule}: {np.nanmean(d[band]):+.3f}")
        print("  ".join(line))
    return 0


if __name__ == "__main__":
    sys.exit(main())
