"""Figures recorded per dump and per cycle: surfaces, Lo/Lc(r), O/C(r), mass balance.

Lo/Lc(r) of a cycle is the ratio of the vertical thickness of that cycle's ore
to that of its coke at radius r, measured when the cycle's last dump is in
(seed 000 Fig. 23).  A mixed layer counts toward both by its solid-volume
shares.  O/C(r) is the ratio of ore to coke mass per unit area at r.  Where
the cycle has less than 1 mm of coke at r both are reported as null; on the DEM
path, also where it has less than `dem.lo_lc_min_coke_parcels` coke parcel
diameters (`lo_lc_min_coke_m`).
"""

from __future__ import annotations

import numpy as np

from charging.burden import Burden

from .grid import surface_polyline

MIN_COKE_M = 1e-3


def coke_parcel_diameter_m(case) -> float | None:
    """The DEM's coke parcel diameter: over the case's coke materials, the smallest of their
    mass-weighted mean parcel diameters, coarse_grain · Σ x_i d_i (charging.dem_setup's
    parcels); None without a coke material."""
    out = []
    for m in case.materials.values():
        if m.kind == "coke":
            x, d = np.asarray(m.mass_fractions, float), np.asarray(m.sizes_mm, float) * 1e-3
            out.append((m.coarse_grain or case.dem.coarse_grain) * float(np.sum(x * d) / x.sum()))
    return min(out) if out else None


def stations(burden: Burden, n: int) -> np.ndarray:
    return np.linspace(0.0, burden.throat.radius_m, n)


def surface_at(burden: Burden, z: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Heights of a surface (given at the nodes) at physical radii; beyond its wall point, the wall."""
    r_nodes = burden.radii(z)
    inside = np.interp(radii, r_nodes, z)
    if np.all(radii <= r_nodes[-1]):
        return inside
    rp, zp = surface_polyline(burden.throat, burden.xi, z, burden.throat.max_radius_m)
    return np.where(radii <= r_nodes[-1], inside, np.interp(radii, rp, zp))


def cycle_thickness(burden: Burden, cycle: int, radii: np.ndarray) -> dict[str, np.ndarray]:
    """Vertical ore and coke thickness (m) and mass per area (kg/m²) of one cycle's layers, and
    the ore's and the coke's Σ mass·d̄ per area (kg/m, `ore_dm_kg_m`, `coke_dm_kg_m`): d̄ their
    mass-weighted mean diameter, plus a segregated layer's δd̄ (charging/heap_segregation.py)."""
    out = {k: np.zeros_like(radii) for k in ("ore_m", "coke_m", "ore_kg_m2", "coke_kg_m2", "ore_dm_kg_m",
                                             "coke_dm_kg_m")}
    mine = [k for k, info in enumerate(burden.info) if info.cycle == cycle]
    if not mine:
        return out
    below = surface_at(burden, burden.bottom_of(mine[0]), radii)
    for k in range(mine[0], mine[-1] + 1):
        info = burden.info[k]
        top = surface_at(burden, burden.tops[k], radii)
        if info.cycle == cycle:
            h = np.maximum(top - below, 0.0)
            m = burden.materials[info.material]
            f_ore = m.ore_solid_fraction
            out["ore_m"] += h * f_ore
            out["coke_m"] += h * (1.0 - f_ore)
            out["ore_kg_m2"] += h * m.bulk_density_kg_m3 * m.ore_mass_fraction
            shift = 0.0 if info.size_shift is None else np.interp(radii, burden.radii(burden.tops[k]),
                                                                   info.size_shift[1])   # a mixed layer has none
            out["ore_dm_kg_m"] += h * m.bulk_density_kg_m3 * m.ore_mass_fraction * (m.ore_mean_diameter_m + shift)
            out["coke_kg_m2"] += h * m.bulk_density_kg_m3 * (1.0 - m.ore_mass_fraction)
            out["coke_dm_kg_m"] += h * m.bulk_density_kg_m3 * (1.0 - m.ore_mass_fraction) * (m.coke_mean_diameter_m
                                                                                             + shift)
        below = top
    return out


def lo_lc_min_coke_m(case) -> float:
    """The thinnest coke a station's Lo/Lc and O/C are reported at: MIN_COKE_M on the fast path;
    on the DEM path also `dem.lo_lc_min_coke_parcels` coke parcel diameters.  A DEM layer's
    thickness is the difference of two surfaces read off parcels (charging.dem_surface), and a
    coke layer under half a parcel thick is a scatter of parcels in the hollows of the bed
    below: on demo-dem-quick two draws of the same station's Lo/Lc differ there by a median of
    1.2–5.6, against 0.2–0.4 over thicker coke (docs/physics.md, "Lo/Lc where the coke is a
    parcel thick")."""
    d = coke_parcel_diameter_m(case) if case.model.charging == "dem" else None
    return MIN_COKE_M if d is None else coke_floor_m(case.dem.lo_lc_min_coke_parcels, d)


def coke_floor_m(parcels: float, coke_parcel_diameter_m: float) -> float:
    """The floor of `parcels` coke parcel diameters, and at least MIN_COKE_M."""
    return max(MIN_COKE_M, parcels * coke_parcel_diameter_m)


def nan_for_none(values) -> np.ndarray:
    """A record's list with None (no value: under the coke floor, say) as NaN, for plots and HDF5."""
    return np.array([np.nan if v is None else v for v in values], float)


def ratio_or_none(num: np.ndarray, den: np.ndarray, den_min: float, keep=None) -> list:
    """num/den where den >= den_min (and `keep`, a mask, where given), else None."""
    keep = np.ones(len(den), bool) if keep is None else keep
    return [float(a / b) if b >= den_min and k else None for a, b, k in zip(num, den, keep)]


def lo_lc_at_floor(cycle_record: dict, min_coke_m: float) -> list:
    """A recorded cycle's Lo/Lc taken again from its thicknesses at another floor: what
    `cycle_record` gives at `min_coke_m` (a run recorded at an earlier floor, compared with one
    of today's: coupling/scatter.py)."""
    return ratio_or_none(np.asarray(cycle_record["ore_thickness_m"], float),
                         np.asarray(cycle_record["coke_thickness_m"], float), min_coke_m)


def cycle_record(burden: Burden, cycle: int, radii: np.ndarray, min_coke_m: float = MIN_COKE_M) -> dict:
    """The cycle's Lo/Lc and O/C per station, and its ore and coke thickness.  Both ratios are
    None where its coke is thinner than `min_coke_m` (`lo_lc_min_coke_m`); O/C also where its
    coke is under MIN_COKE_M · 100 kg/m²."""
    th = cycle_thickness(burden, cycle, radii)
    return {
        "cycle": cycle,
        "lo_lc": ratio_or_none(th["ore_m"], th["coke_m"], min_coke_m),
        "o_c": ratio_or_none(th["ore_kg_m2"], th["coke_kg_m2"], MIN_COKE_M * 100.0, th["coke_m"] >= min_coke_m),
        "ore_thickness_m": th["ore_m"].tolist(),
        "coke_thickness_m": th["coke_m"].tolist(),
    }


def sector_centre_warning(filled_below_m: float, throat_radius_m: float) -> str | None:
    """The caveat on a DEM sector's centre flow index, or None in a full furnace.

    The index is the mean u_z over r/R < 0.2 at `probe_depth_m` under the local surface
    (`gasflow.solution.flow_indices`).  Inside `filled_below_m` a sector's stock line is a
    flat copy of the bin outside its pole (`charging.dem_surface.filled_below_m`), so the
    probe there sits where that fill puts it, not under a measured surface.  On mio-1to3
    the full furnace's own bed under a 180° sector's fill reads an index 0.21–0.30 too high,
    more than the sector's whole error of 0.13–0.15 (docs/tradeoff.md, "The two streams on
    one code")."""
    from gasflow.solution import CENTRE_RADIUS_FRACTION
    if not filled_below_m > 0.0:
        return None
    zone_m = CENTRE_RADIUS_FRACTION * throat_radius_m
    part = "all of" if filled_below_m >= zone_m else f"r < {filled_below_m:.2f} m of"
    return (f"the centre flow index reads r < {zone_m:.2f} m at the gas probe, and {part} that is inside this "
            f"sector's pole fill (surface.filled_below_m = {filled_below_m:.2f} m), where the stock line is a flat "
            "copy of the bin outside the pole: the index measures where that fill puts the probe more than the "
            "burden (docs/tradeoff.md); a scene whose centre matters needs dem.sector_deg = 360")
