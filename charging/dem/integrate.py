"""Velocity-Verlet time integration of translation and rotation (as LAMMPS ``fix nve/sphere``).

One step n → n+1:

    v ← v + (Δt/2)·a_n,  ω ← ω + (Δt/2)·T_n/I      (first half kick, here)
    x ← x + Δt·v                                      (drift, here)
    v* = v + (Δt/2)·a_n, ω* likewise                  (predicted v_{n+1}, here)
    a_{n+1}, T_{n+1} from the contacts at x_{n+1}, v*, ω*   (forces.py)
    v ← v + (Δt/2)·a_{n+1},  ω ← ...                  (second half kick, forces.kick)

with a = F/m + g − (γ/m)·v, plus the gas's drag on a parcel in free flight where the engine has
a drag table (gas_drag.py: in this half kick at v_n; in ``drag_kick_*``, after the contacts of
the step have been summed, at v*).
LAMMPS gives the dashpots the half-step velocity v_{n+1/2},
which is first order in Δt: a head-on Hertz–Tsuji collision with e = 0.1 at
Δt = T_Rayleigh/10 came back with e = 0.093 (−7 %, −1 % only at T_R/80).  The predicted
v* = v_n + Δt·a_n makes the velocity-dependent forces second order; what is left depends
on where the contact starts within a step (−3.3 … +2.5 % at T_R/10, within 1.3 % at T_R/20;
docs/dem.md).  Frozen particles are not moved.  The drift also counts the particles that
have moved more than skin/2 since the last neighbour-list build.
"""

from __future__ import annotations

from ._jit import jit, jit_inline, jit_parallel, prange
from .gas_drag import parcel_drag


@jit
def kick_drift_rows(i0, i1, pos, vel, omg, f, tq, rad, mass, inertia, mat, frozen, pos0, velp, omgp, dt, gx, gy,
                    gz, viscous_kg_s, drag, half_skin2):
    """First half kick, drift and prediction of slots i0..i1; returns how many moved > skin/2."""
    far = 0
    with_drag = drag.shape[0] > 0
    for i in range(i0, i1):
        ax, ay, az = gx, gy, gz
        if with_drag and not frozen[i] and f[i, 0] == 0.0 and f[i, 1] == 0.0 and f[i, 2] == 0.0:   # in flight
            dx, dy, dz = parcel_drag(i, vel, rad, mass, mat, drag, gx, gy, gz)
            ax, ay, az = gx + dx, gy + dy, gz + dz
        far += _kick_drift_one(i, pos, vel, omg, f, tq, mass, inertia, frozen, pos0, velp, omgp, dt, ax, ay, az,
                               viscous_kg_s, half_skin2)
    return far


@jit_inline
def _kick_drift_one(i, pos, vel, omg, f, tq, mass, inertia, frozen, pos0, velp, omgp, dt, gx, gy, gz,
                    viscous_kg_s, half_skin2):
    if frozen[i]:
        for c in range(3):
            velp[i, c] = vel[i, c]
            omgp[i, c] = omg[i, c]
        return 0
    h = 0.5 * dt
    inv_m = 1.0 / mass[i]
    ax = (f[i, 0] - viscous_kg_s * vel[i, 0]) * inv_m + gx
    ay = (f[i, 1] - viscous_kg_s * vel[i, 1]) * inv_m + gy
    az = (f[i, 2] - viscous_kg_s * vel[i, 2]) * inv_m + gz
    vx = vel[i, 0] + h * ax
    vy = vel[i, 1] + h * ay
    vz = vel[i, 2] + h * az
    vel[i, 0], vel[i, 1], vel[i, 2] = vx, vy, vz
    velp[i, 0], velp[i, 1], velp[i, 2] = vx + h * ax, vy + h * ay, vz + h * az
    hi = h / inertia[i]
    for c in range(3):
        w = omg[i, c] + hi * tq[i, c]
        omg[i, c] = w
        omgp[i, c] = w + hi * tq[i, c]
    x = pos[i, 0] + dt * vx
    y = pos[i, 1] + dt * vy
    z = pos[i, 2] + dt * vz
    pos[i, 0], pos[i, 1], pos[i, 2] = x, y, z
    dx, dy, dz = x - pos0[i, 0], y - pos0[i, 1], z - pos0[i, 2]
    return 1 if dx * dx + dy * dy + dz * dz > half_skin2 else 0


@jit
def kick_drift_serial(pt, dt, gx, gy, gz, viscous_kg_s, drag, half_skin2):
    """First half kick and drift; returns how many particles moved beyond skin/2."""
    pos, vel, omg, f, tq, rad, mass, inertia, mat, _a, frozen, pos0, velp, omgp = pt
    return kick_drift_rows(0, pos.shape[0], pos, vel, omg, f, tq, rad, mass, inertia, mat, frozen, pos0, velp, omgp,
                           dt, gx, gy, gz, viscous_kg_s, drag, half_skin2)


@jit_parallel
def kick_drift_parallel(pt, dt, gx, gy, gz, viscous_kg_s, drag, half_skin2):
    """kick_drift_serial with prange (a sum reduction: independent of thread count)."""
    pos, vel, omg, f, tq, rad, mass, inertia, mat, _a, frozen, pos0, velp, omgp = pt
    n = pos.shape[0]
    block = 2048
    far = 0
    for b in prange((n + block - 1) // block):
        far += kick_drift_rows(b * block, min(n, (b + 1) * block), pos, vel, omg, f, tq, rad, mass, inertia, mat,
                               frozen, pos0, velp, omgp, dt, gx, gy, gz, viscous_kg_s, drag, half_skin2)
    return far


@jit
def drag_kick_rows(i0, i1, velp, vel, f, rad, mass, mat, frozen, dt, drag, gx, gy, gz):
    """The gas drag's share of the second half kick of slots i0..i1: v ← v + (Δt/2)·a_drag(v*)
    for a parcel in free flight (its contact force of this step is zero; gas_drag.py)."""
    h = 0.5 * dt
    for i in range(i0, i1):
        if frozen[i] or f[i, 0] != 0.0 or f[i, 1] != 0.0 or f[i, 2] != 0.0:   # at rest, or touching
            continue
        ax, ay, az = parcel_drag(i, velp, rad, mass, mat, drag, gx, gy, gz)
        vel[i, 0] += h * ax
        vel[i, 1] += h * ay
        vel[i, 2] += h * az


@jit
def drag_kick_serial(pt, dt, drag, gx, gy, gz):
    pos, vel, _o, f, _t, rad, mass, _i, mat, _a, frozen, _x0, velp, _wp = pt
    drag_kick_rows(0, pos.shape[0], velp, vel, f, rad, mass, mat, frozen, dt, drag, gx, gy, gz)


@jit_parallel
def drag_kick_parallel(pt, dt, drag, gx, gy, gz):
    pos, vel, _o, f, _t, rad, mass, _i, mat, _a, frozen, _x0, velp, _wp = pt
    n = pos.shape[0]
    block = 2048
    for b in prange((n + block - 1) // block):
        drag_kick_rows(b * block, min(n, (b + 1) * block), velp, vel, f, rad, mass, mat, frozen, dt, drag, gx, gy, gz)
