"""How much of a DEM run's pressure drop is its parcels' packing (docs/validation.md, "Where
the centre gas goes").

    .venv/bin/python docs/dem_packing.py RUN_DIR [RUN_DIR ...]

For every dump of a DEM run whose cells in run.h5 hold a gas solution, the gas is solved
three times on those cells (`coupling.gas_stage.GasStage`, the case of the run's
`case_file`, no DEM step):

1. as stored: must give the run's pressure drop and centre flow index again (it checks
   the procedure: the probe surface is the top of the stored layer stack, as in the run);
2. with every cell filled from the parcels (`from_particles == 1`) at the case's own bed
   porosities instead, blended by the cell's ore solid fraction f with the grid's mixing rule:
   1 − ε = 1 / (f/(1 − ε_ore) + (1 − f)/(1 − ε_coke)), which is what the profile model gives a
   cell of that composition;
3. as 2, but only where the parcels are denser than that (the loose cells under the surface
   kept).

Solve 2 is what a run made with `dem.bed_porosity = "materials"` gives on the same parcels
(the gas does not act on the parcels; tests/test_dem_cycle.py checks the two to 1e-9).

Needs one coke and one ore material (their porosity: `materials.*.porosity`, or 1 − bulk /
particle density).  Prints Δp and the centre and wall flow index of each.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def case_porosity(f_ore: np.ndarray, eps_ore: float, eps_coke: float) -> np.ndarray:
    """The bed porosity of a cell with ore solid fraction f_ore: the grid's mixing rule as the
    `dem.bed_porosity = "materials"` option applies it (`particle_fields.blended_porosity`,
    solid shares f and 1 − f), 1 − ε = 1 / (f/(1 − ε_ore) + (1 − f)/(1 − ε_coke))."""
    from coupling.particle_fields import blended_porosity
    f = np.asarray(f_ore, float)
    return blended_porosity(np.stack([f, 1.0 - f]), [eps_ore, eps_coke], np.ones(f.shape, bool))


def probe_surface(throat, tops_z_m: np.ndarray, r_centres_m: np.ndarray) -> np.ndarray:
    """The surface at the cell-centre radii as the run's gas stage takes it: `records.surface_at`
    of the top of the stored layer stack (its ξ nodes, then the wall)."""
    from types import SimpleNamespace
    from coupling.records import surface_at
    xi = np.linspace(0.0, 1.0, tops_z_m.shape[1])
    stack = SimpleNamespace(throat=throat, xi=xi, radii=lambda z: xi * throat.wall_radius(z))   # what surface_at reads of a Burden
    return surface_at(stack, tops_z_m[-1], r_centres_m)


FIELDS = ("porosity", "sauter_diameter_m", "shape_factor", "burden_fraction", "interior_fraction",
          "particle_density_kg_m3", "ore_fraction", "from_particles")


def packing_runs(run_dir: Path) -> list[dict]:
    """The three solves of every gas dump of a run (module docstring); one dict per dump."""
    from cases import load_case
    from charging.geometry import Throat
    from charging.setup import material_table
    from coupling.gas_stage import GasStage
    from coupling.grid import CellGrid
    summary = json.loads((run_dir / "summary.json").read_text())
    case = load_case(ROOT / summary["case_file"])
    materials, _ = material_table(case)
    eps = {}
    for m in (m for m in materials if m.kind != "mixed"):   # the mixed layer's material is the profile model's
        if m.kind in eps:
            raise SystemExit(f"{run_dir}: the packing check needs one coke and one ore material, the case has more")
        eps[m.kind] = m.porosity
    if set(eps) != {"coke", "ore"}:
        raise SystemExit(f"{run_dir}: the packing check needs one coke and one ore material")
    throat = Throat.from_case(case.furnace)
    out = []
    with h5py.File(run_dir / "run.h5", "r") as f:
        for name in sorted(f["dumps"]):
            g = f["dumps"][name]
            if "cells" not in g or "gas_velocity_m_s" not in g["cells"] or "from_particles" not in g["cells"]:
                continue
            c = g["cells"]
            cells = {k: c[k][:] for k in FIELDS}
            grid = CellGrid(c["r_edges_m"][:], c["z_edges_m"][:])
            surface = probe_surface(throat, g["tops_z_m"][:], grid.centres()[0])
            stage = GasStage(case, grid)
            radii = np.asarray(summary["radii_m"])
            nominal = case_porosity(cells["ore_fraction"], eps["ore"], eps["coke"])
            parcels = (cells["from_particles"] == 1) & (cells["burden_fraction"] > 0)   # not the free board above
            rows = {}
            for label, mask in (("stored", np.zeros_like(parcels)), ("case porosity", parcels),
                                ("case porosity where denser", parcels & (cells["porosity"] < nominal))):
                fields = dict(cells, porosity=np.where(mask, nominal, cells["porosity"]))
                fig, _, _ = stage.solve(fields, None, surface, radii)
                rows[label] = fig
            rec = json.loads(g.attrs["record"])
            out.append({"dump": int(name), "record": rec.get("gas", {}), "solves": rows, "cells": int(parcels.sum())})
    return out


def main(argv=None) -> int:
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    a = ap.parse_args(argv)
    for run in a.runs:
        for d in packing_runs(Path(run)):
            rec = d["record"]
            print(f"{run} dump {d['dump']} (run: {rec.get('pressure_drop_pa', float('nan')):.0f} Pa, centre "
                  f"{rec.get('centre_flow_index', float('nan')):.2f}; {d['cells']} parcel cells):")
            for label, fig in d["solves"].items():
                print(f"  {label:28s} {fig['pressure_drop_pa']:7.0f} Pa, centre / wall flow index "
                      f"{fig['centre_flow_index']:.2f} / {fig['wall_flow_index']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
