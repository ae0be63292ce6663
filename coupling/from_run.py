"""Start a run from another run's bed: `initial_burden.from_run`.

A what-if study of a charging change asks how the furnace goes from the state it is in to the
state the new program gives: how many cycles the stock line, Lo/Lc and the bed's deep layers
take to settle, and where they pass on the way.  That study starts from the bed the old program
left, not from an initial burden.  ``initial_burden.from_run = "results/demo"`` takes the bed
of that run (any bfsim run: profile or DEM, finished or stopped) at its last checkpoint at a
cycle's end, and the new run starts from it as from a spin-up (coupling/spin_up.py): its layers
become the initial bed (dump 0, cycle 0), the removal ledger starts at zero, and the run's
cycle 1 is measured against the source's last cycle (coupling/periodic.py), so its
``change_from_previous`` is the step the new program makes from the old state.

What must agree, since the bed's layers are kept as they lie: the throat geometry, the profile
model's radial nodes, and each of the bed's materials in the properties the bed holds it with
(kind, densities, porosity, Sauter diameter, shape factor; for a mixed layer, the
model.mixed_layer keys that make it).  The program, the descent, the charging model, the
materials' charging properties (repose, friction, DEM), the gas and the outputs may differ.
A DEM source gives its layer stack, not its parcels: a DEM run from it builds its frozen
support from the layers, as after a spin-up.  A spin-up (`spin_up_cycles`) then starts from
this bed.  Every refusal is a CaseError naming the key and the folder, before any work.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cases import CaseError

KEY = "initial_burden.from_run"
# what the bed holds of a material: a change of these would change the bed already laid
BED_FIELDS = ("kind", "bulk_density_kg_m3", "particle_density_kg_m3", "porosity", "sauter_diameter_m",
              "shape_factor", "ore_solid_fraction", "ore_mass_fraction")
THROAT_KEYS = ("throat_radius_m", "throat_top_m", "throat_height_m", "domain_bottom_m", "shaft_angle_deg")


def folder(case) -> Path:
    """The source run's folder: the key's value, relative to the case file's folder."""
    p = Path(case.initial_burden.from_run).expanduser()
    return p if p.is_absolute() else Path(case.path).parent / p


def anchored(raw: dict, base_dir: Path) -> dict:
    """A raw case (parsed TOML) whose relative from_run is made absolute against `base_dir`, for a
    case text written to another folder (a sweep's point, a trade-off's rung)."""
    value = raw.get("initial_burden", {}).get("from_run")
    if isinstance(value, str) and value and not Path(value).expanduser().is_absolute():
        raw["initial_burden"]["from_run"] = str((base_dir / value).resolve())
    return raw


def _refuse(case, msg: str) -> CaseError:
    return CaseError(msg, file=case.path, key=KEY, value=case.initial_burden.from_run)


def _source_checkpoint(case, src_dir: Path):
    """(checkpoint path, source case, its dumps per cycle): the source's last readable checkpoint
    at a cycle's end.  Only the newest checkpoints are opened, not each of a long run's."""
    from charging.dem.atomic import unreadable_h5
    from cases import loads_case
    from .restore import case_as_run
    from .writers import CHECKPOINTS

    if not src_dir.is_dir():
        raise _refuse(case, f"is not a folder ({src_dir}): name the output folder of an earlier bfsim run")
    cps = sorted((src_dir / CHECKPOINTS).glob("dump_*.h5"))
    if not cps:
        raise _refuse(case, f"{src_dir} holds no checkpoint ({CHECKPOINTS}/dump_*.h5): is it a bfsim run's output "
                            "folder, and did the run finish a dump?")
    newest = next((cp for cp in reversed(cps) if unreadable_h5(cp) is None), None)
    if newest is None:
        raise _refuse(case, f"no checkpoint in {src_dir / CHECKPOINTS} can be read")
    try:
        src = loads_case(case_as_run(newest), str(newest))
    except CaseError as exc:
        raise _refuse(case, f"the case of the run in {src_dir} cannot be read by this version: {exc}") from None
    n = len(src.program.dumps)
    ends = [cp for cp in cps if n and int(cp.stem.split("_")[1]) % n == 0 and cp <= newest]
    chosen = next((cp for cp in reversed(ends) if cp == newest or unreadable_h5(cp) is None), None)
    if chosen is None:
        raise _refuse(case, f"the run in {src_dir} has no readable checkpoint at the end of a cycle "
                            f"(its checkpoints: {', '.join(cp.name for cp in cps[-3:])}): let it finish a cycle "
                            "(bfsim run --resume)")
    return chosen, src, n


def _records(case, src, src_dir: Path, state: dict, n: int) -> tuple[dict | None, dict | None, int | None]:
    """(last dump record, last cycle record, periodic_from_cycle by the source's tolerances) of the
    source at the checkpoint whose ``state`` is given: the records from the checkpoint itself (it
    holds those made since the one before, its own dump's and cycle's among them), the periodic
    cycle from the source's summary.json where that is of the same dump, else from every
    checkpoint's records."""
    import json
    from . import periodic
    from .writers import checkpoint_history
    dumps_done = int(state["dumps_done"])
    dumps = state.get("new_dump_records", state.get("dump_records")) or []
    cycles = state.get("new_cycle_records", state.get("cycle_records")) or []
    last_dump = dumps[-1] if dumps and dumps[-1]["dump"] == dumps_done else None
    last_cycle = cycles[-1] if cycles and cycles[-1]["cycle"] == dumps_done // n else None
    summary = None
    try:
        summary = json.loads((src_dir / "summary.json").read_text())
    except (OSError, ValueError):
        pass
    if summary is not None and len(summary.get("dumps", ())) == dumps_done and "periodic" in summary:
        return last_dump, last_cycle, summary["periodic"]["from_cycle"]
    try:
        all_dumps, all_cycles = checkpoint_history(src_dir, dumps_done)
    except ValueError as exc:
        raise _refuse(case, f"the records of the run in {src_dir} are incomplete: {exc}") from None
    return all_dumps[-1], all_cycles[-1] if all_cycles else None, periodic.from_cycle(
        all_cycles, periodic.tolerances(src.output))


def _check_compatible(case, src, src_dir: Path, src_mats: dict, layer_names: list[str], model) -> None:
    """Refuse a source whose bed this case cannot hold as laid (module docstring)."""
    from charging.geometry import Throat

    if Throat.from_case(src.furnace) != model.throat:
        diff = [f"furnace.{k} {getattr(src.furnace, k):g} there, {getattr(case.furnace, k):g} here"
                for k in THROAT_KEYS if getattr(src.furnace, k) != getattr(case.furnace, k)]
        raise _refuse(case, f"the run in {src_dir} has another throat ({'; '.join(diff)}): its bed does not fit "
                            "this one")
    if src.model.radial_nodes != case.model.radial_nodes:
        raise _refuse(case, f"the run in {src_dir} has model.radial_nodes = {src.model.radial_nodes}, this case "
                            f"{case.model.radial_nodes}: its bed's layers are given at its nodes")
    for name in layer_names:
        if name not in model.index:
            raise _refuse(case, f"the bed of the run in {src_dir} holds material '{name}', which this case does not "
                                f"define: add it to [materials] as that run had it")
        a, b = src_mats[name], model.materials[model.index[name]]
        diff = [f"{k} {getattr(a, k):.6g} there, {getattr(b, k):.6g} here" if k != "kind" else
                f"kind {a.kind!r} there, {b.kind!r} here"
                for k in BED_FIELDS if getattr(a, k) != getattr(b, k)]
        if diff:
            where = ("[model.mixed_layer] or the materials it mixes" if a.kind == "mixed"
                     else f"[materials.{name}]")
            raise _refuse(case, f"the bed of the run in {src_dir} holds '{name}' with other properties "
                                f"({'; '.join(diff)}): {where} must give the bed's materials as that run had them")


def source_bed(model):
    """(burden, record): the bed of the run that ``initial_burden.from_run`` names, in this
    model's throat and materials, relabelled as an initial bed; raises CaseError (module
    docstring) if it cannot be taken."""
    from charging.burden import Burden
    from charging.setup import material_table
    from . import h5io, periodic

    case = model.case
    src_dir = folder(case)
    cp, src, n = _source_checkpoint(case, src_dir)
    d = h5io.read_checkpoint(cp)["state"]
    src_table = material_table(src)[0]
    names = [src_table[int(i)].name for i in d["layer_material"]]
    in_bed = sorted(set(names), key=lambda nm: (nm.startswith("mixed:"), nm))   # a case's materials before mixes
    _check_compatible(case, src, src_dir, {m.name: m for m in src_table}, in_bed, model)
    arrays = dict(d, layer_material=np.array([model.index[nm] for nm in names], dtype=np.int64))
    burden = Burden.from_arrays(model.throat, model.materials, arrays).as_initial_bed()
    dumps_done = int(d["dumps_done"])
    last_dump, last, from_cycle = _records(case, src, src_dir, d, n)
    record = {"folder": str(src_dir.resolve()), "case": src.case.name, "checkpoint": cp.name,
              "dumps": dumps_done, "cycles": dumps_done // n, "furnace_time_s": float(d["time_s"]),
              "charging_model": src.model.charging, "periodic_from_cycle": from_cycle}
    if last is not None and last_dump is not None and src.output.radial_stations == case.output.radial_stations:
        record.update(periodic.baseline(last, last_dump))    # what the run's first cycle is measured against
    return burden, record


def describe(record: dict) -> str:
    """One line on where a run starts (bfsim check, the run's first line)."""
    per = "" if record["periodic_from_cycle"] is None else f", periodic from its cycle {record['periodic_from_cycle']}"
    return (f"from the bed of run {record['case']} ({record['folder']}) after its cycle {record['cycles']} "
            f"({record['charging_model']}{per})")
