"""O/C and normalised sinter diameter in radial divisions, as seed 002 measured them.

Seed 002 (Mio et al., the 1/3-scale furnace) dug the charged burden up in seven radial
divisions of 262 mm from the centre and reports per division the ore/coke mass ratio
O/C and the mean sinter diameter.  We report the same figures after every dump, over
what the current cycle has charged so far (not the initial bed):

    edges        r_k = k·w, k = 0..n              (output.division_width_m w, division_count n;
                                                   default n = 7, or as many as fit in the throat)
    O/C_k        = M_ore,k / M_coke,k             (None where M_coke,k = 0)
    d̄_k          = Σ m_i·d_i / Σ m_i  over the ore in division k  (mass-weighted, as a sieve
                                                    analysis of a dug-up sample gives it)
    d_norm,k     = d̄_k / mean_k(d̄_k)             (the mean over the divisions that hold ore)
    the same of the coke: `division_coke_d_mean_mm`, `coke_d_norm_divisions`

DEM path (`dem_divisions`): every parcel of the cycle's dumps in the bed counts with its
mass in the division of its centre's radius r = sqrt(x² + y²); d_i is the parcel's *true*
particle diameter (the parcel's diameter over its coarse-graining factor ℓ: a parcel of
ℓ·d stands for ℓ³ particles of d, so mass weighting over parcels is mass weighting over
particles).  Masses are for the whole furnace (× 360/Θ in a sector of Θ).  Mass beyond
the last edge is `division_outside_kg`; Σ divisions + outside = the charged parcel mass
of the cycle in the bed (exact but for round-off: tests/test_mio_cases.py, 1e-9).

Profile path (`layer_divisions`): M_k = ∫ q(r)·2πr dr over the division, q the cycle's
ore and coke mass per area from the layer thicknesses × bulk densities
(coupling.records.cycle_thickness, a mixed layer by its mass shares), integrated exactly
(Simpson on the linear pieces between the burden's nodes and the edges).  d_i is the ore's
mass-weighted mean diameter d̄ = Σ f_k·d_k (the sieve analysis's, as on the DEM path), and
where a material has `heap_segregation` (charging/heap_segregation.py) a layer's d̄ + δd̄(r),
δd̄ linear between the nodes, so Σ m·d is integrated exactly by the same Simpson's rule (a
cubic on each piece).  Without segregation d_norm = 1 in every division that holds ore.
Before 06d70a3 the profile path reported the ore's Sauter diameter as its d̄.
"""

from __future__ import annotations

import math

import numpy as np

from . import records


def default_count(width_m: float, throat_radius_m: float) -> int:
    """Seed 002's seven divisions, or as many of width_m as fit inside the throat (at least 1)."""
    return max(1, min(7, int(throat_radius_m / width_m + 1e-9)))


def division_edges(width_m: float, count: int) -> np.ndarray:
    """Edges r_k = k·w, k = 0..count [m]."""
    return width_m * np.arange(count + 1, dtype=float)


def _mean_and_norm(mass_kg: np.ndarray, dm_kg_m: np.ndarray) -> tuple[list, list]:
    """(d̄_k in mm, d_norm_k) per division from the mass and Σ m·d there (None where empty)."""
    dbar = np.where(mass_kg > 0.0, dm_kg_m / np.where(mass_kg > 0.0, mass_kg, 1.0), np.nan)
    ok = np.isfinite(dbar)
    mean = float(dbar[ok].mean()) if ok.any() else math.nan
    return ([float(d * 1e3) if np.isfinite(d) else None for d in dbar],
            [float(d / mean) if np.isfinite(d) else None for d in dbar])


def figures(ore_kg: np.ndarray, coke_kg: np.ndarray, dm_kg_m: np.ndarray, outside_kg: float,
            edges_m: np.ndarray, source: str, coke_dm_kg_m: np.ndarray | None = None) -> dict:
    """The per-dump record from the mass of ore and coke and Σ m·d of the ore (and of the coke)
    per division."""
    ore_kg, coke_kg, dm_kg_m = (np.asarray(a, float) for a in (ore_kg, coke_kg, dm_kg_m))
    oc = [float(o / c) if c > 0.0 else None for o, c in zip(ore_kg, coke_kg)]
    d_mm, dnorm = _mean_and_norm(ore_kg, dm_kg_m)
    out = {"division_edges_m": edges_m.tolist(), "o_c_divisions": oc, "d_norm_divisions": dnorm,
           "division_ore_kg": ore_kg.tolist(), "division_coke_kg": coke_kg.tolist(), "division_ore_d_mean_mm": d_mm,
           "division_outside_kg": float(outside_kg), "division_source": source}
    if coke_dm_kg_m is not None:
        out["division_coke_d_mean_mm"], out["coke_d_norm_divisions"] = _mean_and_norm(
            coke_kg, np.asarray(coke_dm_kg_m, float))
    return out


def bin_parcels(r_m: np.ndarray, mass_kg: np.ndarray, is_ore: np.ndarray, true_d_m: np.ndarray,
                edges_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, np.ndarray]:
    """(ore mass, coke mass, Σ m·d of the ore, mass outside, Σ m·d of the coke) per division
    [kg, kg, kg·m, kg, kg·m]."""
    n = len(edges_m) - 1
    k = np.searchsorted(edges_m, r_m, side="right") - 1     # r in [r_k, r_k+1)
    inside = (k >= 0) & (k < n)
    ore = np.bincount(k[inside & is_ore], weights=mass_kg[inside & is_ore], minlength=n)
    coke = np.bincount(k[inside & ~is_ore], weights=mass_kg[inside & ~is_ore], minlength=n)
    dm = np.bincount(k[inside & is_ore], weights=(mass_kg * true_d_m)[inside & is_ore], minlength=n)
    dm_coke = np.bincount(k[inside & ~is_ore], weights=(mass_kg * true_d_m)[inside & ~is_ore], minlength=n)
    return ore, coke, dm, float(mass_kg[~inside].sum()), dm_coke


def dem_divisions(charger, first_dump: int, edges_m: np.ndarray) -> dict:
    """Divisions of the parcels of dumps >= first_dump in the bed (charging.dem_charger.DemCharger)."""
    p = charger.in_bed()
    p = p.subset(p.dump_id >= first_dump)
    mats = charger.case_material[p.pid] if len(p) else np.zeros(0, np.int64)
    cg = np.ones(len(charger.materials))
    for mi, cl in charger.classes.items():
        cg[mi] = cl[0].diameter_m / cl[0].true_diameter_m
    is_ore = np.array([charger.materials[m].kind == "ore" for m in mats], bool)
    scale = 360.0 / charger.case.dem.sector_deg
    r = np.hypot(p.position_m[:, 0], p.position_m[:, 1])
    ore, coke, dm, out, dm_coke = bin_parcels(r, p.mass_kg * scale, is_ore,
                                              2.0 * p.radius_m / cg[mats] if len(p) else r, edges_m)
    return figures(ore, coke, dm, out, edges_m, "parcels", dm_coke)


def layer_divisions(burden, cycle: int, edges_m: np.ndarray) -> dict:
    """Divisions of the cycle's layers (profile path): see the module docstring.

    The layer tops are piecewise linear in r between the burden's nodes (in the vertical
    throat), so q(r)·r is quadratic on every piece between consecutive nodes and edges, and
    Simpson's rule on those pieces is exact (but for round-off)."""
    r_nodes = burden.radii(burden.surface())
    r_hi = max(burden.throat.radius_m, float(r_nodes[-1]))      # the surface may lie in a flaring shaft
    brk = np.unique(np.concatenate([r_nodes, edges_m, [0.0, r_hi]]))
    brk = brk[brk <= r_hi]
    a, b = brk[:-1], brk[1:]
    m = 0.5 * (a + b)
    th = records.cycle_thickness(burden, cycle, np.concatenate([a, m, b]))
    n = len(a)

    def piece(q):   # ∫ q(r)·2πr dr over each piece, Simpson
        qa, qm, qb = q[:n] * a, q[n:2 * n] * m, q[2 * n:] * b
        return 2.0 * math.pi * (b - a) / 6.0 * (qa + 4.0 * qm + qb)

    po, pc, pd, pdc = (piece(th[k]) for k in ("ore_kg_m2", "coke_kg_m2", "ore_dm_kg_m", "coke_dm_kg_m"))
    k = np.searchsorted(edges_m, m, side="right") - 1
    inside = (k >= 0) & (k < len(edges_m) - 1)
    nd = len(edges_m) - 1
    ore = np.bincount(k[inside], weights=po[inside], minlength=nd)
    coke = np.bincount(k[inside], weights=pc[inside], minlength=nd)
    dm = np.bincount(k[inside], weights=pd[inside], minlength=nd)
    dm_coke = np.bincount(k[inside], weights=pdc[inside], minlength=nd)
    out = float(po[~inside].sum() + pc[~inside].sum())
    return figures(ore, coke, dm, out, edges_m, "layers", dm_coke)
