"""How thin a DEM cycle's coke may be before its Lo/Lc is the parcels' noise
(docs/physics.md, "Lo/Lc where the coke is a parcel thick").

    .venv/bin/python docs/lo_lc_floor.py RUN_DIR [RUN_DIR ...] [--factors 0,0.25,0.5,1,1.5,2]
        [--figure docs/figures/lo_lc_floor.png] [--json docs/figures/lo_lc_floor.json]

The runs are seeds of one DEM case (they share the case's initial state and nothing else).
Their cycle records hold each station's ore and coke thickness (coupling/records.py), so
Lo/Lc can be taken again here at any floor: a station has Lo/Lc where the cycle's coke is at
least max(1 mm, f · d_c) thick, d_c the case's coke parcel diameter
(`records.coke_parcel_diameter_m`).  Per factor f:

* ``stations``: the share of (run, cycle, station) with a Lo/Lc;
* ``largest``: the largest Lo/Lc;
* ``periodic``: the periodic test's Lo/Lc figure (coupling.periodic.apart: the largest
  |Lo/Lc_k − Lo/Lc_(k−1)| over the stations where both cycles have it) of each run's cycles
  2.. against the cycle before; its median and largest;
* ``seeds``: the same figure between two seeds' runs at the same cycle; median and largest.

And, at the 1 mm floor, each station's term |Lo/Lc_a − Lo/Lc_b| of those figures' pairs
against the thinner of the pair's two cokes there, in parcel diameters, binned (`pairs`; the
figure's right panel): which stations set the figures' largest terms.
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

FACTORS = (0.0, 0.25, 0.5, 1.0, 1.5, 2.0)
BINS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0)   # mean coke thickness, parcel diameters


def _read(run: Path) -> dict:
    from cases.loader import load_case
    from coupling.records import coke_parcel_diameter_m
    s = json.loads((run / "summary.json").read_text())
    case = load_case(Path(s["case_file"]))
    return {"run": str(run), "seed": s["seed"], "d_m": coke_parcel_diameter_m(case),
            "case_factor": case.dem.lo_lc_min_coke_parcels,
            "cycles": s["cycles"], "coke_m": np.array([c["coke_thickness_m"] for c in s["cycles"]])}


def _lo_lc(run: dict, factor: float) -> list[list]:
    from coupling.records import coke_floor_m, lo_lc_at_floor
    return [lo_lc_at_floor(c, coke_floor_m(factor, run["d_m"])) for c in run["cycles"]]


def _figure(a: list, b: list) -> float | None:
    from coupling.periodic import apart
    dump = {"surface": {"z_m": [0.0]}}
    return apart({"lo_lc": a}, dump, {"lo_lc": b}, dump)["lo_lc"]


def _stats(values: list) -> dict:
    v = [x for x in values if x is not None]
    return {"median": float(np.median(v)) if v else None, "largest": max(v) if v else None, "n": len(v),
            "of": len(values)}


def by_factor(runs: list[dict], factor: float) -> dict:
    lo = [_lo_lc(r, factor) for r in runs]
    flat = [x for cyc in lo for st in cyc for x in st]
    have = [x for x in flat if x is not None]
    periodic = [_figure(c[k - 1], c[k]) for c in lo for k in range(1, len(c))]
    n = min(len(c) for c in lo)
    seeds = [_figure(a[k], b[k]) for a, b in itertools.combinations(lo, 2) for k in range(n)]
    from coupling.records import coke_floor_m
    return {"factor": factor, "floor_m": coke_floor_m(factor, runs[0]["d_m"]), "stations": len(have) / len(flat),
            "largest": max(have) if have else None, "periodic": _stats(periodic), "seeds": _stats(seeds)}


def pairs(runs: list[dict]) -> dict:
    """Each station's |Lo/Lc_a − Lo/Lc_b| of the pairs the periodic figures take (a cycle and
    the one before; two seeds at one cycle) against the thinner of the two cokes there in
    parcel diameters, binned: the figures' largest terms come from the thinnest coke."""
    d = runs[0]["d_m"]
    lo = [_lo_lc(r, 0.0) for r in runs]
    both = [(r, k - 1, r, k) for r in range(len(runs)) for k in range(1, len(runs[r]["coke_m"]))]
    n = min(len(r["coke_m"]) for r in runs)
    both += [(a, k, b, k) for a, b in itertools.combinations(range(len(runs)), 2) for k in range(n)]
    pts = []
    for a, ka, b, kb in both:
        for j, (x, y) in enumerate(zip(lo[a][ka], lo[b][kb])):
            if x is not None and y is not None:
                pts.append([min(runs[a]["coke_m"][ka][j], runs[b]["coke_m"][kb][j]) / d, abs(x - y)])
    pts_a = np.array(pts).reshape(-1, 2)
    out = []
    for lo_b, hi_b in zip(BINS[:-1], BINS[1:]):
        y = pts_a[(pts_a[:, 0] >= lo_b) & (pts_a[:, 0] < hi_b), 1]
        out.append({"thinner_coke_parcels": [lo_b, hi_b], "n": int(len(y)),
                    "median": float(np.median(y)) if len(y) else None, "largest": float(y.max()) if len(y) else None})
    return {"bins": out, "points": pts}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--factors", default=",".join(str(f) for f in FACTORS))
    ap.add_argument("--figure", type=Path, default=ROOT / "docs/figures/lo_lc_floor.png")
    ap.add_argument("--json", type=Path, default=ROOT / "docs/figures/lo_lc_floor.json")
    a = ap.parse_args(argv)
    runs = [_read(r) for r in a.runs]
    if len({r["d_m"] for r in runs}) != 1:
        ap.error("the runs are not of one case: their coke parcel diameters differ")
    rows = [by_factor(runs, float(f)) for f in a.factors.split(",")]
    sp = pairs(runs)
    res = {"runs": [{"run": r["run"], "seed": r["seed"], "cycles": len(r["coke_m"])} for r in runs],
           "coke_parcel_diameter_m": runs[0]["d_m"], "case_factor": runs[0]["case_factor"], "by_factor": rows,
           "pairs": sp}
    from coupling.atomic import write_json
    write_json(a.json, res)
    _plot(res, a.figure)
    print(f"coke parcel diameter {runs[0]['d_m']:.4g} m; {len(runs)} runs")
    print("factor  floor[m]  stations  largest  periodic median/largest  seeds median/largest")
    for r in rows:
        f = lambda x: "—" if x is None else f"{x:.3g}"
        print(f"{r['factor']:6.2f}  {r['floor_m']:.3g}  {r['stations']:.2f}  {f(r['largest'])}  "
              f"{f(r['periodic']['median'])}/{f(r['periodic']['largest'])}  {f(r['seeds']['median'])}/{f(r['seeds']['largest'])}")
    print("thinner coke of a pair [parcel d]  pairs  |dLo/Lc| median/largest")
    for b in sp["bins"]:
        f = lambda x: "—" if x is None else f"{x:.3g}"
        print(f"{b['thinner_coke_parcels'][0]:.2f}-{b['thinner_coke_parcels'][1]:.2f}  {b['n']}  "
              f"{f(b['median'])}/{f(b['largest'])}")
    return 0


def _plot(res: dict, path: Path) -> None:
    import matplotlib.pyplot as plt
    rows = res["by_factor"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    f = [r["factor"] for r in rows]
    for key, style, label in (("periodic", "o-", "cycle against the one before"), ("seeds", "s--", "seed against seed")):
        ax.plot(f, [r[key]["largest"] or np.nan for r in rows], style, label=f"{label}: largest")
        ax.plot(f, [r[key]["median"] or np.nan for r in rows], style, alpha=0.5, label=f"{label}: median")
    ax.set_yscale("log")
    ax.set_xlabel("floor: coke thickness in coke parcel diameters")
    ax.set_ylabel("periodic Lo/Lc figure (-)")
    t = ax.twinx()
    t.plot(f, [r["stations"] for r in rows], "k:", label="share of stations with Lo/Lc")
    t.set_ylim(0, 1.05)
    t.set_ylabel("share of stations with Lo/Lc (dotted)")
    for a in (ax, bx):
        a.axvline(res["case_factor"], color="0.5", ls="-.", lw=1.0, label="the case's floor")
    ax.legend(fontsize=7, loc="upper right")
    pts = np.array(res["pairs"]["points"]).reshape(-1, 2)
    bx.plot(pts[:, 0], pts[:, 1], ".", alpha=0.4)
    for b in res["pairs"]["bins"]:
        if b["n"]:
            bx.plot(b["thinner_coke_parcels"], [b["median"]] * 2, "k-", lw=2)
    bx.set_xlabel("thinner coke of the pair, coke parcel diameters")
    bx.set_ylabel("|Lo/Lc_a - Lo/Lc_b| at a station (-)")
    bx.set_yscale("log")
    bx.set_title("each station of the figures' pairs (black: bin median)", fontsize=9)
    fig.suptitle(f"Lo/Lc floor on the DEM path ({len(res['runs'])} seeds; coke parcel "
                 f"{res['coke_parcel_diameter_m'] * 1e3:.0f} mm)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
