"""Speed of the fast path: milliseconds per dump and per cycle on a case (default demo.toml).

    .venv/bin/python benchmarks/profile_speed.py [CASE] [--repeat 3] [--json]

Runs the whole case WITHOUT the gas solve and without writers (charging, descent,
mapping, records: the fast path's own work), after a warm-up run that loads the
numba cache, `repeat` times, and reports the best run (the least disturbed by other
load on the machine) and the median.  `--json` prints one JSON object with
`ms_per_dump` and `ms_per_cycle` (best run) and the details.  Two more figures:
`gas_ms_per_cycle`, the same run with the case's gas solve after every cycle, and
`io_ms_per_dump`, the run with gas and every writer (VTK, HDF5 checkpoint, summary)
into a temporary folder.  And `drag_ms_per_dump`, the run without gas but with
`model.flight_drag` (charging/flight_drag.py: each distinct flight integrated once, then
cached), best of `repeat` after its own warm-up, with `drag_cold_ms_per_dump`, its first run
with the flight cache emptied (every flight integrated); `drag_ratio` = drag_ms_per_dump /
ms_per_dump, measured in the same process.  And `seg_ms_per_dump` / `seg_ratio`, the run
without gas with every material's `heap_segregation` = 0.4 (charging/heap_segregation.py: a
size shift per ring, mapped into the cells), and `seg_gas_ratio`, the same with the gas solve
against `gas_ms_per_cycle`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cases import load_case  # noqa: E402
from coupling.model import build_model  # noqa: E402
from coupling.simulation import Simulation  # noqa: E402


def one_run(case, writers=()):
    sim = Simulation(build_model(case), writers)
    t0 = time.perf_counter()
    sim.run()
    return time.perf_counter() - t0, sim


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case", nargs="?", default=str(ROOT / "cases" / "demo.toml"))
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    with_gas = load_case(args.case)
    case = dataclasses.replace(with_gas, gas=dataclasses.replace(with_gas.gas, enabled=False))
    one_run(case)  # warm-up: numba cache, trajectory cache
    runs = []
    for _ in range(args.repeat):
        wall, sim = one_run(case)
        runs.append(wall)
    gas_wall = None
    if with_gas.gas.enabled:
        one_run(with_gas)  # warm-up of FiPy
        gas_wall = min(one_run(with_gas)[0] for _ in range(max(1, args.repeat - 1)))
    ndumps = len(sim.state.dumps)
    ncycles = len(sim.state.cycles)
    best = min(runs)
    from charging import flight_drag
    drag_case = dataclasses.replace(case, model=dataclasses.replace(case.model, flight_drag=True))
    flight_drag.flight.cache_clear()
    drag_cold = one_run(drag_case)[0]
    drag_best = min(one_run(drag_case)[0] for _ in range(args.repeat))
    def segregated(c):
        mats = {k: dataclasses.replace(m, heap_segregation=0.4) for k, m in c.materials.items()}
        return dataclasses.replace(c, materials=mats)
    seg_best = min(one_run(segregated(case))[0] for _ in range(args.repeat))
    seg_gas = None
    if gas_wall is not None:
        seg_gas = min(one_run(segregated(with_gas))[0] for _ in range(max(1, args.repeat - 1)))
    from coupling.writers import CheckpointWriter, SummaryWriter, VtkWriter
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        io_wall, _ = one_run(with_gas, [VtkWriter(out), SummaryWriter(out), CheckpointWriter(out)])
    result = {
        "case": case.case.name, "dumps": ndumps, "cycles": ncycles, "repeat": args.repeat,
        "ms_per_dump": 1e3 * best / ndumps, "ms_per_cycle": 1e3 * best / ncycles,
        "median_ms_per_dump": 1e3 * statistics.median(runs) / ndumps,
        "io_ms_per_dump": 1e3 * io_wall / ndumps,
        "gas_ms_per_cycle": None if gas_wall is None else 1e3 * gas_wall / ncycles,
        "drag_ms_per_dump": 1e3 * drag_best / ndumps, "drag_cold_ms_per_dump": 1e3 * drag_cold / ndumps,
        "drag_ratio": drag_best / best,
        "seg_ms_per_dump": 1e3 * seg_best / ndumps, "seg_ratio": seg_best / best,
        "seg_gas_ratio": None if seg_gas is None else seg_gas / gas_wall,
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{case.case.name}: {ndumps} dumps, {ncycles} cycles, best of {args.repeat}")
        print(f"  model only : {result['ms_per_dump']:.1f} ms per dump, {result['ms_per_cycle']:.1f} ms per cycle "
              f"(median {result['median_ms_per_dump']:.1f} ms per dump)")
        if gas_wall is not None:
            print(f"  with gas   : {result['gas_ms_per_cycle']:.1f} ms per cycle (one FiPy Ergun solve per cycle)")
        print(f"  with output: {result['io_ms_per_dump']:.1f} ms per dump (gas, VTK, HDF5 checkpoint, summary.json)")
        print(f"  flight drag: {result['drag_ms_per_dump']:.1f} ms per dump, {result['drag_ratio']:.2f} x the model "
              f"only (first run, every flight integrated: {result['drag_cold_ms_per_dump']:.1f} ms per dump)")
        print(f"  heap segregation 0.4: {result['seg_ms_per_dump']:.1f} ms per dump, {result['seg_ratio']:.2f} x the "
              "model only" + ("" if seg_gas is None else f"; with gas {result['seg_gas_ratio']:.2f} x"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
