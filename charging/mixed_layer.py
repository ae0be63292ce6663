"""Coke collapse and the mixed layer (seed 000 §2.3.2; Kajiwara, seed 001 Eqs. 5–6).

When ore falls on a coke layer its impact pushes coke toward the centre,
where pushed coke and ore form a mixed layer.  Kajiwara's formation energy

    E_m = ½·m·u² + m·g·h                      (seed 001 Eq. 5)

(m the ore dump mass, u the ore speed along the coke surface at impact, h the
drop from the impact point to the surface at the axis) gives the thickening
at the axis, L_c [mm] = a·E_m + b (Eq. 6; read in mm with E_m in J,
seeds/README item 6; a and b are case parameters).

Volume-conserving realisation used here (our construction, documented in
docs/physics.md): the pushed coke and the ore that joins it slide down the
inner slope and collect in the central funnel as a flat-topped pool inside
r_pool = min(pool_radius_fraction·R, r_impact/2), L_c deep at the axis (never above
the throat top).  Its coke comes from the top of the coke layer between
max(r_pool, r_impact/2) and the impact radius, removed as a uniform slice (never more than the coke there); its ore (solid fraction f_o,
seed 000: 0.456) comes from the ore dump.  Solid volumes are conserved:

    V_mix·(1 − ε_mix)·(1 − f_o) = m_coke,removed / ρ_p,coke,
    m_ore,mix = V_mix·(1 − ε_mix)·f_o·ρ_p,ore.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from . import exact
from .burden import Burden, LayerInfo

G = 9.81


def kajiwara_thickness_m(ore_mass_kg: float, speed_along_m_s: float, drop_m: float, a_mm_per_j: float,
                         b_mm: float, cap_m: float) -> tuple[float, float]:
    """(L_c in m, clipped to [0, cap], and E_m in J)."""
    e_m = 0.5 * ore_mass_kg * speed_along_m_s**2 + ore_mass_kg * G * max(drop_m, 0.0)
    return float(np.clip((a_mm_per_j * e_m + b_mm) * 1e-3, 0.0, cap_m)), e_m


def coke_collapse(burden: Burden, ore_index: int, mixed_index: int, ore_mass_kg: float, landing, params,
                  dump_no: int, cycle_no: int) -> dict:
    """Push coke to the centre and lay the mixed layer; returns what it moved."""
    t = burden.throat
    mats = burden.materials
    coke = mats[burden.info[-1].material]
    ore = mats[ore_index]
    coke_dump = burden.info[-1].dump
    k0 = len(burden.info)
    while k0 > 0 and burden.info[k0 - 1].dump == coke_dump and burden.info[k0 - 1].material == burden.info[-1].material:
        k0 -= 1
    surf = burden.surface()
    r = burden.radii(surf)
    zeta_top = t.zeta(surf)
    zeta_bottom = t.zeta(burden.bottom_of(k0))
    thick = np.maximum(zeta_top - zeta_bottom, 0.0)

    r_imp = min(landing.r_m, float(r[-1]))
    slope = float(np.interp(r_imp, r, np.gradient(surf, r)))
    tangent = np.array([1.0, slope]) / math.hypot(1.0, slope)
    u_along = abs(landing.v_r_m_s * tangent[0] + landing.v_z_m_s * tangent[1])
    drop = landing.z_m - float(surf[0])
    lc, e_m = kajiwara_thickness_m(ore_mass_kg, u_along, drop, params.kajiwara_a_mm_per_j, params.kajiwara_b_mm,
                                   params.max_thickness_m)
    record = {"energy_j": e_m, "thickness_m": 0.0, "volume_m3": 0.0, "coke_mass_kg": 0.0, "ore_mass_kg": 0.0,
              "impact_r_m": r_imp}
    scale = 2.0 * math.pi * t.radius_m**2
    r_pool = min(params.pool_radius_fraction * t.radius_m, 0.5 * r_imp)
    inside = r <= r_pool  # the central pool
    zone = (r >= max(r_pool, 0.5 * r_imp)) & (r <= r_imp)  # where the coke is pushed from
    if lc <= 0.0 or not zone.any():
        return record

    fo, eps = params.ore_volume_fraction, params.porosity
    top = float(t.zeta(t.top_m))
    want_mix = _pool_volume(burden, zeta_top, inside, min(float(zeta_top[0]) + lc, top))
    # the ore in the mixed layer may not exceed half of the dump
    want_mix = min(want_mix, 0.5 * ore_mass_kg / ((1 - eps) * fo * ore.particle_density_kg_m3))
    want_coke_mass = want_mix * (1 - eps) * (1 - fo) * coke.particle_density_kg_m3

    def removed_mass(delta: float) -> float:
        cut = np.where(zone, np.minimum(delta, thick), 0.0)
        return scale * exact.dot(burden.weights, cut) * coke.bulk_density_kg_m3

    available = removed_mass(float(thick.max()))
    if available <= 0.0:
        return record
    target = min(want_coke_mass, available)
    delta = brentq(lambda d: removed_mass(d) - target, 0.0, float(thick.max()), xtol=1e-15, rtol=8.9e-16)
    cut = np.where(zone, np.minimum(delta, thick), 0.0)
    coke_mass = removed_mass(delta)
    mix_volume = coke_mass / coke.particle_density_kg_m3 / ((1 - eps) * (1 - fo))
    ore_mass = mix_volume * (1 - eps) * fo * ore.particle_density_kg_m3

    lowered = zeta_top - cut
    new_coke_top = t.z_of_zeta(lowered)
    for k in range(k0, len(burden.tops)):
        burden.tops[k] = np.minimum(burden.tops[k], new_coke_top)
    level = brentq(lambda q: _pool_volume(burden, lowered, inside, q) - mix_volume, float(lowered.min()),
                   float(lowered.max()) + mix_volume / (scale * exact.dot(burden.weights, inside)) + 1.0,
                   xtol=1e-14, rtol=8.9e-16)
    pool = np.where(inside, np.maximum(lowered, level), lowered)
    burden.add_layer(t.z_of_zeta(pool), LayerInfo(mixed_index, dump_no, cycle_no, 0))
    record.update(thickness_m=float(pool[0] - lowered[0]), volume_m3=mix_volume, coke_mass_kg=coke_mass,
                  ore_mass_kg=ore_mass)
    return record


def _pool_volume(burden: Burden, zeta_surface: np.ndarray, inside: np.ndarray, level: float) -> float:
    """Volume of a flat pool at `level` (in zeta) filling the surface where `inside`."""
    depth = np.where(inside, np.maximum(level - zeta_surface, 0.0), 0.0)
    return 2.0 * math.pi * burden.throat.radius_m**2 * exact.dot(burden.weights, depth)
