"""Why the DEM sends more gas to the centre than the profile model (docs/validation.md,
"Where the centre gas goes"): the profile model's coke collapse, tested two ways.

    .venv/bin/python docs/coke_collapse.py --case cases/demo-dem.toml \\
        --runs results/demo-dem results/demo-dem-360 [--work results/demo-dem-collapse]

1. The gas with and without the mixed layer.  The profile model of the case
   (`model.charging = "profile"`) is run twice for the cycles the DEM runs hold, with
   `model.coke_collapse` on and off; each cycle's pressure drop and centre and wall flow index
   are printed beside the DEM runs' (their summary.json).
2. Does a DEM ore dump push coke to the centre?  For ore dump k the parcels of the coke dump
   before it are matched by `pid` between the run's checkpoints after dump k − 1 and after
   dump k (`checkpoints/dem_0000k.h5`).  The descent between the two keeps each parcel's
   relative radius ξ = r / r_w(z) (descent/kinematic.py), so a parcel's radial move in the
   ore dump is Δ(ξ·R), R the throat radius.  Printed: how many coke parcels the ore dump moved
   inward by more than `--moved-m` (0.2 m) and their mass, and the coke mass inside
   r < `--centre-m` (1.1 m, the flow index's centre zone r/R < 0.2) before and after; masses
   of a sector run scaled to the full furnace (× 360/sector).  Beside it the profile model's
   mixed layer of that dump: the coke it moved to the centre and its thickness at the axis.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def with_collapse(text: str, on: bool) -> str:
    """The case text with `model.coke_collapse` set (the line replaced, or added under [model])."""
    value = "true" if on else "false"
    if re.search(r"(?m)^coke_collapse\s*=", text):
        return re.sub(r"(?m)^coke_collapse\s*=.*$", f"coke_collapse = {value}", text, count=1)
    if not re.search(r"(?m)^\[model\]\s*$", text):
        return text + f"\n[model]\ncoke_collapse = {value}\n"
    return re.sub(r"(?m)^\[model\]\s*$", f"[model]\ncoke_collapse = {value}", text, count=1)


def _parcels(path: Path) -> dict:
    with h5py.File(path, "r") as f:
        p = f["particles"]
        return {k: p[k][:] for k in ("pid", "dump_id", "position_m", "mass_kg")}


def coke_moves(before: Path, after: Path, coke_dump: int, throat, moved_m: float, centre_m: float) -> dict:
    """What the dump between two checkpoints did to the parcels of dump `coke_dump` (see the
    module docstring, item 2); masses in the sector's own kg."""
    a, b = _parcels(before), _parcels(after)
    mine_a = a["dump_id"] == coke_dump
    mine_b = b["dump_id"] == coke_dump
    common, ia, ib = np.intersect1d(a["pid"][mine_a], b["pid"][mine_b], return_indices=True)
    pa, pb = a["position_m"][mine_a][ia], b["position_m"][mine_b][ib]
    mass = b["mass_kg"][mine_b][ib]

    def rho(p):   # the radius the parcel would have at the throat, after the descent's ξ = r / r_w(z)
        return np.hypot(p[:, 0], p[:, 1]) / throat.wall_radius(p[:, 2]) * throat.radius_m

    dr = rho(pb) - rho(pa)
    inward = dr < -moved_m
    ra = np.hypot(a["position_m"][mine_a, 0], a["position_m"][mine_a, 1])
    rb = np.hypot(b["position_m"][mine_b, 0], b["position_m"][mine_b, 1])
    return {"matched": int(len(common)), "moved_in": int(inward.sum()), "moved_in_kg": float(mass[inward].sum()),
            "moved_in_to_centre": int((inward & (rho(pb) < centre_m)).sum()),
            "centre_before_kg": float(a["mass_kg"][mine_a][ra < centre_m].sum()),
            "centre_after_kg": float(b["mass_kg"][mine_b][rb < centre_m].sum()),
            "dr_p1_m": float(np.percentile(dr, 1)) if len(dr) else 0.0}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", required=True, help="the DEM case the runs are variants of")
    ap.add_argument("--runs", nargs="+", required=True, help="bfsim run folders of DEM variants of the case")
    ap.add_argument("--work", help="folder of the profile model's two runs (default results/<case name>-collapse)")
    ap.add_argument("--moved-m", type=float, default=0.2)
    ap.add_argument("--centre-m", type=float, default=1.1)
    a = ap.parse_args(argv)
    from cases import load_case, loads_case
    from charging.geometry import Throat
    sys.path.insert(0, str(ROOT / "docs"))
    from make_dem_profile_figure import profile_for_dumps
    text = Path(a.case).read_text()
    case = loads_case(text)
    runs = [json.loads((Path(p) / "summary.json").read_text()) for p in a.runs]
    labels = [Path(p).parent.name if Path(p).name == "run" else Path(p).name for p in a.runs]   # a tradeoff rung's run/
    n = min(len(s["dumps"]) for s in runs)
    work = Path(a.work) if a.work else ROOT / "results" / f"{case.case.name}-collapse"
    prof = {on: profile_for_dumps(with_collapse(text, on), n, work / ("on" if on else "off")) for on in (True, False)}

    print("gas per cycle: pressure drop [Pa], centre / wall flow index")
    rows = [("profile, coke collapse on", prof[True]), ("profile, coke collapse off", prof[False])]
    rows += list(zip(labels, runs))
    for lab, s in rows:
        cells = [f"{c['pressure_drop_pa']:7.0f} Pa {c['centre_flow_index']:.2f} / {c['wall_flow_index']:.2f}"
                 for c in s["cycles"] if "pressure_drop_pa" in c]
        print(f"  {lab:28s} " + " | ".join(cells))

    throat = Throat.from_case(case.furnace)
    print(f"ore dumps: the previous coke dump's parcels moved inward > {a.moved_m} m, and its coke in "
          f"r < {a.centre_m} m before -> after (full-furnace kg)")
    for k in range(2, n + 1):
        d = prof[True]["dumps"][k - 1]
        if d["material"] == prof[True]["dumps"][k - 2]["material"] or not d.get("mixed_layer"):
            continue
        m = d["mixed_layer"]
        print(f" dump {k} ({d['material']}): profile model's mixed layer: {m['coke_mass_kg']:,.0f} kg of coke to the "
              f"centre, {m['thickness_m']:.2f} m at the axis, {m['volume_m3']:.2f} m3")
        for path, lab in zip(a.runs, labels):
            ck = Path(path) / "checkpoints"
            run_case = load_case(str(ROOT / json.loads((Path(path) / "summary.json").read_text())["case_file"]))
            scale = 360.0 / run_case.dem.sector_deg
            before, after = ck / f"dem_{k - 1:05d}.h5", ck / f"dem_{k:05d}.h5"
            if not (before.exists() and after.exists()):
                print(f"  {lab}: no checkpoints of dumps {k - 1} and {k}")
                continue
            c = coke_moves(before, after, k - 1, throat, a.moved_m, a.centre_m)
            print(f"  {lab}: {c['moved_in']} of {c['matched']} coke parcels moved inward ({c['moved_in_kg'] * scale:,.0f} kg; "
                  f"{c['moved_in_to_centre']} of them now inside {a.centre_m} m); coke inside {a.centre_m} m "
                  f"{c['centre_before_kg'] * scale:,.0f} -> {c['centre_after_kg'] * scale:,.0f} kg; "
                  f"1st percentile of the radial move {c['dr_p1_m']:+.3f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
