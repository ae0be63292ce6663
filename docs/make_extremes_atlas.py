"""Write docs/extremes.md: every numeric input of the case schema at the ends of its range.

    .venv/bin/python docs/make_extremes_atlas.py          # about 20 minutes (the DEM trials)
    .venv/bin/python docs/make_extremes_atlas.py --only dem.youngs,dem.normal   # those keys again

For each numeric key (a number, or a list of numbers) of `cases/schema.py` the script
takes cases/demo.toml (one cycle), sets the key to each end of its allowed range and to a
value just outside it, and records what the product does: `ran` (with the mass balance
of the run), `refused` (exit status 2 before any work, with the message), or `stopped`
(the model stopped the run, exit status 3, with the message).  The last column names the
test files that mention the key.  Keys of the DEM path are tried on
cases/demo-dem-quick.toml (one cycle), each run stopped after DEM_CAP_S of wall time.
"""

from __future__ import annotations

import math
import re
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cases import CaseError, loads_case  # noqa: E402
from cases.schema import Case  # noqa: E402
from cases.spec import spec_fields, Num, NumList, Table, TableDict, TableList  # noqa: E402
from coupling.model import build_model  # noqa: E402
from coupling.simulation import Simulation  # noqa: E402
from coupling.sweep import apply  # noqa: E402
from coupling.tomlwrite import dumps  # noqa: E402

DEMO = ROOT / "cases" / "demo.toml"
DEMO_DEM = ROOT / "cases" / "demo-dem-quick.toml"
# keys of the DEM path: tried on demo-dem-quick (a model build checks the parcel count, the
# sector, the chute, the time step), then run for DEM_CAP_S of wall time; the DEM tests
# (tests/test_dem_extremes.py and the files named in the last column) run them to the end
DEM_MATERIAL_KEYS = {"youngs_modulus_pa", "poisson_ratio", "restitution", "rolling_friction", "coarse_grain",
                     "rolling_alpha_mean", "rolling_alpha_spread", "size_drift"}


# DEM keys whose cost at an end is out of reach (parcel count, time step, settling): built only
DEM_COST_KEYS = {"dem.max_particles", "dem.coarse_grain", "materials.coke.coarse_grain",
                 "materials.sinter.coarse_grain", "dem.time_step_fraction", "dem.settle_time_s",
                 "dem.initial_bed_depth_m"}
DEM_CAP_S = 20.0
# keys that only exist together with another setting: tried with it
NEEDS = {"dem.normal_stiffness_n_m": {"dem.contact": "linear"}}


def is_dem_key(key: str) -> bool:
    return key.startswith("dem.") or (key.startswith("materials.") and key.split(".")[-1] in DEM_MATERIAL_KEYS)
# where a key of a repeated table is tried in the demo
# keys whose cost grows with the value: at their ends they are loaded and built, not run
COST_KEYS = {"case.cycles", "model.radial_nodes", "grid.nr", "grid.nz", "gas.max_iterations",
             "output.radial_stations", "output.vtk_revolve_segments"}
INSTANCE = {"materials": "materials.coke", "program.dumps": "program.dumps[1]",
            "program.dumps[1].rings": "program.dumps[1].rings[1]", "initial_burden.layers": None}


def numeric_keys(cls, prefix=""):
    for f, spec in spec_fields(cls):
        name = prefix + f.name
        if isinstance(spec, (Table, TableDict, TableList)):
            where = INSTANCE.get(name, name)
            if where is None:
                continue
            yield from numeric_keys(spec.cls, where + ".")
        elif isinstance(spec, (Num, NumList)):
            yield name, spec


def trial_values(spec):
    item = spec.item if isinstance(spec, NumList) else spec
    out = []
    span = item.hi - item.lo if math.isfinite(item.hi - item.lo) else 1.0
    for end, open_, sign in ((item.lo, item.lo_open, -1), (item.hi, item.hi_open, +1)):
        if not math.isfinite(end):
            continue
        label = "low" if sign < 0 else "high"
        inside = end - sign * 1e-6 * span if open_ else end
        outside = end + sign * max(1e-6 * span, 1e-9) if not open_ else end
        if item.integer:
            inside = int(round(end - sign)) if open_ else int(end)
            outside = int(end + sign) if not open_ else int(end)
        out.append((f"{label} end {inside:g}", inside))
        out.append((f"just outside {outside:g}", outside))
    if isinstance(spec, NumList):
        return [(lab, [v]) for lab, v in out]
    return out


class _Cap(Exception):
    pass


def outcome(text: str, run: bool = True, why: str = "the cost grows with this value",
            cap_s: float | None = None) -> str:
    """The result of one trial.  ``cap_s`` (DEM keys): stop the run after that much wall time
    inside a dump (the charger's progress callback) and report how far it got, fault-free."""
    try:
        case = loads_case(text, "demo.toml")
        model = build_model(case)
    except CaseError as exc:
        return "refused: " + exc.rule.replace("|", "/")
    except ValueError as exc:   # refused by the model's own checks at build (before any work)
        return "refused at build: " + str(exc).splitlines()[0].replace("|", "/")
    if not run:
        return f"accepted and built (not run here: {why})"
    sim = Simulation(model)
    where = {}
    if cap_s is not None:
        t0 = time.perf_counter()

        def cap(info):
            where.update(info)
            if time.perf_counter() - t0 > cap_s:
                raise _Cap
        model.charger.progress = cap
    try:
        s = sim.run()
    except _Cap:
        p = model.charger.engine.particles
        finite = bool(np.isfinite(p.position_m).all() and np.isfinite(p.velocity_m_s).all())
        return (f"ran {cap_s:g} s of wall time without a fault, to dump {sim.state.dumps_done + 1} at "
                f"t = {where.get('simulated_s', 0.0):.2f} s with {len(p)} parcels "
                f"({'all finite' if finite else 'NaN in the parcels (defect)'}); not run to the end")
    except (RuntimeError, ValueError) as exc:
        return "stopped: " + str(exc).replace("|", "/")
    bad = [v for d in s["dumps"] for v in d["surface"]["z_m"] if not math.isfinite(v)]
    if bad:
        return "ran, but NaN in the stock line (defect)"
    res = f"ran (mass balance {s['conservation']['mass_rel_error']:.0e}"
    gas = [c for c in s["cycles"] if "pressure_drop_pa" in c]
    if gas:
        c = gas[-1]
        res += (f"; gas Δp {c['pressure_drop_pa']:.3g} Pa, " +
                ("converged" if c["gas_converged"] else f"NOT converged (residual {c['gas_residual']:.1e})"))
    warnings = sum(len(d["warnings"]) for d in s["dumps"])
    if warnings:
        res += f"; {warnings} warning(s): " + s["dumps"][-1]["warnings"][0][:60] if s["dumps"][-1]["warnings"] else \
            f"; {warnings} warning(s)"
    return res + ")"


def covering_tests(key: str) -> str:
    leaf = re.sub(r"\[\d+\]", "", key.split(".")[-1])
    hits = sorted({p.name for p in (ROOT / "tests").glob("test_*.py") if leaf in p.read_text()})
    return ", ".join(hits) if hits else "—"


def main(only: tuple[str, ...] = ()) -> str:
    """The atlas; with ``only`` (key prefixes) just those keys are tried again and their rows
    replace the ones in the existing docs/extremes.md."""
    base = tomllib.loads(DEMO.read_text())
    base["case"]["cycles"] = 1
    base_dem = tomllib.loads(DEMO_DEM.read_text())
    base_dem["case"]["cycles"] = 1
    lines = ["# Extremes atlas", "",
             "Generated by `docs/make_extremes_atlas.py` from `cases/schema.py`: every numeric key of a case",
             "at the ends of its range and just outside, on `cases/demo.toml` run for one cycle (gas on).",
             "`refused` = exit status 2 before any work; `stopped` = the model stopped the run (exit status 3);",
             "`ran` = finished, with its mass balance.  Keys whose cost grows with the value (cycles, grid",
             "sizes, radial nodes) are only loaded and built at their ends.  Keys of the DEM path",
             "(`dem.*` and the materials' DEM keys) are tried on `cases/demo-dem-quick.toml` (one cycle)",
             f"and run for at most {DEM_CAP_S:g} s of wall time each: `ran N s without a fault` says how far",
             "the run got and that every parcel was finite there; the DEM keys whose cost grows without",
             "bound at one end (the parcel count, the step) are loaded and built only.", "",
             "| key | value | result | tests that mention the key |", "|---|---|---|---|"]
    old_rows = {}
    if only:
        for line in (ROOT / "docs" / "extremes.md").read_text().splitlines():
            if line.startswith("| `"):
                old_rows.setdefault(line.split("`")[1], []).append(line)
    for key, spec in numeric_keys(Case):
        if only and not key.startswith(only):
            lines += old_rows.get(key, [])
            continue
        for label, value in trial_values(spec):
            dem = is_dem_key(key)
            raw = tomllib.loads(dumps(base_dem if dem else base))
            try:
                for k, v in NEEDS.get(key, {}).items():
                    apply(raw, k, "set", v)
                apply(raw, key, "set", value)
            except ValueError:
                continue
            res = outcome(dumps(raw), run=key not in COST_KEYS and key not in DEM_COST_KEYS,
                          why="the cost grows with this value", cap_s=DEM_CAP_S if dem else None)
            if len(res) > 160:
                res = res[:157] + "..."
            lines.append(f"| `{key}` | {label} | {res} | {covering_tests(key)} |")
            print(lines[-1], flush=True)
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    # --only KEY[,KEY...]: try again only the keys starting with these (the rest kept from the file)
    args = sys.argv[1:]
    text = main(tuple(args[args.index("--only") + 1].split(",")) if "--only" in args else ())
    (ROOT / "docs" / "extremes.md").write_text(text)
    print("wrote docs/extremes.md")
