"""Write docs/extremes.md: every numeric input of the case schema at the ends of its range.

    .venv/bin/python docs/make_extremes_atlas.py          # about 20 minutes (the DEM trials)
    .venv/bin/python docs/make_extremes_atlas.py --only dem.youngs,dem.normal   # those keys again

For each numeric key (a number, or a list of numbers) of `cases/schema.py` the script
takes cases/demo.toml (one cycle), sets the key to each end of its allowed range and to a
value just outside it (`cases.ends`: a list's end in its smallest or largest entry, and at
the ends the partner edits that keep the case consistent), and records what the product
does: `ran` (with every writer of `bfsim run`, and the mass balance of the run), `refused`
(exit status 2 before any work, with the message), or `stopped` (the model stopped the run,
exit status 3, with the message).  The last column names the test files that mention the
key (tests/test_key_ends.py runs them all).  Keys of the DEM path are tried on
cases/demo-dem-quick.toml (one cycle), each run stopped after DEM_CAP_S of wall time.
"""

from __future__ import annotations

import math
import re
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cases import CaseError, loads_case  # noqa: E402
from cases.schema import Case  # noqa: E402
from cases.ends import PARTNERS, is_costly, is_dem_key, numeric_keys, place, trial_values  # noqa: E402
from coupling.cli import RunStopped, run_case  # noqa: E402
from coupling.model import build_model  # noqa: E402
from coupling.simulation import Simulation  # noqa: E402
from coupling.tomlwrite import dumps  # noqa: E402

DEMO = ROOT / "cases" / "demo.toml"
DEMO_DEM = ROOT / "cases" / "demo-dem-quick.toml"
# keys of the DEM path: tried on demo-dem-quick (a model build checks the parcel count, the
# sector, the chute, the time step), then run for DEM_CAP_S of wall time; the DEM tests
# (tests/test_dem_extremes.py and the files named in the last column) run them to the end
DEM_CAP_S = 20.0
# keys that only exist together with another setting: tried with it
NEEDS = {"dem.normal_stiffness_n_m": {"dem.contact": "linear"}}


class _Cap(Exception):
    pass


def outcome(text: str, run: bool = True, cap_s: float | None = None) -> str:
    """The result of one trial.  A fast-path trial runs with every writer of `bfsim run`
    (summary, checkpoints, VTK, plots) into a scratch folder.  ``cap_s`` (DEM keys): stop the
    run after that much wall time inside a dump (the charger's progress callback) and report
    how far it got, fault-free."""
    try:
        case = loads_case(text, "demo.toml")
        model = build_model(case)
    except CaseError as exc:
        return "refused: " + exc.rule.replace("|", "/")
    except ValueError as exc:   # refused by the model's own checks at build (before any work)
        return "refused at build: " + str(exc).splitlines()[0].replace("|", "/")
    if not run:
        return "accepted and built (not run here: the cost grows out of reach toward this end)"
    if cap_s is None:
        with tempfile.TemporaryDirectory() as scratch:
            try:
                s = run_case(case, Path(scratch) / "out")
            except RunStopped as exc:
                return "stopped: " + str(exc).split(": ", 1)[-1].splitlines()[0].replace("|", "/")
    else:
        sim = Simulation(model)
        where = {}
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


LAB_SCENES = {"pile": ROOT / "cases" / "lab" / "pile.toml", "bed": ROOT / "cases" / "lab" / "bed.toml",
              "delivery": ROOT / "cases" / "tata" / "tata-d1-hybrid.toml"}


def _finite_h5(folder: Path) -> bool:
    """Every float array of the HDF5 files of a delivery checkpoint (a folder) is finite."""
    import h5py
    ok = [True]

    def visit(_name, obj):
        if isinstance(obj, h5py.Dataset) and obj.dtype.kind == "f" and obj.size and not np.isfinite(obj[()]).all():
            ok[0] = False
    for path in sorted(Path(folder).glob("*.h5")):
        with h5py.File(path, "r") as f:
            f.visititems(visit)
    return ok[0]


def lab_outcome(scene: str, text: str, cap_s: float) -> str:
    """One trial of a lab or delivery scene key: loaded (refused?), then run for at most
    `cap_s` of wall time: a pile or bed through its progress callback, a delivery scene to a
    checkpoint at that wall time (its every float array checked finite)."""
    from cases.lab_schema import loads_lab_case
    from charging.dem import delivery_restart as rs
    from charging.dem.delivery import run_delivery
    from charging.dem.lab import run_bed, run_pile
    path = LAB_SCENES[scene]
    try:
        case = loads_lab_case(text, str(path))
    except CaseError as exc:
        return "refused: " + exc.rule.replace("|", "/")
    t0, seen = time.perf_counter(), {}
    try:
        if scene == "delivery":
            with tempfile.TemporaryDirectory() as scratch:
                try:
                    res = run_delivery(case, checkpoint_dir=Path(scratch), max_wall_min=cap_s / 60.0)
                except rs.DeliveryStopped as stop:
                    finite = _finite_h5(stop.path)
                    return (f"ran {cap_s:g} s of wall time without a fault, to t = {stop.time_s:.2f} s of the "
                            f"{case.charge.mass_t:g} t charge ({'all finite' if finite else 'NaN (defect)'}); "
                            "not run to the end")
            fig, m_in = res["figures"], res["inserted_kg"]
            if not m_in > 0.0:
                return "ran, but nothing was inserted (defect: the charge should have been refused)"
            balance = abs(m_in - res["delivered_kg"] - res["left_kg"]) / m_in
            return (f"ran (mass balance {balance:.0e}; delivered {res['delivered_kg'] / m_in:.3f} of the charge, "
                    f"mean ring CoV {fig['mean_cov']:.3f})")

        def cap(stage, eng):
            seen["eng"] = eng
            if time.perf_counter() - t0 > cap_s:
                raise _Cap
        res = (run_pile if scene == "pile" else run_bed)(case, progress=cap)
    except _Cap:
        p = seen["eng"].particles
        finite = bool(np.isfinite(p.position_m).all() and np.isfinite(p.velocity_m_s).all())
        return (f"ran {cap_s:g} s of wall time without a fault, to t = {seen['eng'].time_s:.3f} s with "
                f"{len(p)} particles ({'all finite' if finite else 'NaN in the particles (defect)'}); not run to the end")
    except CaseError as exc:        # refused as the engine is built (an unsafe time step), before it runs
        return "refused at build: " + exc.rule.replace("|", "/")
    except (RuntimeError, ValueError) as exc:
        return "stopped: " + str(exc).splitlines()[0].replace("|", "/")
    finite = bool(np.isfinite(res["position_m"]).all())
    if scene == "pile":
        from charging.dem.lab import pile_warnings
        flags = [w.split(":")[0].split(" after")[0] for w in pile_warnings(case, res)]
        what = f"angle of repose {res['measure']['angle_deg']:.1f} deg" + "".join(f", warns: {w}" for w in flags)
    else:
        what = f"bed height {res['bed_height_m']:.4f} m"
    return f"ran ({what}; {'all finite' if finite else 'NaN in the positions (defect)'})"


def lab_rows(only: tuple[str, ...], old_rows: dict) -> list[str]:
    """The lab and delivery scenes' rows: key column `scene: key`."""
    from cases.lab_schema import CASE_CLASSES
    lines = []
    for scene, cls in CASE_CLASSES.items():
        base = LAB_SCENES[scene].read_text()
        for key, spec in numeric_keys(cls):
            name = f"{scene}: {key}"
            if only and not name.startswith(only):
                lines += old_rows.get(name, [])
                continue
            for label, kind, value in trial_values(spec):
                raw = tomllib.loads(base)
                place(raw, key, value, label, partners=False, schema=cls)
                res = lab_outcome(scene, dumps(raw), DEM_CAP_S)
                if len(res) > 220:
                    res = res[:217] + "..."
                lines.append(f"| `{name}` | {label} | {res} | {covering_tests(key)} |")
                print(lines[-1], flush=True)
    return lines


def covering_tests(key: str) -> str:
    """The test files that name the key's leaf; tests/test_key_ends.py runs every key (the
    fast path's at their ends, the DEM's just outside), whether it names it or not."""
    leaf = re.sub(r"\[\d+\]", "", key.split(".")[-1])
    hits = {p.name for p in (ROOT / "tests").glob("test_*.py") if leaf in p.read_text()}
    hits.add("test_key_ends.py")
    return ", ".join(sorted(hits))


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
             "`ran` = finished (with every writer of `bfsim run`: summary, checkpoints, VTK, plots), with its",
             "mass balance.  A list key's end goes into the entry holding the list's smallest (largest) value,",
             "so the list keeps its length; where a key is tied to others by a cross-check, the partner edits",
             "that keep the case consistent are named in brackets (`cases/ends.py`, `PARTNERS`), so that the",
             "end is run rather than refused by the cross-check.  Keys of the DEM path",
             "(`dem.*` and the materials' DEM keys) are tried on `cases/demo-dem-quick.toml` (one cycle)",
             f"and run for at most {DEM_CAP_S:g} s of wall time each: `ran N s without a fault` says how far",
             "the run got and that every parcel was finite there.  At the ends toward which a key's cost grows",
             "out of reach (`cases/ends.py`, `COSTLY_END`: the cycle count's high end, the DEM's fine",
             "coarse-graining and time step, long settling, a deep support) the case is loaded and built only.",
             "The fast path's ends are also run by `tests/test_key_ends.py`.", "",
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
        for label, kind, value in trial_values(spec):
            dem = is_dem_key(key)
            raw = tomllib.loads(dumps(base_dem if dem else base))
            for k, v in NEEDS.get(key, {}).items():
                place(raw, k, v)
            place(raw, key, value, label, partners=kind == "end")
            res = outcome(dumps(raw), run=not is_costly(key, label), cap_s=DEM_CAP_S if dem else None)
            if key in PARTNERS and kind == "end":
                res = f"{res} [with {PARTNERS[key]}]"
            if len(res) > 220:
                res = res[:217] + "..."
            lines.append(f"| `{key}` | {label} | {res} | {covering_tests(key)} |")
            print(lines[-1], flush=True)
    lines += ["", "## Lab and delivery scenes", "",
              "The keys of `cases/lab/pile.toml`, `cases/lab/bed.toml` and a delivery scene",
              "(`cases/tata/tata-d1-hybrid.toml`), each at the ends of its range and just outside it (a list's",
              f"end in its smallest or largest entry; no partner edits), each run for at most {DEM_CAP_S:g} s of wall",
              "time: a pile or bed through its progress callback (its particles then checked finite), a",
              "delivery scene to a checkpoint at that wall time (its every float array checked finite).",
              "`tests/test_key_ends.py` loads them all and pins the refused ends.", "",
              "| key | value | result | tests that mention the key |", "|---|---|---|---|"]
    lines += lab_rows(only, old_rows)
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    # --only KEY[,KEY...]: try again only the keys starting with these (the rest kept from the file)
    args = sys.argv[1:]
    text = main(tuple(args[args.index("--only") + 1].split(",")) if "--only" in args else ())
    (ROOT / "docs" / "extremes.md").write_text(text)
    print("wrote docs/extremes.md")
