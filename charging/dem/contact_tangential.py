"""Tangential contact force with a history spring and a Coulomb cap.

Convention (all contact kernels): n is the unit normal from particle i to its partner j;
v_t the tangential velocity of j's contact point relative to i's; ξ the tangential spring
displacement (history), carried per contact across steps and neighbour-list rebuilds.
The force returned acts on i; j receives its negative.

* ``mindlin`` (seed 001, Eq. A7, with the corrected G* of seeds/README item 3; LAMMPS
  ``tangential mindlin NULL``): S_t = 8·G*·a with a = sqrt(R*·δ).
* ``linear_history`` (seed 002; seed 004's k_t = k_n/[2(1+ν)] by default): S_t = k_t.

Each step (as LAMMPS `pair granular`):

1. ξ is rotated into the current tangent plane, keeping its length;
2. ξ ← ξ + v_t·Δt;
3. F_t = S_t·ξ + η_t·v_t   (spring plus dashpot; η_t = c_t·sqrt(S_t·m*), the tangential
   form of seeds/README item 2);
4. Coulomb cap (seed 001, Eq. A9): if |F_t| > μ·F_ne, F_t is scaled to μ·F_ne and ξ is
   reset to the spring length consistent with it, ξ = (F_t − η_t·v_t)/S_t.

F_ne is the elastic normal force, as A9 writes it (LAMMPS caps at |F_ne + F_dn| instead).
"""

from __future__ import annotations

import math

from ._jit import jit_inline as jit
from .registry import TANG_LINEAR, TANG_MINDLIN


@jit
def tangential_stiffness(code, kt, a_m):
    """S_t [N/m]: 8·G*·a (mindlin, kt = G*), k_t (linear_history), 0 (none)."""
    if code == TANG_MINDLIN:
        return 8.0 * kt * a_m
    if code == TANG_LINEAR:
        return kt
    return 0.0


@jit
def rotate_into_plane(nx, ny, nz, hx, hy, hz):
    """History vector projected on the plane ⟂ n, rescaled to its former length.

    Branch-free (it runs inside vectorised loops): the rescale factor is
    sqrt(|h|²/|h_⟂|²), with |h_⟂|² floored at 1e-300 (then h_⟂ = 0 and so is the result).
    """
    hn = hx * nx + hy * ny + hz * nz
    old2 = hx * hx + hy * hy + hz * hz
    px, py, pz = hx - hn * nx, hy - hn * ny, hz - hn * nz
    new2 = px * px + py * py + pz * pz
    s = math.sqrt(old2 / max(new2, 1e-300))
    return px * s, py * s, pz * s


@jit
def coulomb_scale(f2, cap):
    """min(1, cap/|F|) from |F|² (1 when F = 0): the factor of the Coulomb-type caps."""
    return min(1.0, cap / math.sqrt(max(f2, 1e-300)))


@jit
def tangential_force(stiffness_n_m, eta_n_s_m, cap_n, nx, ny, nz, vtx, vty, vtz, hx, hy, hz, dt_s):
    """(F_t on i [N] ×3, new ξ [m] ×3) for one contact; see the module docstring.

    Needs stiffness_n_m > 0 (the caller skips tangential 'none').  Branch-free.
    """
    hx, hy, hz = rotate_into_plane(nx, ny, nz, hx, hy, hz)
    hx += vtx * dt_s
    hy += vty * dt_s
    hz += vtz * dt_s
    fx = stiffness_n_m * hx + eta_n_s_m * vtx
    fy = stiffness_n_m * hy + eta_n_s_m * vty
    fz = stiffness_n_m * hz + eta_n_s_m * vtz
    s = coulomb_scale(fx * fx + fy * fy + fz * fz, cap_n)
    fx *= s
    fy *= s
    fz *= s
    slip = s < 1.0
    # S_t = 8·G*·sqrt(R*·δ) is 0 at a contact that only just touches (δ = 0): its cap is 0,
    # so is the force, and the spring is reset (1/S_t would give 0·inf = NaN)
    inv_k = 1.0 / max(stiffness_n_m, 1e-300)
    hx = (fx - eta_n_s_m * vtx) * inv_k if slip else hx
    hy = (fy - eta_n_s_m * vty) * inv_k if slip else hy
    hz = (fz - eta_n_s_m * vtz) * inv_k if slip else hz
    return fx, fy, fz, hx, hy, hz
