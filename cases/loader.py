"""Load a TOML case file into the frozen `Case`, refusing bad input before any work.

Each error names the file, the dotted key, the value and the allowed range;
unknown keys get a "did you mean".  Cross-key rules (set point inside the
throat, materials that exist, notch numbers in the table, ...) are checked
here too; rules that need a model (the descent law's sign, a dump that
overfills the throat) are checked by `coupling.prepare` before any output is
written.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import tomllib
from pathlib import Path
from typing import Any

from .schema import Case
from .spec import REQUIRED, CaseError, Table, TableDict, TableList


def load_case(path: str | Path) -> Case:
    """Read, parse and validate a case file; raise CaseError on any user error."""
    path = Path(path)
    fname = str(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise CaseError("case file not found", file=fname) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(f"cannot read the case file ({exc})", file=fname) from None
    return loads_case(text, fname)


def loads_case(text: str, fname: str = "<string>") -> Case:
    """Parse and validate case text (the file name is used in messages)."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"not valid TOML: {exc}", file=fname) from None
    case = _build(Case, raw, "", fname, skip=("path", "text"))
    case = dataclasses.replace(case, path=fname, text=text)
    _cross_checks(case, fname)
    return case


def resolved_json(case: Case) -> str:
    """The case as this code reads it, every default filled in: JSON with sorted keys, without
    the file's path and text.  A checkpoint records it beside the text, so that a resume can
    tell a default that changed since the run from a file that did not (coupling/cli.py,
    `_check_resumable`)."""
    d = dataclasses.asdict(case)
    d.pop("path")
    d.pop("text")
    return json.dumps(d, sort_keys=True, default=str)


def flat_keys(resolved: str) -> dict[str, str]:
    """Dotted key -> the value's JSON text, for a `resolved_json` string (tables are walked,
    arrays are leaves): the form in which two resolved cases are compared key by key."""
    out: dict[str, str] = {}

    def walk(d: dict, prefix: str) -> None:
        for k, v in d.items():
            if isinstance(v, dict):
                walk(v, f"{prefix}{k}.")
            else:
                out[prefix + k] = json.dumps(v, sort_keys=True)
    walk(json.loads(resolved), "")
    return out


def changed_keys(ran: dict[str, str], now: dict[str, str], ignore: tuple = ()) -> list[str]:
    """The dotted keys whose values differ between two `flat_keys` dicts (or that one lacks)."""
    return sorted(k for k in ran.keys() | now.keys() if k not in ignore and ran.get(k) != now.get(k))


# Keys added to the schema since checkpoints began to record the resolved case (5a8bd00), each
# at a default that reproduces what the code computed before it: a run recorded before a key
# existed ran as that default does, so the resume check takes it so (`with_added_keys`) instead
# of refusing the run as made under another default.  A key added at a default that changes
# what a case computes must not be listed here.  Value: the commit that added the key.
ADDED_KEYS = {
    "output.periodic_stock_line_m": "3409aa3", "output.periodic_lo_lc": "3409aa3",
    "output.periodic_bed_gain": "3409aa3", "output.periodic_pressure_drop_rel": "3409aa3",
    "initial_burden.spin_up_cycles": "9ca7fa5", "initial_burden.from_run": "b57af75",
    "model.flight_drag": "ffeec00", "model.flight_gas_velocity_m_s": "ffeec00", "model.flight_drag_law": "6309338",
    "materials.*.heap_segregation": "06d70a3", "dem.lo_lc_min_coke_parcels": "5e5ec0e",
}


def with_added_keys(ran: dict[str, str], as_read_now: dict[str, str]) -> dict[str, str]:
    """`ran` (a recorded resolved case's `flat_keys`) with each ADDED_KEYS key it lacks taken
    from `as_read_now`, its recorded text read today: that key's default (the text predates it)."""
    missing = {k: v for k, v in as_read_now.items() if k not in ran and general_key(k) in ADDED_KEYS}
    return {**ran, **missing}


def general_key(dotted: str) -> str:
    """A material's key under the wildcard of ADDED_KEYS: materials.<name>.k → materials.*.k."""
    parts = dotted.split(".")
    return "materials.*." + ".".join(parts[2:]) if parts[0] == "materials" and len(parts) > 2 else dotted


def describe_changes(ran: dict[str, str], now: dict[str, str], keys: list[str], at_most: int = 6) -> str:
    """'key = value there, value here; ...' for the first `at_most` of `keys` (for messages)."""
    text = "; ".join(f"{k} = {ran.get(k, '(none)')} there, {now.get(k, '(none)')} here" for k in keys[:at_most])
    return text + (f" and {len(keys) - at_most} more" if len(keys) > at_most else "")


def default_changed(ran: dict[str, str], now: dict[str, str], keys: list[str]) -> str:
    """The refusal's text for a run whose case file is unchanged but was read with other
    defaults, and what to do (both resume checks: the cycle's and a delivery scene's)."""
    return (f"made when a default of this code was different: {describe_changes(ran, now, keys)}.  Write the "
            "value it ran with into the case file to continue the run as it was made, or start over with --force")


def _build(cls: type, raw: Any, prefix: str, fname: str, skip: tuple = ()) -> Any:
    if not isinstance(raw, dict):
        raise CaseError("must be a table", file=fname, key=prefix.rstrip("."), value=raw)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.name not in skip}
    for name in raw:
        if name not in fields:
            hint = difflib.get_close_matches(name, list(fields), n=1, cutoff=0.6)
            what = "unknown table" if isinstance(raw[name], dict) else "unknown key"
            msg = what + (f"; did you mean '{prefix}{hint[0]}'?" if hint else
                          "; allowed keys here: " + ", ".join(sorted(fields)))
            raise CaseError(msg, file=fname, key=prefix + name, value=raw[name])
    values = {}
    for name, f in fields.items():
        dotted = prefix + name
        if name not in raw:
            if f.default is REQUIRED:
                spec = f.metadata["spec"]
                what = f"table [{dotted}]" if isinstance(spec, (Table, TableDict)) else "key"
                doc = f" ({spec.doc})" if spec.doc else ""
                raise CaseError(f"missing required {what}{doc}", file=fname, key=dotted, value=None)
            continue
        values[name] = _value(f.metadata["spec"], raw[name], dotted, fname)
    return cls(**values)


def _value(spec, value: Any, dotted: str, fname: str) -> Any:
    if isinstance(spec, Table):
        return _build(spec.cls, value, dotted + ".", fname)
    if isinstance(spec, TableList):
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise CaseError("must be an array of tables", file=fname, key=dotted, value=value)
        if not spec.min_len <= len(value) <= spec.max_len:
            raise CaseError(f"must have between {spec.min_len} and {spec.max_len} entries",
                            file=fname, key=dotted, value=f"{len(value)} entries")
        return tuple(_build(spec.cls, v, f"{dotted}[{i + 1}].", fname) for i, v in enumerate(value))
    if isinstance(spec, TableDict):
        if not isinstance(value, dict) or len(value) < spec.min_len:
            raise CaseError(f"must hold at least {spec.min_len} named table(s)", file=fname, key=dotted, value=value)
        return {name: _build(spec.cls, v, f"{dotted}.{name}.", fname) for name, v in value.items()}
    try:
        return spec.check(value)
    except ValueError as exc:
        raise CaseError(str(exc), file=fname, key=dotted, value=value) from None


def _err(msg: str, fname: str, key: str, value: Any) -> CaseError:
    return CaseError(msg, file=fname, key=key, value=value)


def _cross_checks(case: Case, f: str) -> None:
    fu, ch = case.furnace, case.chute
    throat_bottom = fu.throat_top_m - fu.throat_height_m
    if not throat_bottom < fu.stockline_setpoint_m < fu.throat_top_m:
        raise _err(f"must lie inside the vertical throat, in ({throat_bottom:g}, {fu.throat_top_m:g}) m",
                   f, "furnace.stockline_setpoint_m", fu.stockline_setpoint_m)
    if not fu.domain_bottom_m < fu.stockline_setpoint_m - 0.1:
        raise _err(f"must be at least 0.1 m below the stock-line set point ({fu.stockline_setpoint_m:g} m)",
                   f, "furnace.domain_bottom_m", fu.domain_bottom_m)
    if fu.shaft_angle_deg < 90.0:
        flare = (throat_bottom - fu.domain_bottom_m) / math.tan(math.radians(fu.shaft_angle_deg))
        if flare > 5.0 * fu.throat_radius_m:
            raise _err("with this shaft angle the wall at the domain bottom is over 6 throat radii wide; "
                       "raise the shaft angle or the domain bottom", f, "furnace.shaft_angle_deg", fu.shaft_angle_deg)

    for name, m in case.materials.items():
        p = f"materials.{name}."
        if m.bulk_density_kg_m3 >= m.particle_density_kg_m3:
            raise _err(f"must be below the particle density ({m.particle_density_kg_m3:g} kg/m3)",
                       f, p + "bulk_density_kg_m3", m.bulk_density_kg_m3)
        if len(m.mass_fractions) != len(m.sizes_mm):
            raise _err(f"must have one entry per size class ({len(m.sizes_mm)} in sizes_mm)",
                       f, p + "mass_fractions", list(m.mass_fractions))
        if abs(sum(m.mass_fractions) - 1.0) > 1e-6:
            raise _err(f"must sum to 1 (they sum to {sum(m.mass_fractions):.6g})", f, p + "mass_fractions",
                       list(m.mass_fractions))
        implied = 1.0 - m.bulk_density_kg_m3 / m.particle_density_kg_m3
        if m.porosity is not None and abs(m.porosity - implied) > 0.05:
            raise _err(f"disagrees with the densities, which imply {implied:.3f} (1 - bulk/particle); "
                       "give one within 0.05 of it or leave the key out", f, p + "porosity", m.porosity)

    nnotch = len(ch.notch_angles_deg)
    for i, d in enumerate(case.program.dumps):
        p = f"program.dumps[{i + 1}]."
        if d.material not in case.materials:
            raise _err(_unknown_material(d.material, case), f, p + "material", d.material)
        for j, ring in enumerate(d.rings):
            if ring.notch > nnotch:
                raise _err(f"must be a notch of chute.notch_angles_deg, 1..{nnotch}", f,
                           f"{p}rings[{j + 1}].notch", ring.notch)
            angle = ch.notch_angles_deg[ring.notch - 1]
            tilt = math.radians(angle)
            tip_r = ch.length_m * math.sin(tilt)
            tip_z = ch.pivot_height_m - ch.length_m * math.cos(tilt)
            chute = (f"chute.length_m = {ch.length_m:g} m at {angle:g} deg "
                     f"(chute.notch_angles_deg entry {ring.notch})")
            if tip_r >= fu.throat_radius_m:
                raise _err(f"puts the chute tip at r = {tip_r:.2f} m, outside the throat (R = {fu.throat_radius_m:g} m), "
                           f"with {chute}", f, f"{p}rings[{j + 1}].notch", ring.notch)
            if tip_z <= fu.stockline_setpoint_m:
                raise _err(f"puts the chute tip at z = {tip_z:.2f} m, not above the stock-line set point "
                           f"({fu.stockline_setpoint_m:g} m), with {chute} and chute.pivot_height_m = "
                           f"{ch.pivot_height_m:g} m", f, f"{p}rings[{j + 1}].notch", ring.notch)
    if case.program.dumps and ch.rpm == 0.0:
        hi = _spec(type(ch), "rpm").hi
        raise _err(f"must be in (0, {hi:g}] rpm when the program has dumps: a chute at rest charges one spot, "
                   "which the axisymmetric profile model cannot represent", f, "chute.rpm", ch.rpm)
    if not case.program.dumps and case.initial_burden == type(case.initial_burden)():
        raise _err("has no dumps and the case gives no [initial_burden]: there is nothing to model",
                   f, "program.dumps", [])

    de = case.descent
    if de.stockrod_radius_m > fu.throat_radius_m:
        raise _err(f"must be inside the throat, <= {fu.throat_radius_m:g} m", f, "descent.stockrod_radius_m",
                   de.stockrod_radius_m)
    given = [k for k in ("production_t_hm_per_day", "charges_per_day") if getattr(de, k) is not None]
    if case.program.dumps and len(given) != 1:
        raise _err("give exactly one of descent.production_t_hm_per_day and descent.charges_per_day",
                   f, "descent", ", ".join(given) or "neither")

    gas = case.gas
    comp = gas.n2_mole_fraction + gas.co_mole_fraction + gas.co2_mole_fraction + gas.h2_mole_fraction
    if abs(comp - 1.0) > 1e-6:
        raise _err(f"the mole fractions of N2, CO, CO2 and H2 must sum to 1 (they sum to {comp:.6g})", f,
                   "gas.n2_mole_fraction", gas.n2_mole_fraction)
    if gas.viscosity_pa_s is not None and gas.sutherland_mu0_pa_s is not None:
        raise _err("give either viscosity_pa_s or the Sutherland law, not both", f, "gas.viscosity_pa_s",
                   gas.viscosity_pa_s)
    if len(gas.inlet_profile_r_m) != len(gas.inlet_profile_weight):
        raise _err(f"must have as many entries as gas.inlet_profile_r_m ({len(gas.inlet_profile_r_m)})", f,
                   "gas.inlet_profile_weight", list(gas.inlet_profile_weight))
    if gas.inlet_profile_weight and max(gas.inlet_profile_weight) <= 0.0:
        raise _err("must hold at least one weight > 0", f, "gas.inlet_profile_weight", list(gas.inlet_profile_weight))

    dm = case.dem
    if dm.contact == "linear" and dm.normal_stiffness_n_m is None:
        raise _err("is required with dem.contact = 'linear' (the normal spring k_n of every pair), "
                   f"in {_spec(type(dm), 'normal_stiffness_n_m').range_text()}", f, "dem.normal_stiffness_n_m", None)
    if dm.contact != "linear" and dm.normal_stiffness_n_m is not None:
        raise _err("is used only with dem.contact = 'linear'; leave it out for Hertz-Mindlin", f,
                   "dem.normal_stiffness_n_m", dm.normal_stiffness_n_m)
    if dm.rolling == "area_torque":
        for name, m in case.materials.items():
            if not m.rolling_alpha_mean > 0.0:
                raise _err("must be > 0 with dem.rolling = 'area_torque' (seed 002's alpha_i is drawn per parcel "
                           f"from it), in (0, {_spec(type(m), 'rolling_alpha_mean').hi:g}]", f,
                           f"materials.{name}.rolling_alpha_mean", m.rolling_alpha_mean)
    out = case.output
    if out.division_width_m > fu.throat_radius_m + 1e-9:
        raise _err(f"must not exceed the throat radius ({fu.throat_radius_m:g} m): no division would fit",
                   f, "output.division_width_m", out.division_width_m)
    if out.division_count is not None and out.division_width_m * out.division_count > fu.throat_radius_m + 1e-9:
        raise _err(f"times output.division_width_m ({out.division_width_m:g} m) reaches "
                   f"{out.division_width_m * out.division_count:g} m, beyond the throat wall "
                   f"(R = {fu.throat_radius_m:g} m); at most {int(fu.throat_radius_m / out.division_width_m + 1e-9)}",
                   f, "output.division_count", out.division_count)

    mo = case.model
    for name, m in case.materials.items():
        if not m.heap_segregation > 0.0:
            continue
        if mo.charging == "dem":
            raise _err("is the profile path's size segregation; the DEM's particles segregate on their own "
                       "(set it 0 for model.charging = 'dem')", f, f"materials.{name}.heap_segregation",
                       m.heap_segregation)
        if len(set(m.sizes_mm)) < 2:
            raise _err(f"has no effect on one size class (sizes_mm = {list(m.sizes_mm)}): nothing to sort by size",
                       f, f"materials.{name}.heap_segregation", m.heap_segregation)
    if mo.flight_drag_law != "haider_levenspiel" and not mo.flight_drag:
        raise _err("has no effect without model.flight_drag = true", f, "model.flight_drag_law", mo.flight_drag_law)
    if mo.flight_gas_velocity_m_s is not None and not mo.flight_drag:
        raise _err("has no effect without model.flight_drag = true", f, "model.flight_gas_velocity_m_s",
                   mo.flight_gas_velocity_m_s)
    ib = case.initial_burden
    p = "initial_burden."
    if ib.surface_m is not None and ib.surface_r_m:
        raise _err("give either surface_m or surface_r_m/surface_z_m, not both", f, p + "surface_m", ib.surface_m)
    if len(ib.surface_r_m) != len(ib.surface_z_m):
        raise _err(f"must have as many entries as surface_r_m ({len(ib.surface_r_m)})", f, p + "surface_z_m",
                   list(ib.surface_z_m))
    if ib.surface_r_m and (ib.surface_r_m[0] != 0.0 or ib.surface_r_m[-1] < fu.throat_radius_m):
        raise _err(f"must run from 0 to the throat radius ({fu.throat_radius_m:g} m)", f, p + "surface_r_m",
                   [ib.surface_r_m[0], ib.surface_r_m[-1]])
    zs = [ib.surface_m] if ib.surface_m is not None else list(ib.surface_z_m)
    for z in zs:
        if not throat_bottom <= z <= fu.throat_top_m:
            raise _err(f"must lie in the vertical throat, [{throat_bottom:g}, {fu.throat_top_m:g}] m",
                       f, p + ("surface_m" if ib.surface_m is not None else "surface_z_m"), z)
    for j, layer in enumerate(ib.layers):
        if layer.material not in case.materials:
            raise _err(_unknown_material(layer.material, case), f, f"{p}layers[{j + 1}].material", layer.material)
    if ib.fill_material and ib.fill_material not in case.materials:
        raise _err(_unknown_material(ib.fill_material, case), f, p + "fill_material", ib.fill_material)
    if ib.from_run:
        for name in ("surface_m", "surface_r_m", "surface_z_m", "layers", "fill_material"):
            if getattr(ib, name) not in (None, (), ""):
                raise _err(f"from_run gives the whole bed: remove initial_burden.{name}, or from_run", f,
                           p + name, getattr(ib, name) if name != "layers" else f"{len(ib.layers)} layers")
    if ib.spin_up_cycles and not case.program.dumps:
        raise _err("needs a charging program ([[program.dumps]]) to charge: the case has no dumps", f,
                   p + "spin_up_cycles", ib.spin_up_cycles)


def _spec(cls: type, name: str):
    return next(fl.metadata["spec"] for fl in dataclasses.fields(cls) if fl.name == name)


def _unknown_material(name: str, case: Case) -> str:
    hint = difflib.get_close_matches(name, list(case.materials), n=1, cutoff=0.5)
    return "is not a material of [materials]" + (f"; did you mean '{hint[0]}'?" if hint else
                                                 " (defined: " + ", ".join(case.materials) + ")")
