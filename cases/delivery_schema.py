"""The ``delivery`` lab scene (seed 003's sampling plane under the rotating chute): schema.

A delivery case is a lab case (``cases/lab_schema.py``: ``[scene] kind = "delivery"``) whose
tables describe the hopper stream, the rotating tilting U-chute, the charging table and the
horizontal sampling plane where every parcel is recorded and removed
(``charging/dem/delivery.py`` runs it; ``docs/cases.md`` "seed 003 delivery scenes").

    [scene]     kind = "delivery", name, seed, description
    [material]  name, density_kg_m3, youngs_modulus_pa, poisson_ratio, diameters_m,
                mass_fractions, coarse_graining_factor            see DeliveryMaterial
    [wall]      name, youngs_modulus_pa, poisson_ratio (chute and throat wall)
    [contact]   PairModel keywords (particle–particle and particle–wall alike, seed 003 Table 1)
    [chute]     length_m, width_m, side_height_m, pivot_z_m, liner, ribs, rpm, tilt rate
    [charge]    mass_t, rate_t_s, angles_deg (decreasing), weight_percent, the spout
    [delivery]  plane_z_m, throat_radius_m, rings, ring_outer_m, sectors, check_every_s, drain_s,
                checkpoint_every_min
    [run]       dt_s (0: the engine's recommended Δt), skin_m, overlap_guard, max_impact_speed_m_s
    [output]    dir

Every key has a unit in its name, a range and (where optional) a default; the loader refuses
unknown keys and values out of range naming the file, the key, the value and the rule, and
``delivery_checks`` refuses combinations that cannot make a scene (exit status 2 from ``bfsim``).
Imported by cases.lab_schema (import that module, not this one, first).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .lab_schema import Contact, Output, Run, Scene
from .schema import MAX_RIBS
from .spec import CaseError, Num, NumList, Str, Table, key

LINERS = ("straight", "rockbox", "hybrid")
# parcels a delivery scene may draw (refused at load outside: seed 003's full scale is 7.5
# million particles, the shipped 1x coke scenes draw 208,848, the 3x ones 7,735; a 1 kg charge
# of 3x coke parcels, 0.48 of one, inserted nothing and mapped "0 of 0 kg")
MAX_DELIVERY_PARCELS = 10_000_000
MIN_DELIVERY_PARCELS = 100


def _err(msg: str, fname: str, key_: str, value) -> CaseError:
    return CaseError(msg, file=fname, key=key_, value=value)


@dataclass(frozen=True, kw_only=True)
class DeliveryMaterial:
    """The burden: full-size class diameters and mass fractions, parcels of ℓ× the diameter."""

    name: str = key(Str(doc="material name"), "burden")
    density_kg_m3: float = key(Num(100.0, 20_000.0, unit="kg/m3", doc="particle density (kept by the parcels)"))
    youngs_modulus_pa: float = key(Num(1e5, 1e12, unit="Pa", doc="Young's modulus E used (a softened one)"))
    poisson_ratio: float = key(Num(0.0, 0.5, hi_open=True, unit="-", doc="Poisson ratio ν"))
    diameters_m: tuple = key(NumList(Num(1e-4, 1.0, lo_open=True, unit="m"), max_len=20,
                                     doc="full-size class diameters"))
    mass_fractions: tuple = key(NumList(Num(0.0, 1.0, unit="-"), max_len=20,
                                        doc="mass fraction of each class (sum 1)"))
    coarse_graining_factor: float = key(Num(1.0, 50.0, unit="-",
                                            doc="ℓ: parcels of ℓ× the diameter, same density (costs.coarse_grain)"),
                                        1.0)


@dataclass(frozen=True, kw_only=True)
class WallMaterial:
    name: str = key(Str(doc="wall material name (chute liner, ribs, throat wall)"), "steel")
    youngs_modulus_pa: float = key(Num(1e5, 1e13, unit="Pa", doc="Young's modulus of the walls"), 2.0e11)
    poisson_ratio: float = key(Num(0.0, 0.5, hi_open=True, unit="-", doc="Poisson ratio of the walls"), 0.3)


@dataclass(frozen=True, kw_only=True)
class DeliveryChute:
    """charging.dem.chute.UChute and its motion (angles from the vertical)."""

    length_m: float = key(Num(0.1, 20.0, unit="m", doc="pivot to tip along the chute"))
    width_m: float = key(Num(0.05, 5.0, unit="m", doc="trough width"))
    side_height_m: float = key(Num(0.01, 2.0, unit="m", doc="side wall height"))
    pivot_z_m: float = key(Num(-100.0, 100.0, unit="m", doc="height of the pivot on the furnace axis"))
    liner: str = key(Str(choices=LINERS, doc="'straight' (steel), 'rockbox' (ribs all along), 'hybrid'"))
    rib_height_m: float = key(Num(0.0, 2.0, lo_open=True, unit="m", doc="rock-box rib height"), 0.05)
    rib_spacing_m: float = key(Num(0.0, 5.0, lo_open=True, unit="m", doc="rock-box rib spacing along the chute"),
                               0.25)
    rib_fraction: float = key(Num(0.0, 1.0, lo_open=True, unit="-",
                                  doc="hybrid: share of the length from the upper end with ribs"), 2.0 / 3.0)
    s_top_m: float = key(Num(-10.0, 10.0, unit="m", doc="upper end of the trough along the chute (< 0: above "
                                                          "the pivot)"), 0.0)
    rpm: float = key(Num(-30.0, 30.0, unit="rpm", doc="rotation speed (seed 003: 8)"), 8.0)
    tilt_rate_deg_s: float = key(Num(0.0, 90.0, lo_open=True, unit="deg/s",
                                     doc="rate of a tilt change (seed 003: 1.5)"), 1.5)
    azimuth0_deg: float = key(Num(-360.0, 360.0, unit="deg", doc="azimuth of the chute at t = 0"), 0.0)
    max_wall_step_m: float = key(Num(0.0, 1.0, unit="m",
                                     doc="largest chute motion per run chunk, at most 0.5 × run.overlap_guard "
                                         "× the smallest parcel radius; 0: 0.04 × the largest radius, capped "
                                         "there (delivery.wall_step_m)"), 0.0)


@dataclass(frozen=True, kw_only=True)
class Charge:
    """The charging table (seed 003 Tables 3–5) and the spout stream."""

    mass_t: float = key(Num(0.0, 1000.0, lo_open=True, unit="t", doc="mass of the charge"))
    rate_t_s: float = key(Num(0.0, 100.0, lo_open=True, unit="t/s", doc="constant hopper discharge rate"))
    angles_deg: tuple = key(NumList(Num(0.0, 89.0, unit="deg"), max_len=50,
                                    doc="chute angles from the vertical, from higher to lower"))
    weight_percent: tuple = key(NumList(Num(0.0, 100.0, unit="%"), max_len=50,
                                        doc="% of the charge's weight at each angle (sum 100; 0: passed through)"))
    spout_radius_m: float = key(Num(0.0, 5.0, lo_open=True, unit="m", doc="radius of the spout stream (on the axis)"))
    spout_gap_m: float = key(Num(0.0, 20.0, lo_open=True, unit="m", doc="spout exit above the pivot"))
    spout_height_m: float = key(Num(0.0, 5.0, lo_open=True, unit="m", doc="height of the insertion cylinder"), 0.3)
    spout_speed_m_s: float = key(Num(0.0, 50.0, unit="m/s", doc="downward speed at the spout exit"), 3.0)
    insert_every_s: float = key(Num(0.0, 1.0, lo_open=True, unit="s", doc="interval of the insertion calls"), 0.02)


@dataclass(frozen=True, kw_only=True)
class DeliveryPlane:
    """The horizontal sampling plane (seed 003 Fig. 8) and the delivery-map bins."""

    plane_z_m: float = key(Num(-100.0, 100.0, unit="m", doc="height of the sampling plane"))
    throat_radius_m: float = key(Num(0.1, 20.0, unit="m", doc="throat wall radius (seed 003: 8.2 m diameter)"))
    rings: int = key(Num(1, 200, integer=True, doc="radial rings of the map (equal width to ring_outer_m)"), 10)
    ring_outer_m: float = key(Num(0.0, 20.0, unit="m", doc="outer edge of the last ring; 0: throat_radius_m"), 0.0)
    sectors: int = key(Num(2, 720, integer=True, doc="sectors of the map"), 36)
    check_every_s: float = key(Num(0.0, 1.0, lo_open=True, unit="s", doc="interval of the plane checks"), 0.02)
    drain_s: float = key(Num(0.0, 600.0, unit="s",
                             doc="longest run after the stream ends (until nothing is left above the plane)"), 30.0)
    checkpoint_every_min: float = key(Num(0.0, 1440.0, unit="min",
                                          doc="wall time between restart checkpoints (bfsim run --resume); 0: none"), 10.0)


@dataclass(frozen=True, kw_only=True)
class DeliveryCase:
    scene: Scene = key(Table(Scene))
    material: DeliveryMaterial = key(Table(DeliveryMaterial))
    wall: WallMaterial = key(Table(WallMaterial), WallMaterial())
    contact: Contact = key(Table(Contact), Contact())
    chute: DeliveryChute = key(Table(DeliveryChute))
    charge: Charge = key(Table(Charge))
    delivery: DeliveryPlane = key(Table(DeliveryPlane))
    run: Run = key(Table(Run), Run())
    output: Output = key(Table(Output), Output())
    path: str = ""
    text: str = ""


def chute_top_z_m(ch: DeliveryChute, tilt_deg: float) -> float:
    """Highest point of the chute above the pivot at a tilt: the upper end (s_top) of the side
    walls, −s_top·cos α + H·sin α (≤ the pivot's own height when s_top ≥ 0 and α = 0)."""
    a = math.radians(tilt_deg)
    return max(-ch.s_top_m * math.cos(a) + ch.side_height_m * math.sin(a),
               -ch.s_top_m * math.cos(a), ch.side_height_m * math.sin(a), 0.0)


def delivery_checks(case: DeliveryCase, f: str) -> None:
    """Combinations the ranges cannot express (each a CaseError naming the key)."""
    m, ch, cg, dl = case.material, case.chute, case.charge, case.delivery
    if len(m.mass_fractions) != len(m.diameters_m):
        raise _err(f"needs one entry per class of material.diameters_m ({len(m.diameters_m)})", f,
                   "material.mass_fractions", list(m.mass_fractions))
    if abs(sum(m.mass_fractions) - 1.0) > 1e-6:
        raise _err(f"must sum to 1 (they sum to {sum(m.mass_fractions):.6g})", f, "material.mass_fractions",
                   list(m.mass_fractions))
    if len(cg.weight_percent) != len(cg.angles_deg):
        raise _err(f"needs one entry per angle of charge.angles_deg ({len(cg.angles_deg)})", f,
                   "charge.weight_percent", list(cg.weight_percent))
    if abs(sum(cg.weight_percent) - 100.0) > 1e-6:
        raise _err(f"must sum to 100 (they sum to {sum(cg.weight_percent):.6g})", f, "charge.weight_percent",
                   list(cg.weight_percent))
    if any(b >= a for a, b in zip(cg.angles_deg, cg.angles_deg[1:])):
        raise _err("must decrease strictly (seed 003: charging goes from higher to lower angles, wall to centre)",
                   f, "charge.angles_deg", list(cg.angles_deg))
    if ch.liner != "straight" and ch.rib_height_m > ch.side_height_m:
        raise _err(f"must not exceed chute.side_height_m ({ch.side_height_m:g} m)", f, "chute.rib_height_m",
                   ch.rib_height_m)
    if not ch.s_top_m < ch.length_m:
        raise _err(f"must be below the tip (chute.length_m = {ch.length_m:g} m)", f, "chute.s_top_m", ch.s_top_m)
    d_max = max(m.diameters_m) * m.coarse_graining_factor
    n = sum(1e3 * cg.mass_t * fr / (m.density_kg_m3 * math.pi / 6.0 * (d * m.coarse_graining_factor) ** 3)
            for d, fr in zip(m.diameters_m, m.mass_fractions))
    if n > MAX_DELIVERY_PARCELS:
        raise _err(f"makes the {cg.mass_t:g} t charge about {n:.3g} parcels, more than {MAX_DELIVERY_PARCELS:,}: "
                   "raise it (parcels ~ 1/l^3) or charge less", f, "material.coarse_graining_factor",
                   m.coarse_graining_factor)
    if n < MIN_DELIVERY_PARCELS:
        raise _err(f"is about {n:.3g} parcels of the material's classes (coarse-graining "
                   f"{m.coarse_graining_factor:g}), fewer than the {MIN_DELIVERY_PARCELS} a delivery map needs: "
                   "charge more or lower material.coarse_graining_factor", f, "charge.mass_t", cg.mass_t)
    if not cg.spout_radius_m > 0.5 * d_max:
        raise _err(f"must exceed the largest parcel's radius ({0.5 * d_max:.4g} m)", f, "charge.spout_radius_m",
                   cg.spout_radius_m)
    if not cg.spout_height_m >= d_max:
        raise _err(f"must hold the largest parcel (its diameter {d_max:.4g} m)", f, "charge.spout_height_m",
                   cg.spout_height_m)
    if not cg.spout_radius_m + 0.5 * d_max <= 0.5 * ch.width_m:
        raise _err(f"puts the stream wider than the trough (chute.width_m/2 = {0.5 * ch.width_m:g} m, less a "
                   f"parcel radius)", f, "charge.spout_radius_m", cg.spout_radius_m)
    if ch.liner != "straight":
        if ch.rib_spacing_m < d_max:
            raise _err(f"must be at least the largest parcel's diameter ({d_max:.4g} m): a rock box narrower than a "
                       "parcel holds none, and each rib is one more wall", f, "chute.rib_spacing_m", ch.rib_spacing_m)
        ribbed = ch.length_m if ch.liner == "rockbox" else ch.rib_fraction * ch.length_m
        if ribbed / ch.rib_spacing_m > MAX_RIBS:
            raise _err(f"puts about {ribbed / ch.rib_spacing_m:.3g} ribs on the chute, more than {MAX_RIBS}: each is "
                       "a wall every parcel is checked against", f, "chute.rib_spacing_m", ch.rib_spacing_m)
    r_min = 0.5 * min(m.diameters_m) * m.coarse_graining_factor   # charging.dem.chute.wall_step_bound_m
    bound = 0.5 * case.run.overlap_guard * r_min
    if ch.max_wall_step_m > bound:
        raise _err(f"lets the chute's plates jump more than half the overlap the guard allows the smallest "
                   f"parcel between run chunks (0.5 × run.overlap_guard {case.run.overlap_guard:g} × its radius "
                   f"{r_min:.4g} m = {bound:.3g} m): lower it, or set 0 for the default", f,
                   "chute.max_wall_step_m", ch.max_wall_step_m)
    used = [a for a, w in zip(cg.angles_deg, cg.weight_percent) if w > 0.0] or list(cg.angles_deg)
    span = [a for a in cg.angles_deg if min(used) <= a <= max(used)]
    top = max(chute_top_z_m(ch, a) for a in span)
    if not cg.spout_gap_m > top + 0.5 * d_max:
        raise _err(f"puts the spout into the chute's path (the chute reaches {top:.3g} m above the pivot)", f,
                   "charge.spout_gap_m", cg.spout_gap_m)
    low_tip = ch.pivot_z_m - ch.length_m * math.cos(math.radians(min(span)))
    if not dl.plane_z_m < low_tip - d_max:
        raise _err(f"must lie below the lowest chute tip (z = {low_tip:.3g} m at {min(span):g} deg) by a parcel "
                   f"diameter ({d_max:.3g} m)", f, "delivery.plane_z_m", dl.plane_z_m)
    reach = ch.length_m * math.sin(math.radians(max(span))) + ch.width_m
    if not reach < dl.throat_radius_m:
        raise _err(f"must be wider than the chute's reach ({reach:.3g} m at {max(span):g} deg)", f,
                   "delivery.throat_radius_m", dl.throat_radius_m)
    if dl.ring_outer_m > dl.throat_radius_m + 1e-12:
        raise _err(f"must not exceed delivery.throat_radius_m ({dl.throat_radius_m:g} m)", f,
                   "delivery.ring_outer_m", dl.ring_outer_m)
