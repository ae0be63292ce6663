"""The gas's drag on the DEM path against the fast path's (docs/physics.md, "Gas drag on the
free flight"): where each dump's parcels come to rest, drag on against off.

    .venv/bin/python docs/dem_drag_effect.py OFF:ON [OFF:ON ...] [--figure docs/figures/dem_drag_effect.png]

Each pair is a DEM run without drag and the same case (same seed) with `model.flight_drag`.
For each, per dump and per size class, the mass-weighted mean radius of the dump's parcels where
the dump left them (its checkpoint: the engine and the bank), and its shift against the first
run; beside it, what the fast path predicts for a lump of that class's size: its centre line's
landing shift on a flat stock line at the set point, averaged over the dump's rings by their
mass (charging/trajectory.stream_lines), and the shift of the mean radius of the dump's layers
when the same case is charged by the profile model (which flies every lump at the material's
Sauter diameter).  Same seed on and off: the parcels leave in the same order.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _case(run: Path):
    from cases import loads_case
    with h5py.File(run / "run.h5", "r") as f:
        text = f.attrs["case_text"]
    return loads_case(text, str(run / "case.toml"))


def dem_radii(run: Path, case) -> dict:
    """{dump: {true diameter mm: (mass kg, mass-weighted mean radius m)}, plus 'all'} of each
    dump's parcels in the checkpoint written at its end (restored as `bfsim run --resume` does)."""
    from coupling.restore import restored_run
    out = {}
    for k in range(1, len(case.program.dumps) * case.case.cycles + 1):
        model, _state = restored_run(run, run / "checkpoints" / f"dump_{k:05d}.h5")
        p = model.charger.all_particles()
        sel = p.dump_id == k
        r = np.hypot(p.position_m[sel, 0], p.position_m[sel, 1])
        m = p.mass_kg[sel]
        name = case.program.dumps[(k - 1) % len(case.program.dumps)].material
        c = model.charger.classes[model.index[name]][0]     # a material's classes share its coarse-graining
        d_mm = np.round(2e3 * p.radius_m[sel] * c.true_diameter_m / c.diameter_m, 6)
        rows = {float(d): (float(m[d_mm == d].sum()), float(np.average(r[d_mm == d], weights=m[d_mm == d])))
                for d in np.unique(d_mm)}
        rows["all"] = (float(m.sum()), float(np.average(r, weights=m)))
        out[k] = (name, rows)
    return out


def profile_radii(case) -> dict:
    """{dump: mean radius m of its layers (weighted by volume)} of the case charged by the profile
    model, one cycle, without the gas solve."""
    from coupling.model import build_model
    from coupling.simulation import Simulation
    c = dataclasses.replace(case, model=dataclasses.replace(case.model, charging="profile"),
                            gas=dataclasses.replace(case.gas, enabled=False))
    sim = Simulation(build_model(c))
    sim.run()
    b = sim.state.burden
    r = b.xi * b.throat.radius_m
    below = b.base_z
    num, den = {}, {}
    for top, info in zip(b.tops, b.info):
        dz = np.maximum(top - below, 0.0)
        below = np.maximum(below, top)
        if info.dump > 0:
            num[info.dump] = num.get(info.dump, 0.0) + np.trapezoid(r * r * dz, r)
            den[info.dump] = den.get(info.dump, 0.0) + np.trapezoid(r * dz, r)
    return {k: num[k] / den[k] for k in num}


def landing_shift_m(case, name: str, d_m: float, dump) -> float:
    """The fast path's centre-line landing shift (drag on minus off) on a flat stock line at the set
    point for a lump of `name` of diameter d_m, averaged over the dump's rings by revolutions."""
    from charging.trajectory import stream_lines
    from coupling.model import build_model, flight_gas
    prof = dataclasses.replace(case, model=dataclasses.replace(case.model, charging="profile"))
    model = build_model(prof)
    gas = flight_gas(prof, model.throat, model.materials, model.index)
    mat = dataclasses.replace(model.materials[model.index[name]], sauter_diameter_m=d_m)
    mu_l, mu_b, split = model.charger._frictions(mat)
    ch = case.chute
    r = np.linspace(0.0, model.throat.radius_m, 401)
    z = np.full_like(r, case.furnace.stockline_setpoint_m)
    total = weight = 0.0
    for ring in dump.rings:
        args = (ch.length_m, ch.notch_angles_deg[ring.notch - 1], ch.rpm, mu_l, mu_b, model.charger.feed_speed_m_s,
                ch.pivot_height_m, 0.0, r, z, model.throat.radius_m)
        free = stream_lines(*args, friction_split_m=split, which=("centre",))["centre"].r_m
        land = stream_lines(*args, friction_split_m=split, which=("centre",), drag=gas.on(mat))["centre"].r_m
        total += ring.revolutions * (land - free)
        weight += ring.revolutions
    return total / weight


def pair_rows(off: Path, on: Path, cache: dict) -> list[dict]:
    """The rows of one seed's pair of runs, drag off and on (module docstring)."""
    for run in (off, on):
        if run not in cache:
            c = _case(run)
            cache[run] = (c, dem_radii(run, c), profile_radii(c))
    (_, base, pbase), (c, dem, prof) = cache[off], cache[on]
    gas_m_s = json.loads((on / "summary.json").read_text())["flight_gas"]["velocity_m_s"]
    rows = []
    for k, (name, classes) in dem.items():
        dump = c.program.dumps[(k - 1) % len(c.program.dumps)]
        for cls, (m, rbar) in classes.items():
            r0 = base[k][1][cls][1]
            row = {"off": str(off), "on": str(on), "seed": c.case.seed, "gas_m_s": round(gas_m_s, 3),
                   "law": c.model.flight_drag_law, "dump": k, "material": name, "class_mm": cls, "mass_t": m / 1e3,
                   "dem_r_off_m": r0, "dem_shift_mm": 1e3 * (rbar - r0), "fast_landing_shift_mm": None,
                   "profile_shift_mm": None}
            if cls == "all":
                row["profile_shift_mm"] = 1e3 * (prof[k] - pbase[k])
            else:
                row["fast_landing_shift_mm"] = 1e3 * landing_shift_m(c, name, cls * 1e-3, dump)
            rows.append(row)
    return rows


def figure(rows: list[dict], path: Path) -> Path:
    """One panel per (gas, material): the DEM's shift of each class's mean radius (a marker per
    seed) against the fast path's landing shift of that class's lump (the line), and at the
    right the whole dump's (squares: DEM, triangle: the profile run)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from coupling.plots import save_png
    mats = list(dict.fromkeys(r["material"] for r in rows))
    gases = list(dict.fromkeys(r["gas_m_s"] for r in rows))
    fig, axes = plt.subplots(len(gases), len(mats), figsize=(5.2 * len(mats), 3.6 * len(gases)), squeeze=False,
                             layout="constrained")
    seeds = sorted({r["seed"] for r in rows})
    for gi, gas in enumerate(gases):
        for ax, name in zip(axes[gi], mats):
            mine = [r for r in rows if r["material"] == name and r["gas_m_s"] == gas]
            cls = [r for r in mine if r["class_mm"] != "all"]
            ds = sorted({r["class_mm"] for r in cls})
            fast = [next(r["fast_landing_shift_mm"] for r in cls if r["class_mm"] == d) for d in ds]
            ax.plot(ds, fast, "k-", label="fast path: landing shift of the class's lump")
            x_all = max(ds) + 0.25 * (max(ds) - min(ds))
            for seed in seeds:
                colour = f"C{seeds.index(seed)}"
                pts = sorted((r["class_mm"], r["dem_shift_mm"]) for r in cls if r["seed"] == seed)
                if pts:
                    ax.plot(*zip(*pts), "o--", color=colour, label=f"DEM, seed {seed}: the class's mean radius")
                for r in (r for r in mine if r["class_mm"] == "all" and r["seed"] == seed):
                    ax.plot([x_all], [r["dem_shift_mm"]], "s", color=colour)
            prof = next(r["profile_shift_mm"] for r in mine if r["class_mm"] == "all")
            ax.plot([x_all], [prof], "k^", label="profile run: the dump's mean radius")
            ax.axhline(0.0, color="0.7", lw=0.8)
            ax.set_xticks(ds + [x_all], [f"{d:g}" for d in ds] + ["dump"])
            ax.set_xlabel("size class, mm (true diameter)")
            ax.set_ylabel("shift with drag, mm")
            ax.set_title(f"{name}, gas rising at {gas:g} m/s", fontsize=9)
            ax.legend(fontsize=6)
    fig.suptitle("Drag on against off: the mean radius where each dump's parcels rest", fontsize=9)
    return save_png(fig, path)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("pairs", nargs="+", help="OFF:ON, two DEM run folders of one seed, without and with drag")
    p.add_argument("--figure", type=Path, default=ROOT / "docs" / "figures" / "dem_drag_effect.png")
    a = p.parse_args(argv)
    cache, report = {}, []
    for pair in a.pairs:
        off, on = (Path(x) for x in pair.split(":"))
        report += pair_rows(off, on, cache)
    print("| seed | gas m/s | dump | material | class mm | mass t | DEM mean r m (off) | DEM shift mm | fast path: "
          "landing shift of the class's lump mm | profile run: shift of the dump's mean r mm |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in report:
        fast, prof = r["fast_landing_shift_mm"], r["profile_shift_mm"]
        print(f"| {r['seed']} | {r['gas_m_s']:g} | {r['dump']} | "
              f"{r['material']} | {r['class_mm']} | {r['mass_t']:.2f} | {r['dem_r_off_m']:.3f} | "
              f"{r['dem_shift_mm']:+.1f} | {'' if fast is None else f'{fast:+.1f}'} | "
              f"{'' if prof is None else f'{prof:+.1f}'} |")
    out = a.figure.with_suffix(".json")
    out.write_text(json.dumps(report, indent=1) + "\n")
    print(f"\n-> {figure(report, a.figure)}, {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
