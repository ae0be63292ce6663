"""The rising top gas's drag on parcels in free flight (`model.flight_drag` on the DEM path).

A parcel that touches nothing (its contact force is exactly zero: no wall, particle or
seam contact) flies through the free board, and the gas rising at w drags it as on the
fast path (charging/flight_drag.py, where the equation, the drag laws and their sources
are)::

    a = −(ρ_g/ρ_p)·g − (3/4)·(ρ_g/ρ_p)·(C_d(Re)/d)·|v_rel|·v_rel,   v_rel = v − w·ẑ,
    Re = ρ_g·|v_rel|·d/μ

with C_d Schiller–Naumann's (a sphere, Newton's 0.44 above Re = 1000) or Haider &
Levenspiel's for the material's shape factor as sphericity, as the fast path's.  The
difference: every parcel has its own size class, so the fines are slowed more than the
coarse lumps of the same dump (the fast path flies every lump of a material at its Sauter
diameter).

Coarse-graining.  A parcel of diameter ℓ·d keeps the particle's density, so its weight per
unit mass is the particle's; its drag per unit mass is taken at the *true* diameter
d = 2·R/ℓ, so the parcel flies as the particle it stands for (the scaling under which a
coarse-grained parcel's dynamics are the particle's, charging/dem_setup.py).

Where the drag acts.  Only on a parcel without contacts: in the bed and on the chute the gas's
force on a lump is the bed's pressure gradient, which this model leaves out (1–4 kPa/m in
the lumpy zone against a sinter bed's weight of 17–20 kPa/m; DESIGN.md's figures), and a
lump in the stream that is touching another feels no drag for those steps.  Between contacts a
parcel is dragged, so one hopping down the heap is too; the fast path's flight ends where it
meets the surface.  The same test
(the force of the last evaluation) is made in both half kicks of a step: the first half
kick with the velocity at the step's start, the second with the predicted velocity v* the
dashpots see (charging/dem/integrate.py), so the drag is integrated to second order.

Table.  `drag_table` packs, per registry material, the columns C_* below; a material
without drag (the walls' materials, or every row when the scene has no drag) has C_ON = 0,
and an engine without drag gets a table of no rows, which the kernels test first.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit_inline

C_ON, C_D_PER_R, C_LAW, C_A, C_B, C_C, C_D, C_RHO_G, C_MU, C_W = range(10)
NCOL = 10
LAW_SPHERE, LAW_HL = 0, 1
RE_NEWTON = 1000.0
CD_NEWTON = 0.44


def no_drag() -> np.ndarray:
    """The table of an engine whose parcels fly without drag."""
    return np.zeros((0, NCOL))


def drag_table(n_materials: int, rows: dict[int, tuple[float, float | None]], gas_density_kg_m3: float,
               gas_viscosity_pa_s: float, gas_velocity_m_s: float) -> np.ndarray:
    """The (n_materials, NCOL) table: ``rows`` maps a registry material to (coarse-graining ℓ,
    sphericity or None for the sphere's law); the gas's density, viscosity and upward
    velocity are the same for every row."""
    from ..flight_drag import haider_levenspiel_coefficients
    for v, name in ((gas_density_kg_m3, "gas_density_kg_m3"), (gas_viscosity_pa_s, "gas_viscosity_pa_s")):
        if not (math.isfinite(v) and v > 0.0):
            raise ValueError(f"drag_table: {name} must be a positive finite number, got {v!r}")
    if not (math.isfinite(gas_velocity_m_s) and gas_velocity_m_s >= 0.0):
        raise ValueError(f"drag_table: gas_velocity_m_s must be >= 0, got {gas_velocity_m_s!r}")
    t = np.zeros((n_materials, NCOL))
    for m, (cg, phi) in rows.items():
        if not cg >= 1.0:
            raise ValueError(f"drag_table: material {m}'s coarse-graining must be >= 1, got {cg!r}")
        t[m, C_ON] = 1.0
        t[m, C_D_PER_R] = 2.0 / cg
        if phi is not None:
            if not 0.0 < phi <= 1.0:
                raise ValueError(f"drag_table: material {m}'s sphericity must be in (0, 1], got {phi!r}")
            t[m, C_LAW] = LAW_HL
            t[m, C_A:C_D + 1] = haider_levenspiel_coefficients(float(phi))
        t[m, C_RHO_G], t[m, C_MU], t[m, C_W] = gas_density_kg_m3, gas_viscosity_pa_s, gas_velocity_m_s
    return t


@jit_inline
def drag_acceleration(vx, vy, vz, radius, mass, row, gx, gy, gz):
    """(ax, ay, az): buoyancy and drag per unit mass of a parcel of `radius` and `mass` moving
    at v, from its material's table row (a tuple of the NCOL columns; module docstring)."""
    rho_p = mass / (4.0 / 3.0 * math.pi * radius * radius * radius)
    ratio = row[C_RHO_G] / rho_p
    d = row[C_D_PER_R] * radius
    rx, ry, rz = vx, vy, vz - row[C_W]
    speed = math.sqrt(rx * rx + ry * ry + rz * rz)
    stokes = 24.0 * row[C_MU] / (row[C_RHO_G] * d * d)     # C_d·|v_rel|/d as Re -> 0
    if speed == 0.0:
        k = stokes
    else:
        re = row[C_RHO_G] * speed * d / row[C_MU]
        if row[C_LAW] == LAW_HL:
            k = stokes * (1.0 + row[C_A] * re ** row[C_B]) + row[C_C] / (1.0 + row[C_D] / re) * speed / d
        elif re <= RE_NEWTON:
            k = stokes * (1.0 + 0.15 * re ** 0.687)
        else:
            k = CD_NEWTON * speed / d
    k *= 0.75 * ratio
    return -ratio * gx - k * rx, -ratio * gy - k * ry, -ratio * gz - k * rz


@jit_inline
def parcel_drag(i, vel, rad, mass, mat, drag, gx, gy, gz):
    """drag_acceleration of slot i at velocity vel[i], from its material's row (zeros where the
    material has no drag).  The callers test first that the parcel flies free (its contact force
    is exactly zero): an array argument of an inlined function costs a reference-count pair per
    call (charging/dem/_jit.py), so it is paid for the parcels in flight only; made for every
    parcel, it tripled the step of a resting bed."""
    m = mat[i]
    if drag[m, C_ON] == 0.0:
        return 0.0, 0.0, 0.0
    row = (drag[m, 0], drag[m, 1], drag[m, 2], drag[m, 3], drag[m, 4], drag[m, 5], drag[m, 6], drag[m, 7],
           drag[m, 8], drag[m, 9])
    return drag_acceleration(vel[i, 0], vel[i, 1], vel[i, 2], rad[i], mass[i], row, gx, gy, gz)
