"""Wall time per dump and particle-steps per second across the DEM cost controls of a case.

    NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/dem_cost_controls.py CASE.toml \
        [--window-s 4] [--max-wall-s 600] [--cg 4,3,2,1] [--sectors 180,90,30] [--only as-shipped,cg4,...] [--json]

Each variant is the case with one cost control changed (coupling.tradeoff.rung_text, as the
trade-off ladder edits a case): the case as shipped; coarse-graining `--cg` (default 4, 3,
2, 1; every material, 360°, freezing on); the periodic sector `--sectors` (default 180°,
90°, 30°, at the case's own coarse-graining; `sectorΘ` fed the case's stream, gated by
default, and `sectorΘ-spread` the spread one; only where the case's chute mode allows a
sector: `dem.chute = "trajectory"`); freezing off (the case's own coarse-graining: no parcel
freezes; the support of the initial bed stays frozen, it is the boundary); and `drag`, the
case with `model.flight_drag` in gas rising at 2 m/s (a physics option, not a cost control:
what the gas's drag on the parcels in flight costs).
A variant runs the case's first dump (or with `--dump N` the dumps before N unmeasured,
then dump N: freezing matters once there is a bed of earlier parcels) from its start
until `--window-s` seconds of simulated time or `--max-wall-s` of wall time, whichever
comes first (`--full`: the whole dump), and reports

* parcels in the engine at the end, steps, Δt;
* moving particle-steps (the charger's count: parcels not frozen, per step) and their rate
  per wall second, and per CPU second of this process (time.process_time: the figure to
  compare on a shared machine);
* wall seconds per simulated second, and the projected wall time of the whole dump
  = that × the dump's simulated duration (stream + settle).  A window from the start
  sees the engine with the fewest parcels, so the projection is a lower bound; the
  `--full` runs give the real figure.

A variant the model refuses (too many parcels for `dem.max_particles`, a sector the chute
mode does not allow) is listed with the refusal.  The first variant is run twice for a
short window first so that numba's cache is loaded outside the measurement.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("NUMBA_CACHE_DIR", str(ROOT / ".numba_cache"))
os.environ.setdefault("FIPY_SOLVERS", "scipy")

def variants(cgs=(4, 3, 2, 1), sectors=(180, 90, 30)) -> dict:
    """The variants: the case as shipped, each coarse-graining factor (every material, 360°),
    each sector (fed the case's stream, the gated one by default, and the spread one:
    docs/physics.md, "A sector's stream") and freezing off (both at the case's own
    coarse-graining)."""
    out = {"as-shipped": {}}
    for cg in cgs:
        out[f"cg{cg:g}"] = {"dem.coarse_grain": float(cg), "dem.sector_deg": 360.0}
    for sec in sectors:
        out[f"sector{sec:g}"] = {"dem.sector_deg": float(sec)}
        out[f"sector{sec:g}-spread"] = {"dem.sector_deg": float(sec), "dem.sector_stream": "spread"}
    out["nofreeze"] = {"dem.freeze": False}
    # not a cost control but a physics option whose cost is asked: the gas's drag on the parcels in
    # free flight (charging/dem/gas_drag.py), in gas rising at 2 m/s
    out["drag"] = {"model.flight_drag": True, "model.flight_gas_velocity_m_s": 2.0}
    return out


class _Window(Exception):
    pass


def run_variant(case_path: Path, settings: dict, window_s: float, max_wall_s: float, full: bool,
                dump_no: int = 1) -> dict:
    from cases import CaseError, loads_case
    from coupling.model import build_model
    from coupling.simulation import Simulation
    from coupling.tradeoff import rung_text

    settings = dict(settings, **{"dem.max_particles": 100_000_000})
    text = rung_text(case_path.read_text(), str(case_path), settings)
    try:
        case = loads_case(text, str(case_path))
        model = build_model(case)
    except (CaseError, ValueError) as exc:
        return {"refused": str(exc).splitlines()[0]}
    ch = model.charger
    sim = Simulation(model)
    try:
        for _ in range(dump_no - 1):   # the dumps before the measured one, not measured
            sim.step()
    except (RuntimeError, ValueError) as exc:
        return {"stopped": "before the measured dump: " + str(exc).splitlines()[0]}
    wall0, cpu0 = time.perf_counter(), time.process_time()

    def stop(info):
        if not full and (info["simulated_s"] >= window_s or info["wall_s"] >= max_wall_s):
            raise _Window

    ch.progress = stop
    done = True
    try:
        sim.step()
    except _Window:
        done = False
    except (RuntimeError, ValueError) as exc:
        return {"stopped": str(exc).splitlines()[0]}
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    eng = ch.engine
    if done:
        st = ch.stats[-1]
        sim_s, psteps, steps = st.simulated_s, st.particle_steps, st.steps
    else:
        pg = ch._current[0]
        sim_s, psteps, steps = pg.t, pg.psteps, eng.steps_done - pg.steps0
    dump = case.program.dumps[(dump_no - 1) % len(case.program.dumps)]
    from charging.program import dump_schedule
    subs, _rate = dump_schedule(dump.rings, case.chute.notch_angles_deg, case.chute.rpm, dump.mass_t * 1e3,
                                case.chute.tilt_rate_deg_s, case.model.tilt_step_deg)
    dump_sim_s = sum(s.duration_s for s in subs) + case.dem.settle_time_s
    per_sim = wall / max(sim_s, 1e-12)
    return {"complete_dump": done, "simulated_s": sim_s, "dump_simulated_s": dump_sim_s, "wall_s": wall,
            "cpu_s": cpu, "steps": int(steps), "dt_s": eng.dt_s, "parcels": len(eng.particles),
            "parcels_banked": len(ch.bank), "frozen": int(eng.particles.frozen.sum()),
            "moving_particle_steps": int(psteps), "psteps_per_wall_s": psteps / wall, "psteps_per_cpu_s": psteps / cpu,
            "wall_per_simulated_s": per_sim, "projected_dump_wall_s": per_sim * dump_sim_s if not done else wall}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case")
    p.add_argument("--window-s", type=float, default=4.0, help="simulated seconds of the first dump per variant")
    p.add_argument("--max-wall-s", type=float, default=600.0, help="wall seconds per variant at most")
    p.add_argument("--cg", default="4,3,2,1", help="coarse-graining factors")
    p.add_argument("--sectors", default="180,90,30", help="sector angles [deg]")
    p.add_argument("--only", default="", help="comma-separated variant names (default: all)")
    p.add_argument("--full", action="store_true", help="run the whole measured dump of every variant")
    p.add_argument("--dump", type=int, default=1, help="the dump measured (the ones before it run unmeasured)")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    case_path = Path(a.case)
    VARIANTS = variants([float(x) for x in a.cg.split(",") if x], [float(x) for x in a.sectors.split(",") if x])
    names = [v for v in a.only.split(",") if v] or list(VARIANTS)
    unknown = [v for v in names if v not in VARIANTS]
    if unknown:
        p.error(f"unknown variants {unknown}; choose from {list(VARIANTS)}")
    run_variant(case_path, VARIANTS[names[0]], 0.05, 60.0, False)   # numba's cache, outside the figures
    rows = {}
    for name in names:
        r = run_variant(case_path, VARIANTS[name], a.window_s, a.max_wall_s, a.full, a.dump)
        rows[name] = r
        print(name, json.dumps(r), file=sys.stderr, flush=True)
    if a.json:
        print(json.dumps({"case": str(case_path), "window_s": a.window_s, "full": a.full, "dump": a.dump,
                          "rows": rows}, indent=1))
    else:
        print(f"| variant | parcels | Δt (µs) | simulated s | wall s | moving particle-steps/s (wall, CPU) "
              f"| wall per simulated s | the dump, wall s |")
        print("|---|---|---|---|---|---|---|---|")
        for name, r in rows.items():
            if "refused" in r or "stopped" in r:
                print(f"| {name} | {r.get('refused') or r.get('stopped')} |||||||")
                continue
            proj = f"{r['projected_dump_wall_s']:.0f}" + ("" if r["complete_dump"] else " (projected, ≥)")
            print(f"| {name} | {r['parcels']:,} | {r['dt_s'] * 1e6:.1f} | {r['simulated_s']:.2f} | {r['wall_s']:.1f} "
                  f"| {r['psteps_per_wall_s'] / 1e6:.2f} M, {r['psteps_per_cpu_s'] / 1e6:.2f} M "
                  f"| {r['wall_per_simulated_s']:.1f} | {proj} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
