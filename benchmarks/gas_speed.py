"""Speed of the gasflow solve on a layered throat bed.

Scene: a 5.4 m radius, 10 m tall domain; the burden surface rises from 8.5 m at
the axis to 9.5 m at the wall (inclined layers), below it alternating coke (0.5 m)
and ore (0.7 m) layers parallel to the surface; free board above.  Layers are
given to the solver as a per-cell stack (exact area overlap on sub-columns), the
flow is 7,000 Nm³/min of top gas at 2.5 bar, 420 K.

For each grid: one warm-up solve (imports, FiPy mesh build, first-call costs), then
the median of ``--repeat`` solves (wall clock, and CPU time of this process: on a
shared machine the CPU time is the quiet-machine figure); beside it the time of
``scipy.sparse.linalg.spsolve`` on the final linear system (FiPy's matrix for the last
iteration) and ``overhead`` = solve_s / (iterations · spsolve_s), i.e. the whole
nonlinear solve against that many bare sparse solves; then the same solve with
``assembly="fipy"`` (each step's matrix built by FiPy's terms: the reference path, the
default before issue 6).  The baseline is the plain loop: Picard (lagged coefficient,
under-relaxed θ = 0.5, no Anderson) with FiPy's terms and ``LinearLUSolver(tolerance=1e-14)``.

    FIPY_SOLVERS=scipy .venv/bin/python benchmarks/gas_speed.py [--json] [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("FIPY_SOLVERS", "scipy")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from gasflow import GasProperties, mass_flux_from_normal_flow, solve_gas  # noqa: E402
from gasflow.scenes import inclined_layered_throat  # noqa: E402

RADIUS_M = 5.4
FLOW_NM3_MIN = 7000.0
TOP_PRESSURE_PA = 2.5e5
GRIDS = ((30, 75), (60, 150), (120, 300))


def _timed(fn, repeat):
    """Median wall (perf_counter) and CPU (process_time) seconds of ``repeat`` calls, and the last result."""
    walls, cpus, out = [], [], None
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus), out


def run_case(nr, nz, repeat, gas, picard=True):
    sc = inclined_layered_throat(nr, nz, radius_m=RADIUS_M)
    surface = sc.pop("surface_z_m")
    flux = mass_flux_from_normal_flow(FLOW_NM3_MIN, np.pi * RADIUS_M**2, gas)
    args = dict(sc, inlet_mass_flux_kg_m2_s=flux, top_pressure_pa=TOP_PRESSURE_PA, gas=gas, surface_z_m=surface)
    solve_gas(**args)                                   # warm-up: imports, FiPy mesh, first builds
    wall, cpu, sol = _timed(lambda: solve_gas(**args), repeat)
    full = solve_gas(**args, keep_linear_system=True)
    a, b, w = full.linear_system
    from scipy.sparse.linalg import spsolve
    a_csc = a.tocsc()
    sp_wall, sp_cpu, x = _timed(lambda: spsolve(a_csc, b), max(repeat, 3))
    row = {
        "cells": nr * nz, "nr": nr, "nz": nz,
        "solve_s": wall, "solve_cpu_s": cpu, "iterations": sol.iterations,
        "spsolve_s": sp_wall, "spsolve_cpu_s": sp_cpu,
        "overhead": wall / (sol.iterations * sp_wall),
        "overhead_cpu": cpu / (sol.iterations * sp_cpu),
        "spsolve_max_dw_rel": float(np.max(np.abs(x - w)) / max(np.max(np.abs(w)), 1e-300)),
        "pressure_drop_pa": sol.pressure_drop_pa, "mass_balance_rel_error": sol.mass_balance_rel_error,
        "converged": sol.converged, "centre_flow_index": sol.centre_flow_index,
        "wall_flow_index": sol.wall_flow_index,
    }
    # The same solve with the matrix built by FiPy's terms each step (the reference path).
    solve_gas(**args, assembly="fipy")
    f_wall, f_cpu, fsol = _timed(lambda: solve_gas(**args, assembly="fipy"), repeat)
    row.update(fipy_terms_s=f_wall, fipy_terms_cpu_s=f_cpu, fipy_terms_iterations=fsol.iterations,
               fast_vs_fipy_terms_p_rel=float(np.max(np.abs(sol.pressure_pa - fsol.pressure_pa))
                                              / sol.pressure_drop_pa))
    if picard:
        # The plain loop: lagged coefficient, under-relaxed flux (θ = 0.5), FiPy's terms and LU each time.
        p_wall, p_cpu, pic = _timed(lambda: solve_gas(**args, method="picard", anderson_memory=0,
                                                      linear_solver="fipy", assembly="fipy"), 1)
        row.update(picard_s=p_wall, picard_cpu_s=p_cpu, picard_iterations=pic.iterations,
                   picard_converged=pic.converged,
                   picard_vs_newton_dp_rel=abs(pic.pressure_drop_pa / sol.pressure_drop_pa - 1))
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print a JSON list of records")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-picard", action="store_true", help="skip the Picard baseline")
    ap.add_argument("--grids", default=",".join(f"{a}x{b}" for a, b in GRIDS),
                    help="comma-separated NRxNZ list")
    ns = ap.parse_args(argv)
    gas = GasProperties.top_gas(420.0)
    grids = [tuple(int(v) for v in g.split("x")) for g in ns.grids.split(",")]
    rows = [run_case(nr, nz, ns.repeat, gas, picard=not ns.no_picard) for nr, nz in grids]
    if ns.json:
        print(json.dumps(rows, indent=1))
        return
    print("wall = perf_counter, cpu = process_time (the machine may be shared: cpu is the quiet-machine figure)")
    print(f"{'grid':>9} {'cells':>6} {'iter':>4} {'solve wall/cpu s':>17} {'spsolve wall/cpu s':>19} "
          f"{'overhead':>8} {'FiPy terms wall/cpu s':>21} {'picard it':>9} {'picard wall/cpu s':>18} {'dp Pa':>8} "
          f"{'mass err':>8}")
    for r in rows:
        pic = (f"{r['picard_iterations']:>9} {r['picard_s']:>8.3f}/{r['picard_cpu_s']:<8.3f}"
               if "picard_s" in r else f"{'-':>9} {'-':>18}")
        print(f"{r['nr']:>4}x{r['nz']:<4} {r['cells']:>6} {r['iterations']:>4} "
              f"{r['solve_s']:>8.3f}/{r['solve_cpu_s']:<8.3f} {r['spsolve_s']:>9.4f}/{r['spsolve_cpu_s']:<9.4f} "
              f"{r['overhead']:>8.2f} {r['fipy_terms_s']:>10.3f}/{r['fipy_terms_cpu_s']:<10.3f} {pic} "
              f"{r['pressure_drop_pa']:>8.1f} {r['mass_balance_rel_error']:>8.1e}")


if __name__ == "__main__":
    main()
