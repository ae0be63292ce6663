"""Where a run's centre flow index differs from a reference run's (docs/tradeoff.md, "Why the
gated sector's centre flow index is further off").

    .venv/bin/python docs/centre_flow.py REF_RUN RUN [--dump N] [--edges-m R1 R2 ...] [--json FILE]
    .venv/bin/python docs/centre_flow.py REF_RUN RUN [RUN ...] --depths-m D1 D2 ... [--json FILE]

Both runs must be of the same case on the same cell grid (a tradeoff ladder's rungs are).
The gas is solved (`coupling.gas_stage.GasStage`, no DEM step) on cells spliced from the two
runs' stored cells of dump N (default: the last with a gas solution):

* each run as stored (checks the procedure: must give the run's own figures again);
* the reference's cells with the run's *probe surface* only: the centre flow index is the
  area-mean u_z over r/R < 0.2 at 0.5 m under the surface (`gasflow.solution.flow_indices`),
  so where the surface stands decides which layers the probe reads;
* the reference with the run's cells (every field, surface kept) inside r < r_s, for each
  edge r_s (default 0.1, 0.2, 0.3, 0.45 and 0.6 of the grid's outer radius; the centre zone is
  r/R < 0.2), and the same with the run's surface too: how far out the difference comes from;
* the reference with one field of the run's in r < r_s (porosity, Sauter diameter, ore
  fraction with shape factor and density, in the cells that hold burden in both runs; or the
  bed's extent, the burden and interior fraction, with the run's properties where only the
  run has burden): which property carries it.

Prints Δp and the centre and wall flow index of each solve; `--json` writes them.

With `--depths-m` it instead solves each run's own stored cells with the gas probe at each
depth under the surface (`gas.probe_depth_m`; the case's is 0.5 m) and prints the centre flow
index of every run and its difference from the first's: how much of a difference is the depth
the index is read at.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from types import SimpleNamespace

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "docs"))

from dem_packing import FIELDS, probe_surface  # noqa: E402

GEOMETRY = ("burden_fraction", "interior_fraction", "from_particles")   # spliced together: where the bed is


def read_dump(run_dir: Path, dump: int | None) -> SimpleNamespace:
    """A run's dump N (default: its last with a gas solution): its summary, dump number,
    cells (the `FIELDS`), grid edges, layer tops (`tops_z_m`) and recorded gas figures."""
    summary = json.loads((run_dir / "summary.json").read_text())
    with h5py.File(run_dir / "run.h5", "r") as f:
        names = [n for n in sorted(f["dumps"]) if "gas_velocity_m_s" in f["dumps"][n].get("cells", {})]
        if not names:
            raise SystemExit(f"{run_dir}: no dump with a gas solution in run.h5")
        by_number = {int(n): n for n in names}
        if dump is not None and dump not in by_number:
            raise SystemExit(f"{run_dir}: dump {dump} has no gas solution (dumps with one: {sorted(by_number)})")
        name = names[-1] if dump is None else by_number[dump]
        g = f["dumps"][name]
        c = g["cells"]
        shape = c["porosity"].shape
        return SimpleNamespace(
            summary=summary, dump=int(name), r_edges_m=c["r_edges_m"][:], z_edges_m=c["z_edges_m"][:],
            cells={k: c[k][:] if k in c else np.zeros(shape, np.int8) for k in FIELDS},   # a profile run: no parcels
            tops_z_m=g["tops_z_m"][:], recorded=json.loads(g.attrs["record"]).get("gas", {}))


def read_runs(run_dirs: list[Path], dump: int | None):
    """The runs' dump N (default: the first run's last with a gas solution), checked to be on
    one cell grid, and what a gas solve on that grid needs: (dumps, case, throat, grid, radii)
    with the first run's case and output radii."""
    from cases import load_case
    from charging.geometry import Throat
    from coupling.grid import CellGrid
    first = read_dump(run_dirs[0], dump)
    dumps = [first] + [read_dump(d, first.dump) for d in run_dirs[1:]]
    for d, r in zip(run_dirs[1:], dumps[1:]):
        if not (np.array_equal(r.r_edges_m, first.r_edges_m) and np.array_equal(r.z_edges_m, first.z_edges_m)):
            raise SystemExit(f"{run_dirs[0]} and {d} are not on the same cell grid")
    case = load_case(ROOT / first.summary["case_file"])
    return (dumps, case, Throat.from_case(case.furnace), CellGrid(first.r_edges_m, first.z_edges_m),
            np.asarray(first.summary["radii_m"]))


def splice(ref: dict, run: dict, inner: np.ndarray, keys) -> dict:
    """The reference's cells with the run's values of `keys` in the columns where `inner`.

    A bed property alone (not the bed's extent, `GEOMETRY`) is taken only in cells that hold
    burden in both runs: a cell of free board has no porosity to give or take.  With the bed's
    extent the run's properties come too wherever the reference has no burden, so every cell
    that holds burden has that burden's properties."""
    out = dict(ref)
    both = (ref["burden_fraction"] > 0) & (run["burden_fraction"] > 0)
    if any(k in GEOMETRY for k in keys):
        where = inner[:, None] & np.ones_like(both)
        props = where & ~(ref["burden_fraction"] > 0)
        for k in FIELDS:
            take = where if k in keys else props
            out[k] = np.where(take, run[k], ref[k])
        return out
    for k in keys:
        out[k] = np.where(inner[:, None] & both, run[k], ref[k])
    return out


def solves(ref_dir: Path, run_dir: Path, dump: int | None = None, edges_m=None) -> dict:
    """The splices of the module docstring: {label: figures} and what they were made of."""
    from coupling.gas_stage import GasStage
    (ref, run), case, throat, grid, radii = read_runs([ref_dir, run_dir], dump)
    c_ref, c_run = ref.cells, run.cells
    rc = grid.centres()[0]
    stage = GasStage(case, grid)
    surf_ref = probe_surface(throat, ref.tops_z_m, rc)
    surf_run = probe_surface(throat, run.tops_z_m, rc)

    def solve(cells, surface):
        fig, _, _ = stage.solve(cells, None, surface, radii)
        return {k: float(fig[k]) for k in ("pressure_drop_pa", "centre_flow_index", "wall_flow_index")}

    rows = {"reference as stored": solve(c_ref, surf_ref), "run as stored": solve(c_run, surf_run),
            "reference, the run's surface": solve(c_ref, surf_run)}
    edges = [f * ref.r_edges_m[-1] for f in (0.1, 0.2, 0.3, 0.45, 0.6)] if edges_m is None else list(edges_m)
    for r_s in edges:
        inner = rc < r_s
        rows[f"run's cells r < {r_s:.3f} m"] = solve(splice(c_ref, c_run, inner, FIELDS), surf_ref)
        rows[f"run's cells and surface r < {r_s:.3f} m"] = solve(splice(c_ref, c_run, inner, FIELDS),
                                                                np.where(inner, surf_run, surf_ref))
        for label, keys in (("porosity", ("porosity",)), ("Sauter diameter", ("sauter_diameter_m",)),
                            ("ore fraction, shape factor, density", ("ore_fraction", "shape_factor", "particle_density_kg_m3")),
                            ("bed extent (burden, interior fraction)", GEOMETRY)):
            rows[f"run's {label} r < {r_s:.3f} m"] = solve(splice(c_ref, c_run, inner, keys), surf_ref)
    return {"reference": str(ref_dir), "run": str(run_dir), "dump": ref.dump,
            "recorded": {"reference": ref.recorded, "run": run.recorded},
            "probe_surface_m": {"r_m": rc.tolist(), "reference": surf_ref.tolist(), "run": surf_run.tolist()},
            "solves": rows}


def by_depth(run_dirs: list[Path], depths_m, dump: int | None = None) -> dict:
    """{depth: {run: centre flow index}} of each run's stored cells of dump N (default: the
    first run's last with a gas solution), the probe `depth` under the run's own surface."""
    import dataclasses
    from coupling.gas_stage import GasStage
    dumps, case, throat, grid, radii = read_runs(run_dirs, dump)
    rc = grid.centres()[0]
    out = {}
    for depth in depths_m:
        stage = GasStage(dataclasses.replace(case, gas=dataclasses.replace(case.gas, probe_depth_m=float(depth))), grid)
        out[float(depth)] = {str(d): float(stage.solve(r.cells, None, probe_surface(throat, r.tops_z_m, rc), radii)[0]
                                           ["centre_flow_index"]) for d, r in zip(run_dirs, dumps)}
    return out


def main(argv=None) -> int:
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ref")
    ap.add_argument("run", nargs="+")
    ap.add_argument("--dump", type=int)
    ap.add_argument("--edges-m", type=float, nargs="+")
    ap.add_argument("--depths-m", type=float, nargs="+")
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    if a.depths_m:
        res = by_depth([Path(a.ref)] + [Path(r) for r in a.run], a.depths_m, a.dump)
        for depth, row in res.items():
            ref = row[str(Path(a.ref))]
            print(f"probe {depth:g} m: " + "  ".join(f"{Path(k).parent.name or k} {v:.3f} ({v - ref:+.3f})" for k, v in row.items()))
        if a.json:
            Path(a.json).write_text(json.dumps(res, indent=1) + "\n")
        return 0
    if len(a.run) != 1:
        ap.error("the splices compare one run with the reference (several runs: with --depths-m)")
    res = solves(Path(a.ref), Path(a.run[0]), a.dump, a.edges_m)
    for who, rec in res["recorded"].items():
        print(f"{who} (dump {res['dump']}, as run): {rec.get('pressure_drop_pa', float('nan')):.0f} Pa, "
              f"centre {rec.get('centre_flow_index', float('nan')):.3f}")
    for label, fig in res["solves"].items():
        print(f"  {label:58s} {fig['pressure_drop_pa']:7.0f} Pa  centre {fig['centre_flow_index']:.3f}  "
              f"wall {fig['wall_flow_index']:.3f}")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
