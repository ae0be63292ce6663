"""Where mio-1to3's radial size trend comes from: the hopper's size drift and the notch
program alone, with every sinter parcel left where its sub-ring's stream lands.

    .venv/bin/python docs/mio_dnorm_origin.py [--profile-run results/mio-tradeoff/rungs/profile/run] [--json]

The sinter dump's parcels in their release order (charging.dem_setup.dump_parcels, with the
case's size_drift: fines first, coarse last) leave the hopper at the dump's mass rate; each
parcel belongs to the sub-ring (notch or tilt step, charging.program.dump_schedule) running
when it leaves, and "lands" at that sub-ring's landing radius as the profile model computes
it on the burden (`dumps[1].landing_r_m` of the same case run with model.charging =
"profile").  Binned in seed 002's seven divisions of 262 mm, the mass-weighted mean true
sinter diameter per division over its mean is the d_norm the drift and the program give
with no rolling, no heap segregation and no spread of the stream.  Compared with the DEM's
d_norm this separates what the release order does from what the bed does.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    from cases import load_case
    from charging.dem_setup import dump_parcels
    from charging.program import dump_schedule
    from coupling.model import build_model

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", default=str(ROOT / "cases" / "mio-1to3.toml"))
    p.add_argument("--profile-run", default=str(ROOT / "results" / "mio-tradeoff" / "rungs" / "profile" / "run"))
    p.add_argument("--dump", type=int, default=2, help="the sinter dump (1-based)")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    case = load_case(a.case)
    ch = build_model(case).charger
    dump = case.program.dumps[a.dump - 1]
    mi = ch.index[dump.material]
    classes = ch.classes[mi]
    mass_kg = dump.mass_t * 1e3
    landing = np.asarray(json.loads((Path(a.profile_run) / "summary.json").read_text())["dumps"][a.dump - 1]
                         ["landing_r_m"], float)
    subs, rate = dump_schedule(dump.rings, case.chute.notch_angles_deg, case.chute.rpm, mass_kg,
                               case.chute.tilt_rate_deg_s, case.model.tilt_step_deg)
    if len(subs) != len(landing):
        raise SystemExit(f"{a.profile_run}: {len(landing)} landing radii for {len(subs)} sub-rings")
    edges = case.output.division_width_m * np.arange(case.output.division_count + 1)
    out = {"case": a.case, "profile_run": a.profile_run, "division_edges_m": edges.tolist(), "series": {}}
    for label, drift in (("as in the case", case.materials[dump.material].size_drift), ("no drift", 0.0)):
        order, dens = dump_parcels(classes, mass_kg, np.random.default_rng(case.case.seed), drift)
        m = np.array([dens[k] * np.pi / 6.0 * classes[k].diameter_m**3 for k in range(len(classes))])[order]
        d_true = np.array([c.true_diameter_m for c in classes])[order]
        t_mid = (np.cumsum(m) - 0.5 * m) / rate
        sub = np.minimum(np.searchsorted(np.cumsum([s.duration_s for s in subs]), t_mid, side="right"),
                         len(subs) - 1)
        r = landing[sub]
        k = np.clip(np.searchsorted(edges, r, side="right") - 1, 0, len(edges) - 2)
        mass = np.bincount(k, m, len(edges) - 1)
        dm = np.bincount(k, m * d_true, len(edges) - 1)
        dbar = np.where(mass > 0, dm / np.where(mass > 0, mass, 1.0), np.nan)
        dnorm = dbar / np.nanmean(dbar)
        out["series"][label] = {"size_drift": drift, "mass_kg": mass.tolist(),
                                "d_mean_mm": [None if np.isnan(x) else 1e3 * x for x in dbar],
                                "d_norm": [None if np.isnan(x) else float(x) for x in dnorm]}
    if a.json:
        print(json.dumps(out))
        return 0
    print("| division | r (m) | sinter landing there, no rolling (kg) | mean d (mm) | d_norm |")
    print("|---|---|---|---|---|")
    s = out["series"]["as in the case"]
    for i in range(len(edges) - 1):
        dn, dd = s["d_norm"][i], s["d_mean_mm"][i]
        cells = ("–", "–") if dn is None else (f"{dd:.1f}", f"{dn:.3f}")
        print(f"| {i + 1} | {edges[i]:.3f}–{edges[i + 1]:.3f} | {s['mass_kg'][i]:.0f} | {cells[0]} | {cells[1]} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
