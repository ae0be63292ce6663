"""What the chute's step per run chunk (``chute.max_wall_step_m``) costs in accuracy and time.

Runs a delivery scene (default tata-d1-hybrid, 3× parcels, 16 t, about a minute each on one
core) at wall steps given as multiples of the scene's default (0.04 × the largest parcel
radius, ``charging.dem.delivery.wall_step_m``) and with several seeds, and prints per run the
mean ring CoV, the mass-weighted CoV, the centroid offset and the wall time.  The step is
set past the load-time bound (0.5 × run.overlap_guard × the smallest radius) only with
``--past-bound``: such a run is what the bound refuses, shown to see where it breaks.

    .venv/bin/python benchmarks/delivery_wall_step.py [--case cases/tata/tata-d1-hybrid.toml]
        [--multiples 0.5,1,1.95,4] [--seeds 0,100] [--past-bound] [--json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("NUMBA_CACHE_DIR", str(ROOT / ".numba_cache"))

from cases.lab_schema import load_lab_case  # noqa: E402
from charging.dem.delivery import parcels_of, run_delivery, wall_step_m  # noqa: E402


def one(case, step_m: float, seed_offset: int) -> dict:
    c = dataclasses.replace(case, chute=dataclasses.replace(case.chute, max_wall_step_m=step_m),
                            scene=dataclasses.replace(case.scene, seed=case.scene.seed + seed_offset))
    t0 = time.perf_counter()
    row = dict(step_m=step_m, seed=c.scene.seed)
    try:
        r = run_delivery(c)
    except RuntimeError as exc:          # the overlap guard (past the bound)
        return row | dict(stopped=str(exc).splitlines()[0][:160], wall_s=time.perf_counter() - t0)
    f = r["figures"]
    return row | dict(mean_cov=f["mean_cov"], mass_weighted_cov=f["mass_weighted_cov"],
                      centroid_offset_m=f["centroid_offset_m"], wall_s=time.perf_counter() - t0)


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(ROOT / "cases" / "tata" / "tata-d1-hybrid.toml"))
    ap.add_argument("--multiples", default="0.5,1,1.95,4")
    ap.add_argument("--seeds", default="0,100")
    ap.add_argument("--past-bound", action="store_true")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    case = load_lab_case(a.case)
    radius = 0.5 * np.asarray(parcels_of(case).parcel_diameter_m, float)
    default = wall_step_m(dataclasses.replace(case, chute=dataclasses.replace(case.chute, max_wall_step_m=0.0)),
                          radius)
    bound = 0.5 * case.run.overlap_guard * float(radius.min())
    print(f"{Path(a.case).name}: default step {default:.5g} m, bound {bound:.5g} m", flush=True)
    rows = []
    for k in (float(x) for x in a.multiples.split(",")):
        if k * default > bound * (1 + 1e-12) and not a.past_bound:
            print(f"  x{k:g}: {k * default:.4g} m is past the bound; skipped (--past-bound runs it)")
            continue
        for s in (int(x) for x in a.seeds.split(",")):
            row = one(case, k * default, s) | dict(multiple=k)
            rows.append(row)
            print("  " + (json.dumps(row) if a.json else
                          f"x{k:<5g} step {row['step_m']:.5f} m  seed {row['seed']}  " +
                          (f"STOPPED: {row['stopped']}" if "stopped" in row else
                           f"mean ring CoV {row['mean_cov']:.4f}  mass-weighted {row['mass_weighted_cov']:.4f}  "
                           f"centroid {row['centroid_offset_m']:.4f} m") + f"  wall {row['wall_s']:.1f} s"),
                  flush=True)
    return rows


if __name__ == "__main__":
    main()
