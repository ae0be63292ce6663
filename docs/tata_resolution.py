"""Seed 003's symmetry figure at three azimuthal resolutions, from the recorded crossings.

    .venv/bin/python docs/tata_resolution.py [RESULTS_DIR ...]  # default results/tata; a scene from the first dir holding it

Reads every `<scene>/delivery.h5` (the plane crossings: x, y, mass of each parcel) under
RESULTS_DIR, bins them on the scenes' 10 rings to 4.1 m with 36, 12 and 6 sectors
(charging.dem.sampling.delivery_map, ring_cov) and prints, per series, the mean ring CoV and
the mass-weighted ring CoV (Σ_rings CoV·M_ring / M) of the straight, hybrid and rock-box
chutes, whether seed 003's ranking (rock box lowest, straight highest) holds, and the ledge
scenes against the D hybrids.  Coarser sectors hold more parcels each, so their CoV is less
counting noise; a partial ring or an off-axis stream (what seed 003 sees) spans tens of
degrees and stays visible at 6–12 sectors.
"""

from __future__ import annotations

import sys
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from charging.dem.sampling import delivery_map, ring_cov  # noqa: E402

SECTORS = (36, 12, 6)
EDGES = np.linspace(0.0, 4.1, 11)


def figures(path: Path) -> dict:
    with h5py.File(path, "r") as f:
        r = f["records"]
        x, y, m = r["x_m"][()], r["y_m"][()], r["mass_kg"][()]
    out = {}
    for ns in SECTORS:
        dm = delivery_map(x, y, m, EDGES, ns)
        cov = ring_cov(dm)
        w = dm.sum(axis=1)
        ok = np.isfinite(cov)
        out[ns] = (float(np.mean(cov[ok])), float(np.sum(cov[ok] * w[ok]) / w[ok].sum()))
    return out


def main(*folders: Path) -> str:
    """The tables for the scenes under the folders; a scene found in several is taken from the
    first that holds it (e.g. `results/tata-fine results/tata-cg2 results/tata`: the finest run
    of each)."""
    res, src = {}, {}
    for folder in folders:
        for p in sorted(folder.glob("*/delivery.h5")):
            name = p.parent.name.replace("tata-", "")
            if name not in res:
                res[name], src[name] = figures(p), folder
    used = [f for f in folders if f in src.values()]
    lines = [f"Crossings from {', '.join(f'`{f}`' for f in used)} (`docs/tata_resolution.py`; a scene from the first "
             "folder that holds it). Each cell: mean ring CoV / mass-weighted CoV.", "",
             "| series | sectors | straight | hybrid | rock-box | rock box lowest, straight highest |",
             "|---|---|---|---|---|---|"]
    for s in ("d1", "d5", "d2", "d4"):
        if not all(f"{s}-{c}" in res for c in ("straight", "hybrid", "rockbox")):
            continue
        for ns in SECTORS:
            v = [res[f"{s}-{c}"][ns] for c in ("straight", "hybrid", "rockbox")]
            verdict = []
            for k, name in ((0, "mean"), (1, "mass-weighted")):
                st, hy, rb = (x[k] for x in v)
                verdict.append(f"{name}: {'yes' if rb < hy < st else 'straight highest only' if st > max(hy, rb) else 'rock box lowest only' if rb < min(st, hy) else 'no'}")
            lines.append(f"| {s.upper()} | {ns} | " + " | ".join(f"{a:.3f} / {b:.3f}" for a, b in v) + " | "
                         + "; ".join(verdict) + " |")
    ledge = [k for k in res if k.startswith("ledge")]
    hyb = [f"{s}-hybrid" for s in ("d1", "d5", "d2", "d4") if f"{s}-hybrid" in res]
    if ledge and hyb:
        lines += ["", "| sectors | ledge 1 / 2 / 3 (mean, mass-weighted) | D hybrids D1 / D5 / D2 / D4 | every ledge below every D hybrid |",
                  "|---|---|---|---|"]
        for ns in SECTORS:
            lv = [res[k][ns] for k in sorted(ledge)]
            hv = [res[k][ns] for k in hyb]
            below = [all(l[k] < h[k] for l in lv for h in hv) for k in (0, 1)]
            lines.append(f"| {ns} | " + ", ".join(f"{a:.3f} / {b:.3f}" for a, b in lv) + " | "
                         + ", ".join(f"{a:.3f} / {b:.3f}" for a, b in hv)
                         + f" | mean: {'yes' if below[0] else 'no'}; mass-weighted: {'yes' if below[1] else 'no'} |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(main(*([Path(a) for a in sys.argv[1:]] or [ROOT / "results" / "tata"])))
