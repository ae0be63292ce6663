"""The ends of every numeric key's range, from the schema's specs.

`numeric_keys(Case)` walks the schema (`cases.schema`) and yields each numeric key (a number
or a list of numbers) with its spec; keys of repeated tables are named at one instance of the
table (``materials.coke``, ``program.dumps[1]``, ``program.dumps[1].rings[1]``).
`trial_values(spec)` gives, for each finite end of the range, the end itself (or the nearest
allowed value of an open end) and the nearest value just outside.  `COSTLY_END` names, for
the keys whose cost grows out of reach toward one end, that end: there a case is loaded and
built, not run.  `place(raw, key, value)` puts a value into a raw case so that the case
stays consistent where it can (a list keeps its length, fractions still sum to 1, a
material keeps its porosity and its layers their volume; the partner edits are named in
`PARTNERS`), so that an end is run rather than refused by a cross-check.  The extremes atlas
(`docs/make_extremes_atlas.py`) and the tests of the ends (`tests/test_key_ends.py`) both read
them, so what the atlas reports is what is tested.
"""

from __future__ import annotations

import dataclasses
import math
import re
from typing import Iterator

from .spec import Num, NumList, Table, TableDict, TableList, spec_fields

# where a key of a repeated table is tried (None: the table's keys are not tried one by one;
# initial_burden.layers is a list of whole layers, checked as a stack by the loader)
INSTANCE = {"materials": "materials.coke", "program.dumps": "program.dumps[1]",
            "program.dumps[1].rings": "program.dumps[1].rings[1]", "initial_burden.layers": None}

# the materials' keys read only by the DEM (with every dem.* key: the DEM path's keys)
DEM_MATERIAL_KEYS = {"youngs_modulus_pa", "poisson_ratio", "restitution", "rolling_friction", "coarse_grain",
                     "rolling_alpha_mean", "rolling_alpha_spread", "size_drift"}


def is_dem_key(key: str) -> bool:
    """True for a key only the DEM path reads."""
    return key.startswith("dem.") or (key.startswith("materials.") and key.split(".")[-1] in DEM_MATERIAL_KEYS)


# the end of the range toward which a key's cost grows out of reach (measured on demo.toml,
# 2026-12-24: one cycle with the gas takes under 8 s at every other end, grid.nr = 2000,
# grid.nz = 5000, model.radial_nodes = 5001 and output.vtk_revolve_segments = 720 included)
COSTLY_END = {
    "case.cycles": "high",                 # cycles x the cost of one
    "dem.coarse_grain": "low",             # parcels ~ 1/l^3, steps ~ 1/l^1.5
    "materials.coke.coarse_grain": "low",
    "dem.time_step_fraction": "low",       # steps ~ 1/fraction
    "dem.settle_time_s": "high",
    "dem.initial_bed_depth_m": "high",     # the support's parcels
    "initial_burden.spin_up_cycles": "high",   # cycles x the cost of one, as case.cycles
}


def numeric_keys(cls, prefix: str = "") -> Iterator[tuple[str, Num | NumList]]:
    """(dotted key, spec) of every numeric key of schema class `cls`."""
    for f, spec in spec_fields(cls):
        name = prefix + f.name
        if isinstance(spec, (Table, TableDict, TableList)):
            where = INSTANCE.get(name, name)
            if where is None:
                continue
            yield from numeric_keys(spec.cls, where + ".")
        elif isinstance(spec, (Num, NumList)):
            yield name, spec


def trial_values(spec: Num | NumList) -> list[tuple[str, str, float | int | list]]:
    """(label, kind, value) for each finite end of the range: kind "end" for the end (or, for
    an open end, a value 1e-6 of the span inside it; integers: the nearest whole number
    inside) and "outside" for the nearest value beyond it.  A list key gets one-item lists
    (`place` puts the item into the case's list)."""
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
        out.append((f"{label} end {inside:g}", "end", inside))
        out.append((f"just outside {outside:g}", "outside", outside))
    if isinstance(spec, NumList):
        return [(lab, kind, [v]) for lab, kind, v in out]
    return out


def is_costly(key: str, label: str) -> bool:
    """True at the end of `key`'s range toward which its cost grows out of reach (`COSTLY_END`)."""
    end = COSTLY_END.get(key)
    return end is not None and label.startswith(end + " end")


MOLE_FRACTIONS = ("gas.n2_mole_fraction", "gas.co_mole_fraction", "gas.co2_mole_fraction",
                  "gas.h2_mole_fraction")
# the keys that are heights above the zero level (z), not lengths
HEIGHTS = ("furnace.throat_top_m", "furnace.stockline_setpoint_m", "furnace.domain_bottom_m",
           "chute.pivot_height_m", "initial_burden.surface_m", "initial_burden.surface_z_m")
# keys that change the mean descent speed: the rod then reads the mean (uniform descent),
# or a fixed rod reading would ask the burden to rise somewhere
MEAN_ROD = ("furnace.throat_radius_m", "descent.production_t_hm_per_day", "descent.ore_t_per_t_hm",
            "descent.charges_per_day", "program.dumps[1].mass_t")
# what `place` changes besides the key itself, so that the case stays consistent
PARTNERS = {
    "materials.coke.mass_fractions": "the other classes scaled to keep the sum 1",
    "materials.coke.particle_density_kg_m3": "bulk density at the case's porosity, coke dumps' mass scaled "
                                             "to keep their volume",
    "materials.coke.bulk_density_kg_m3": "particle density at the case's porosity where its range allows, coke "
                                         "dumps' mass scaled to keep their volume",
    "materials.coke.porosity": "bulk density from it, coke dumps' mass scaled to keep their volume",
    "furnace.throat_radius_m": "rod reading at the mean speed",
    "furnace.throat_top_m": "every height of the case moved with it (the zero level is arbitrary)",
    "descent.production_t_hm_per_day": "rod reading at the mean speed",
    "descent.ore_t_per_t_hm": "rod reading at the mean speed",
    "descent.charges_per_day": "instead of the production rate, rod reading at the mean speed",
    "program.dumps[1].mass_t": "rod reading at the mean speed",
    "output.division_count": "division width cut to fit the throat",
    "gas.inlet_profile_r_m": "a two-point profile from the axis to the wall",
    "gas.inlet_profile_weight": "a two-point profile from the axis to the wall",
    "initial_burden.surface_r_m": "a two-point flat stock line at the set point",
    "initial_burden.surface_z_m": "a two-point flat stock line at the set point",
    **{k: "N2 (or CO) takes up the balance to a sum of 1" for k in MOLE_FRACTIONS},
    "model.flight_gas_velocity_m_s": "model.flight_drag = true (the key's only reader)",
}


_TOKEN = re.compile(r"([A-Za-z0-9_-]+)((?:\[(?:\d+|\*)\])*)")


def parse_path(key: str) -> list:
    """'program.dumps[2].rings[*].notch' -> ['program', 'dumps', 1, 'rings', '*', 'notch']."""
    out = []
    for part in key.split("."):
        m = _TOKEN.fullmatch(part)
        if not m:
            raise ValueError(f"not a dotted case key: {key!r}")
        out.append(m.group(1))
        for idx in re.findall(r"\[(\d+|\*)\]", m.group(2)):
            out.append("*" if idx == "*" else int(idx) - 1)
    return out


def _default(key: str, schema=None):
    """The default of `key` in `schema` (a case class; the cycle's `Case` if None), or None."""
    from .schema import Case
    cls = schema or Case
    for p in parse_path(key):
        if isinstance(p, int):
            continue
        found = [(f, s) for f, s in spec_fields(cls) if f.name == p]
        if not found:
            return None
        f, spec = found[0]
        if isinstance(spec, (Table, TableDict, TableList)):
            cls = spec.cls
        else:
            return None if f.default is dataclasses.MISSING else f.default
    return None


def _get(raw: dict, key: str, schema=None):
    """The value of `key` in raw case `raw`, or its default in `schema` (`_default`)."""
    node = raw
    for p in parse_path(key):
        try:
            node = node[p]
        except (KeyError, IndexError, TypeError):
            return _default(key, schema)
    return node


def _set(raw: dict, key: str, value) -> None:
    path = parse_path(key)
    node = raw
    for p in path[:-1]:
        if isinstance(p, str):
            node = node.setdefault(p, {})
        else:
            node = node[p]
    node[path[-1]] = value


TWO_POINT = {"gas.inlet_profile_r_m": "gas", "gas.inlet_profile_weight": "gas",
             "initial_burden.surface_r_m": "surface", "initial_burden.surface_z_m": "surface"}


def _two_point(raw: dict, which: str) -> None:
    """A two-point inlet profile (uniform) or initial stock line (flat at the set point) from
    the axis to the wall, where the case gives none."""
    radius = _get(raw, "furnace.throat_radius_m")
    if which == "gas":
        pair = {"gas.inlet_profile_r_m": [0.0, radius], "gas.inlet_profile_weight": [1.0, 1.0]}
    else:
        z = _get(raw, "furnace.stockline_setpoint_m")
        pair = {"initial_burden.surface_r_m": [0.0, radius], "initial_burden.surface_z_m": [z, z]}
    for k, default in pair.items():
        _set(raw, k, list(_get(raw, k) or default))


def _put(raw: dict, key: str, value, low: bool, schema=None) -> int | None:
    """Set `key`; a list key's entry holding its smallest (`low`) or largest value; its index."""
    old = _get(raw, key, schema)
    if not isinstance(old, (list, tuple)):
        _set(raw, key, value)
        return None
    items = list(old)
    i = items.index(min(items) if low else max(items))
    items[i] = value
    _set(raw, key, items)
    return i


def _fractions_sum_to_one(raw: dict, key: str, i: int) -> None:
    """Scale the entries other than `i` of a fraction list so that the list sums to 1."""
    items = list(_get(raw, key))
    rest, want = sum(items) - items[i], 1.0 - items[i]
    n = len(items) - 1
    _set(raw, key, [x if j == i else (x * want / rest if rest > 0 else want / n) for j, x in enumerate(items)])


def _mole_fractions_sum_to_one(raw: dict, key: str) -> None:
    """N2 (CO when the key is N2) takes up the balance; if the others exceed it, they are
    scaled down to it and the taker is 0."""
    taker = MOLE_FRACTIONS[0] if key != MOLE_FRACTIONS[0] else MOLE_FRACTIONS[1]
    free = 1.0 - _get(raw, key)
    others = [k for k in MOLE_FRACTIONS if k not in (key, taker)]
    held = sum(_get(raw, k) for k in others)
    if held > free:
        for k in others:
            _set(raw, k, _get(raw, k) * free / held)
        held = free
    _set(raw, taker, free - held)


def _densities(raw: dict, material: str, which: str, value: float) -> None:
    """One of a material's particle density, bulk density and porosity set to `value`, the
    others so that its porosity is kept (where the ranges allow), its dumps' mass so that
    their volume is kept."""
    mat = f"materials.{material}"
    rho_p, rho_b = _get(raw, mat + ".particle_density_kg_m3"), _get(raw, mat + ".bulk_density_kg_m3")
    eps = _get(raw, mat + ".porosity")
    eps = 1.0 - rho_b / rho_p if eps is None else eps
    if which == "particle_density_kg_m3":
        rho_p, new_b = value, value * (1.0 - eps)
    elif which == "bulk_density_kg_m3":     # the particle density in its range, the implied
        rho_p = min(max(value / (1.0 - eps), 100.0, value / 0.95), 10_000.0, value / 0.05)
        new_b = value                       # porosity in [0.05, 0.95]
        raw["materials"][material].pop("porosity", None)
    else:
        new_b = rho_p * (1.0 - value)
        _set(raw, mat + ".porosity", value)
    _set(raw, mat + ".particle_density_kg_m3", rho_p)
    _set(raw, mat + ".bulk_density_kg_m3", new_b)
    for d in raw.get("program", {}).get("dumps", []):
        if d.get("material") == material:
            d["mass_t"] = d["mass_t"] * new_b / rho_b


def _move_heights(raw: dict, shift: float) -> None:
    """Every height of the case (HEIGHTS) moved by `shift`: the same furnace, another zero."""
    for k in HEIGHTS:
        z = _get(raw, k)
        if z:     # neither None nor an empty list
            _set(raw, k, [x + shift for x in z] if isinstance(z, (list, tuple)) else z + shift)


def place(raw: dict, key: str, value, label: str = "", partners: bool = True, schema=None) -> None:
    """Set `key` of raw case `raw` (in place) to `value` with the partner edits of `PARTNERS`
    (without them if not `partners`: a value outside the range is then refused by the range).
    `schema`: the case class of `raw` (the cycle's `Case` if None); the partner edits are the
    cycle case's, so another schema (a lab or delivery scene) takes `partners=False`.
    A scalar `value` of a list key goes to the entry holding the list's smallest value
    (`label` "low ...") or largest (otherwise), so the list keeps its length and order."""
    if isinstance(value, list) and len(value) == 1:
        value = value[0]
    low = label.startswith("low")
    if key in TWO_POINT:
        _two_point(raw, TWO_POINT[key])
    dens = re.fullmatch(r"materials\.(\w+)\.(particle_density_kg_m3|bulk_density_kg_m3|porosity)", key)
    if schema is not None and partners:
        raise ValueError("the partner edits are the cycle case's: use partners=False with another schema")
    if not partners:
        _put(raw, key, value, low, schema)
    elif dens:
        _densities(raw, dens.group(1), dens.group(2), value)
    elif key == "furnace.throat_top_m":
        _move_heights(raw, value - _get(raw, key))
    else:
        i = _put(raw, key, value, low)
        if key.endswith("mass_fractions"):
            _fractions_sum_to_one(raw, key, i)
        elif key in MOLE_FRACTIONS:
            _mole_fractions_sum_to_one(raw, key)
        elif key == "descent.charges_per_day":
            raw["descent"].pop("production_t_hm_per_day", None)
        elif key == "output.division_count":
            width, radius = _get(raw, "output.division_width_m"), _get(raw, "furnace.throat_radius_m")
            if width is not None and width * value > radius:
                _set(raw, "output.division_width_m", radius / value)
        if key in MEAN_ROD:
            raw["descent"].pop("rod_speed_mm_s", None)
        if key == "model.flight_gas_velocity_m_s":
            _set(raw, "model.flight_drag", True)
