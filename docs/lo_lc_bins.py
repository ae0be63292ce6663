"""What sets a DEM cycle's Lo/Lc scatter above the coke floor (docs/physics.md, "What the
scatter above the floor is"): the surface's radial bins against the parcel size, and whether
one run's own azimuthal cells foretell the scatter between draws (`lo_lc_se`).

    .venv/bin/python docs/lo_lc_bins.py RUN_DIR [RUN_DIR ...] --bins 5,10,20 [--floor-parcels 0.5]
        [--recorded] [--json docs/figures/lo_lc_bins.json]

The runs are seeds of one DEM case.  For each run and cycle c the parcels after the cycle's
last dump (the run's checkpoint ``dem_<2c>.h5``; a cycle of two dumps, coke then ore) give
the cycle's coke and ore thickness per polar cell (radial bins × azimuthal cells of about
30°: `charging.dem_surface.dump_cell_thickness`, at ``--bins``), both read at one time (the
run's records read each layer's top after its own dump and descend it).  Per radial bin:

* the thickness is the mean over the cells that hold parcels in all three surfaces, and
  Lo/Lc = ore / coke where the coke is at least ``--floor-parcels`` coke parcel diameters;
* ``se``: the standard error of that Lo/Lc from the cells' own spread
  (`coupling.lo_lc_error`, what a run records as ``lo_lc_se``).

Per bin count: between every two seeds at the same cycle and bin, |ΔLo/Lc| (its median and
90th percentile), and the same pairs' √(se_a² + se_b²) · 0.674, the median |Δ| a normal error
of that size would give.  With ``--recorded``, the same from the runs' own records: their
stations' Lo/Lc (read off surfaces taken after each dump, then descended) and the ``lo_lc_se``
the run recorded with it.  Banked parcels (charging.dem_bed) lie deep under the surface and are
left out.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _case(run: Path):
    from cases.loader import load_case
    s = json.loads((run / "summary.json").read_text())
    path = Path(s["case_file"])
    if not path.is_absolute():
        path = ROOT / path
    return s, load_case(path)


def _parcels(run: Path, dump: int):
    import h5py
    with h5py.File(run / "checkpoints" / f"dem_{dump:05d}.h5", "r") as f:
        p = f["particles"]
        return p["position_m"][()], p["radius_m"][()], p["dump_id"][()]


def bin_lo_lc(ore, coke, coke_min_m: float):
    """Per radial bin: (Lo/Lc or NaN, its standard error or NaN) from the cells: the ratio of the
    means over the cells that hold both layers, and its error (`coupling.lo_lc_error`)."""
    from coupling.lo_lc_error import bin_moments, ratio_standard_error
    m = bin_moments(ore, coke, coke_min_m)
    return m[:, 0] / m[:, 1], ratio_standard_error(m)


def run_bins(run: Path, n_bins: int, floor_parcels: float) -> dict:
    from charging.dem_surface import dump_cell_thickness
    from coupling.records import coke_floor_m, coke_parcel_diameter_m
    s, case = _case(run)
    per = len(case.program.dumps)
    assert per == 2, f"{run}: a cycle of {per} dumps (this study takes coke then ore)"
    d = coke_parcel_diameter_m(case)
    out = {"lo_lc": [], "se": []}
    for c in range(1, len(s["cycles"]) + 1):
        pos, rad, dump_id = _parcels(run, 2 * c)
        coke, ore = dump_cell_thickness(pos, rad, dump_id, [2 * c - 1, 2 * c], case.furnace.throat_radius_m, n_bins,
                                        case.dem.sector_deg)
        lo, se = bin_lo_lc(ore, coke, coke_floor_m(floor_parcels, d))
        out["lo_lc"].append(lo)
        out["se"].append(se)
    return {"d_m": d, "lo_lc": np.array(out["lo_lc"]), "se": np.array(out["se"]), "seed": s["seed"]}


def between_seeds(runs: list[dict]) -> dict:
    diff, pred = [], []
    for a, b in itertools.combinations(runs, 2):
        n = min(len(a["lo_lc"]), len(b["lo_lc"]))
        da = a["lo_lc"][:n] - b["lo_lc"][:n]
        sa = np.sqrt(a["se"][:n] ** 2 + b["se"][:n] ** 2)
        ok = np.isfinite(da) & np.isfinite(sa)
        diff += list(np.abs(da[ok]))
        pred += list(0.674 * sa[ok])
    kept = float(np.mean([np.isfinite(r["lo_lc"]).mean() for r in runs]))
    if not diff:
        return {"pairs": 0, "bins_with_lo_lc": kept}
    return {"pairs": len(diff), "bins_with_lo_lc": kept, "median_abs_diff": float(np.median(diff)),
            "p90_abs_diff": float(np.percentile(diff, 90)), "median_from_se": float(np.median(pred))}


def recorded(run_dirs: list[Path]) -> dict:
    """The same figures from the runs' own records: summary.json's cycles[k].lo_lc and lo_lc_se
    (a run made since lo_lc_se was recorded), station by station."""
    runs = []
    for d in run_dirs:
        s = json.loads((d / "summary.json").read_text())
        if not s["cycles"] or "lo_lc_se" not in s["cycles"][0]:
            raise SystemExit(f"{d}: its cycles have no lo_lc_se (a run made before it was recorded)")
        nan = np.nan
        runs.append({"lo_lc": np.array([[nan if v is None else v for v in c["lo_lc"]] for c in s["cycles"]]),
                     "se": np.array([[nan if v is None else v for v in c["lo_lc_se"]] for c in s["cycles"]])})
    return between_seeds(runs)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+")
    p.add_argument("--bins", default="5,10,20")
    p.add_argument("--floor-parcels", type=float, default=0.5)
    p.add_argument("--json", default=None)
    p.add_argument("--recorded", action="store_true",
                   help="also the runs' own records (summary.json's lo_lc and lo_lc_se at the stations)")
    args = p.parse_args(argv)
    report = {"runs": args.runs, "floor_parcels": args.floor_parcels, "by_bins": []}
    if args.recorded:
        report["recorded"] = recorded([Path(r) for r in args.runs])
        print(json.dumps({"recorded": report["recorded"]}))
    for nb in (int(x) for x in args.bins.split(",")):
        runs = [run_bins(Path(r), nb, args.floor_parcels) for r in args.runs]
        row = {"bins": nb, **between_seeds(runs)}
        _s, case = _case(Path(args.runs[0]))
        row["bin_width_parcels"] = case.furnace.throat_radius_m / nb / runs[0]["d_m"]
        report["by_bins"].append(row)
        print(json.dumps(row))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
