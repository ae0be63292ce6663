"""The gas solve again on a finished DEM run's final state, with the current cell fields.

    .venv/bin/python docs/regas.py RUN_DIR [RUN_DIR ...] [--old-floor]

RUN_DIR is a run's output folder (e.g. results/mio-tradeoff/rungs/dem-shipped/run).  The
script rebuilds the model from the case text its last checkpoint holds,
restores the state of the last checkpoint (the burden and the parcels, frozen and banked), maps
the cells and solves the gas as the run did after its last dump, and prints the pressure drop
and the centre and wall flow indices beside those in the run's summary.json.  With
``--old-floor`` the parcels' bed floor is the lowest parcel bottom per column, the rule before
2026-12-15 17:40 (``coupling.particle_fields.bed_floor``); it must reproduce the summary, which
checks the procedure.  No DEM step is taken.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def lowest_bottom(position_m, radius_m, r_edges_m):
    """The bed floor rule before 2026-12-15: the lowest parcel bottom of each radial column."""
    r = np.hypot(position_m[:, 0], position_m[:, 1])
    ir = np.clip(np.searchsorted(r_edges_m, r, side="right") - 1, 0, len(r_edges_m) - 2)
    out = np.full(len(r_edges_m) - 1, np.inf)
    np.minimum.at(out, ir, position_m[:, 2] - radius_m)
    return out


def regas(run_dir: Path) -> dict:
    from coupling.restore import restored_run
    from coupling.simulation import Simulation

    model, state = restored_run(run_dir)       # the case the run was made from, as `bfsim run --resume` restores it
    fig, cells, _warnings = Simulation(model, state=state).gas()
    old = json.loads((run_dir / "summary.json").read_text())["dumps"][-1]["gas"]
    keys = ("pressure_drop_pa", "centre_flow_index", "wall_flow_index")
    return {"run": str(run_dir), "now": {k: fig.get(k) for k in keys}, "summary": {k: old.get(k) for k in keys},
            "near_void_cells": int(np.count_nonzero(cells.get("from_particles", 0) == 2))}


if __name__ == "__main__":
    args = sys.argv[1:]
    if "--old-floor" in args:
        args.remove("--old-floor")
        import coupling.simulation as sim_mod
        sim_mod.bed_floor = lowest_bottom
    for a in args:
        print(json.dumps(regas(Path(a))))
