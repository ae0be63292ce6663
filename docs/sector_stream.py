"""Sector runs against the mean of full-furnace runs, dump by dump, all read by one surface
estimator (docs/validation.md, "Off the axis"; docs/physics.md, "A sector's stream").

    .venv/bin/python docs/sector_stream.py --full-runs results/demo-dem-360 results/demo-dem-360-seed2 \\
        --runs results/demo-dem-fix results/demo-dem-gated-s1 results/demo-dem-gated-s2

Every run's parcels after dump k (`checkpoints/dem_0000k.h5`) are read by the current cell rule
(`charging.dem_surface.surface_sectors`, through `sector_surface.estimates`), over 24 bins.  The
reference is the mean over the `--full-runs` of their z(r).  Printed per dump and run (the
full runs too, which shows the seeds' own scatter about their mean): the mean of z − reference
at r = 1.0–3.9 m (`--r-lo-m`, `--r-hi-m`), its range there, the mean at r > 4.0 m (`--r-out-m`),
the volume above the set point (`--base-m`), and the descent that followed the dump
(`summary.json` `wait_s` of the next dump); then each run's gas after each cycle it holds.
Dumps are those whose checkpoints all the full runs hold; a run without dump k's checkpoint is
left out of it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "docs"))

from sector_surface import estimates, read_run, volume_above_m3  # noqa: E402


def compare(full: list[dict], runs: list[dict], n_bins: int, r_lo_m: float, r_hi_m: float,
            r_out_m: float, base_m: float) -> list[dict]:
    """One row per (dump, run): the statistics the module docstring lists."""
    n = min(len(f["summary"]["dumps"]) for f in full)
    r_max = full[0]["r_max_m"]
    rows = []
    for k in range(1, n + 1):
        z = {}
        for run in full + runs:
            cp = run["path"] / "checkpoints" / f"dem_{k:05d}.h5"
            if cp.exists():
                e = estimates(cp, run["sector_deg"], r_max, n_bins)
                r, z[run["name"]] = e["r_m"], e["30-deg cells"]
        if any(f["name"] not in z for f in full):    # a stopped full run: its summary holds no more checkpoints
            break
        ref = np.mean([z[f["name"]] for f in full], axis=0)
        mid, out = (r >= r_lo_m) & (r <= r_hi_m), r > r_out_m
        for run in full + runs:
            if run["name"] not in z:
                continue
            d = z[run["name"]] - ref
            dumps = run["summary"]["dumps"]
            rows.append({"dump": k, "run": run["name"], "full": run in full,
                         "mid_mean_m": float(np.nanmean(d[mid])), "mid_min_m": float(np.nanmin(d[mid])),
                         "mid_max_m": float(np.nanmax(d[mid])), "out_mean_m": float(np.nanmean(d[out])),
                         "volume_m3": volume_above_m3(r, z[run["name"]], base_m, r_max),
                         "next_wait_s": float(dumps[k]["wait_s"]) if len(dumps) > k else None})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full-runs", nargs="+", required=True, help="bfsim run folders of the full furnace (seeds)")
    ap.add_argument("--runs", nargs="+", required=True, help="bfsim run folders of sector variants")
    ap.add_argument("--bins", type=int, default=24)
    ap.add_argument("--r-lo-m", type=float, default=1.0)
    ap.add_argument("--r-hi-m", type=float, default=3.9)
    ap.add_argument("--r-out-m", type=float, default=4.0)
    ap.add_argument("--base-m", type=float, default=-1.5)
    a = ap.parse_args(argv)
    full, runs = [read_run(Path(p)) for p in a.full_runs], [read_run(Path(p)) for p in a.runs]
    rows = compare(full, runs, a.bins, a.r_lo_m, a.r_hi_m, a.r_out_m, a.base_m)
    print(f"z − mean of the full runs [m]: mean (range) at r = {a.r_lo_m:g}–{a.r_hi_m:g} m, mean at r > {a.r_out_m:g} m; "
          f"volume above {a.base_m:g} m; the descent after the dump")
    for row in rows:
        wait = f"{row['next_wait_s']:.0f} s" if row["next_wait_s"] is not None else "–"
        print(f"dump {row['dump']}  {row['run']:24s} {row['mid_mean_m']:+.3f} ({row['mid_min_m']:+.2f} to "
              f"{row['mid_max_m']:+.2f})  {row['out_mean_m']:+.3f}  {row['volume_m3']:.1f} m3  {wait}"
              + ("  (full)" if row["full"] else ""))
    print("gas after each cycle: Δp [Pa], centre / wall flow index")
    for run in full + runs:
        gas = [f"{c['pressure_drop_pa']:,.0f}, {c['centre_flow_index']:.2f} / {c['wall_flow_index']:.2f}"
               for c in run["summary"].get("cycles", []) if c.get("pressure_drop_pa") is not None]
        print(f"  {run['name']:24s} " + ("; ".join(gas) if gas else "–"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
