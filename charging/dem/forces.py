"""Contact forces of all particle pairs and walls, summed per particle without atomics.

Pairs.  Every contact is evaluated once, in the row of its owner i of the half list, in
vectorised chunks (pairs.py).  Walls use the same model functions one contact at a time
(``contact``, which is also the readable statement of the composed law).

Sums, identical for both variants so that they are bit-identical (tests check it):

    F_j = (W_j + P_j) + Q_j

W_j its wall contacts (wall order), P_j its own row (entry order), Q_j the entries where
it is the partner (owner-slot order), each sum started from zero.  ``forces_serial``
adds Q_j while sweeping (a scatter, safe on one thread); ``forces_parallel`` (prange over
blocks of rows) writes the partner's share into the entry's ``jside`` slot and a second
pass gathers it, so no two iterations write the same memory and the result does not
depend on the number of threads.

The composed law (n from i to j, ℓ = R − δ/2 for pairs, ℓ_i + ℓ_j = |x_j − x_i| so angular
momentum is conserved; ℓ = R − δ for walls; v = v_j − v_i − (ℓ_i·ω_i + ℓ_j·ω_j) × n the
relative velocity of the contact points):

    F_i = −(F_ne − η_n·v_n)·n + F_t,        T_i = ℓ_i·(n × F_t) + T_roll,i + T_tw
    F_j = −F_i,                              T_j = ℓ_j·(n × F_t) + T_roll,j − T_tw
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit, jit_inline, jit_parallel, prange
from .contact_normal import damping_coefficient, normal_elastic
from .contact_rolling import rolling_torque
from .contact_twisting import twisting_torque
from .contact_tangential import tangential_force, tangential_stiffness
from .pairs import NB, K, pair_rows
from .registry import DAMP_NONE, P_CN, P_CT, P_CTN, P_GR, P_KN, P_KR, P_KT, P_MU, P_MUR, P_MUT, ROLL_NONE, TWIST_NONE
from .walls import NGEOM, wall_geometry

assert NGEOM == 24, "_walls_of passes the 24 geometry slots of a wall as one tuple"


@jit_inline
def contact(code, par, dt, delta, n, v, w, rstar, mstar, inertia, ri, rj, li, lj, alpha_i, alpha_j, h):
    """(F_i ×3, T_i ×3, T_j ×3, new history ×6) of one contact.

    code = (normal, damping, tangential, rolling, twisting) and par (registry P_* order) of the pair;
    n the unit normal i → j; v the contact-point velocity of j relative to i; w = ω_i − ω_j;
    inertia = (I_i, I_j) (I_j = inf for a wall); h = (ξ_t, ξ_r) the history.  Scalars and tuples only: an array argument of an inlined
    function costs a reference-count pair per call in numba (and CPython passes calls of
    more than 30 arguments as *args, which numba cannot inline).
    """
    cn, cd, ct, cr, cw = code
    kn, kt, c_n, c_t, mu, mu_r, k_r, g_r, c_tn, mu_tw = par
    nx, ny, nz = n
    vx, vy, vz = v
    wx, wy, wz = w
    h0, h1, h2, h3, h4, h5 = h
    fne, sn, a = normal_elastic(cn, delta, rstar, kn)
    vn = vx * nx + vy * ny + vz * nz
    sq = math.sqrt(sn * mstar) if cd != DAMP_NONE else 0.0   # η_n = c_n·sqrt(S_n·m*)
    fn = fne - c_n * sq * vn
    fx, fy, fz = -fn * nx, -fn * ny, -fn * nz
    tix = tiy = tiz = tjx = tjy = tjz = 0.0
    st = tangential_stiffness(ct, kt, a)
    if st > 0.0:
        vtx, vty, vtz = vx - vn * nx, vy - vn * ny, vz - vn * nz
        eta_t = c_tn * sq if c_tn >= 0.0 else damping_coefficient(cd, c_t, st, mstar)
        ftx, fty, ftz, h0, h1, h2 = tangential_force(st, eta_t, mu * fne, nx, ny, nz, vtx, vty, vtz,
                                                     h0, h1, h2, dt)
        fx += ftx
        fy += fty
        fz += ftz
        cx = ny * ftz - nz * fty
        cy = nz * ftx - nx * ftz
        cz = nx * fty - ny * ftx
        tix, tiy, tiz = li * cx, li * cy, li * cz
        tjx, tjy, tjz = lj * cx, lj * cy, lj * cz
    if cr != ROLL_NONE:
        rix, riy, riz, rjx, rjy, rjz, h3, h4, h5 = rolling_torque(
            cr, mu_r, k_r, g_r, fne, a, rstar, ri, rj, alpha_i, alpha_j, inertia[0], inertia[1],
            nx, ny, nz, wx, wy, wz, h3, h4, h5, dt)
        tix += rix
        tiy += riy
        tiz += riz
        tjx += rjx
        tjy += rjy
        tjz += rjz
    if cw != TWIST_NONE:
        qx, qy, qz = twisting_torque(cw, mu_tw, fne, ri, rj, inertia[0], inertia[1], nx, ny, nz, wx, wy, wz, dt)
        tix += qx
        tiy += qy
        tiz += qz
        tjx -= qx
        tjy -= qy
        tjz -= qz
    return fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz, h0, h1, h2, h3, h4, h5



@jit
def wall_rows(i0, i1, pos, vel, omg, rad, mass, inertia, mat, rollc, frozen, wkind, wmat, wgeom, whist, wtouch,
              codes, params, dt, f, tq, worst):
    """f, tq ← W_i (slot i's wall contacts), worst[i] ← their largest overlap/radius, i in i0..i1.

    A frozen particle's wall contacts are not evaluated (it does not move: their force
    would not be used); its wall history is dropped, so a wall contact restarts from zero
    when it is unfrozen (as a frozen–frozen pair does).  This is what makes a frozen bed
    cheap next to moving walls: 0.1 µs per frozen particle-step before (docs/dem-costs.md).
    (Loops inside: a numba call passes every array as a 7-word struct, too dear per particle.)
    """
    nw = wkind.shape[0]
    for i in range(i0, i1):
        if frozen[i]:
            f[i, 0] = f[i, 1] = f[i, 2] = 0.0
            tq[i, 0] = tq[i, 1] = tq[i, 2] = 0.0
            worst[i] = 0.0
            for w in range(nw):
                k = i * nw + w
                if wtouch[k]:
                    for c in range(6):
                        whist[k, c] = 0.0
                    wtouch[k] = 0
            continue
        fx, fy, fz, tx, ty, tz, w = _walls_of(i, pos, vel, omg, rad, mass, inertia, mat, rollc, wkind, wmat,
                                              wgeom, whist, wtouch, codes, params, dt)
        f[i, 0], f[i, 1], f[i, 2] = fx, fy, fz
        tq[i, 0], tq[i, 1], tq[i, 2] = tx, ty, tz
        worst[i] = w


@jit_inline
def _walls_of(i, pos, vel, omg, rad, mass, inertia, mat, rollc, wkind, wmat, wgeom, whist, wtouch,
              codes, params, dt):
    xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
    vxi, vyi, vzi = vel[i, 0], vel[i, 1], vel[i, 2]
    wxi, wyi, wzi = omg[i, 0], omg[i, 1], omg[i, 2]
    ri, mi, ii, mati, ai = rad[i], mass[i], inertia[i], mat[i], rollc[i]
    fx = fy = fz = tx = ty = tz = 0.0
    worst = 0.0
    nw = wkind.shape[0]
    for w in range(nw):
        k = i * nw + w
        delta, nx, ny, nz, uwx, uwy, uwz, omx, omy, omz = wall_geometry(
            wkind[w], (wgeom[w, 0], wgeom[w, 1], wgeom[w, 2], wgeom[w, 3], wgeom[w, 4], wgeom[w, 5],
                       wgeom[w, 6], wgeom[w, 7], wgeom[w, 8], wgeom[w, 9], wgeom[w, 10], wgeom[w, 11],
                       wgeom[w, 12], wgeom[w, 13], wgeom[w, 14], wgeom[w, 15], wgeom[w, 16], wgeom[w, 17],
                       wgeom[w, 18], wgeom[w, 19], wgeom[w, 20], wgeom[w, 21], wgeom[w, 22], wgeom[w, 23]),
            xi, yi, zi, ri)
        if delta <= 0.0:
            if wtouch[k]:
                for c in range(6):
                    whist[k, c] = 0.0
                wtouch[k] = 0
            continue
        wtouch[k] = 1
        li = ri - delta
        sx, sy, sz = li * wxi, li * wyi, li * wzi
        worst = max(worst, delta / ri)
        matw = wmat[w]
        (cfx, cfy, cfz, ctx, cty, ctz, _a, _b, _c,
         h0, h1, h2, h3, h4, h5) = contact(
            (codes[mati, matw, 0], codes[mati, matw, 1], codes[mati, matw, 2], codes[mati, matw, 3],
             codes[mati, matw, 4]),
            (params[mati, matw, P_KN], params[mati, matw, P_KT], params[mati, matw, P_CN],
             params[mati, matw, P_CT], params[mati, matw, P_MU], params[mati, matw, P_MUR],
             params[mati, matw, P_KR], params[mati, matw, P_GR], params[mati, matw, P_CTN],
             params[mati, matw, P_MUT]), dt, delta, (nx, ny, nz),
            (uwx - vxi - (sy * nz - sz * ny), uwy - vyi - (sz * nx - sx * nz), uwz - vzi - (sx * ny - sy * nx)),
            (wxi - omx, wyi - omy, wzi - omz), ri, mi, (ii, math.inf), ri, ri, li, 0.0, ai, 0.0,
            (whist[k, 0], whist[k, 1], whist[k, 2], whist[k, 3], whist[k, 4], whist[k, 5]))
        whist[k, 0], whist[k, 1], whist[k, 2] = h0, h1, h2
        whist[k, 3], whist[k, 4], whist[k, 5] = h3, h4, h5
        fx += cfx
        fy += cfy
        fz += cfz
        tx += ctx
        ty += cty
        tz += ctz
    return fx, fy, fz, tx, ty, tz, worst


@jit
def finish_rows(j0, j1, vel, omg, f, tq, op, q, mass, inertia, frozen, dt, gx, gy, gz, viscous_kg_s):
    """F_j = (W_j + P_j) + Q_j (W_j in f, P_j in op, Q_j in q), then the second half kick.

    v ← v + (Δt/2)·(F/m + g − (γ/m)·v),  ω ← ω + (Δt/2)·T/I   (γ: global viscous damping,
    LAMMPS ``fix viscous``, for settling only).
    """
    h = 0.5 * dt
    for j in range(j0, j1):
        for c in range(3):
            f[j, c] = (f[j, c] + op[j, c]) + q[j, c]
            tq[j, c] = (tq[j, c] + op[j, c + 3]) + q[j, c + 3]
        if frozen[j]:
            continue
        inv_m = 1.0 / mass[j]
        hi = h / inertia[j]
        for c in range(3):
            vel[j, c] += h * ((f[j, c] - viscous_kg_s * vel[j, c]) * inv_m + (gx if c == 0 else gy if c == 1 else gz))
            omg[j, c] += hi * tq[j, c]


@jit
def gather_rows(j0, j1, touch, jside, rstart, rentry, q):
    """q[j] ← Q_j = Σ jside over the entries where j is the partner, in owner order."""
    for j in range(j0, j1):
        qx = qy = qz = qtx = qty = qtz = 0.0
        for k in range(rstart[j], rstart[j + 1]):
            e = rentry[k]
            if touch[e]:
                qx += jside[e, 0]
                qy += jside[e, 1]
                qz += jside[e, 2]
                qtx += jside[e, 3]
                qty += jside[e, 4]
                qtz += jside[e, 5]
        q[j, 0], q[j, 1], q[j, 2], q[j, 3], q[j, 4], q[j, 5] = qx, qy, qz, qtx, qty, qtz


BLOCK = 512  # rows per prange task


@jit
def forces_serial(pt, nb, wl, md, dt, gx, gy, gz, viscous_kg_s, worst):
    """All contacts, then the second half kick; one thread.  worst[i] = largest overlap/R."""
    pos, vel, omg, f, tq, rad, mass, inertia, mat, rollc, frozen, _x0, velp, omgp = pt
    start, partner, hist, touch, jside, _rs, _re, op, q = nb
    wkind, wmat, wgeom, whist, wtouch = wl
    codes, params = md
    n = f.shape[0]
    wall_rows(0, n, pos, velp, omgp, rad, mass, inertia, mat, rollc, frozen, wkind, wmat, wgeom, whist, wtouch,
              codes, params, dt, f, tq, worst)
    op[:, :] = 0.0
    q[:, :] = 0.0
    buf = np.empty(NB * K)
    cidx = np.empty((3, K), np.int64)
    pair_rows(0, n, pos, velp, omgp, rad, mass, inertia, mat, rollc, start, partner, hist, touch,
              codes, params, dt, buf, cidx, op, q, jside, worst, True)
    finish_rows(0, n, vel, omg, f, tq, op, q, mass, inertia, frozen, dt, gx, gy, gz, viscous_kg_s)
    return 0


@jit_parallel
def forces_parallel(pt, nb, wl, md, dt, gx, gy, gz, viscous_kg_s, worst):
    """forces_serial with prange over blocks of rows; bit-identical for any thread count."""
    pos, vel, omg, f, tq, rad, mass, inertia, mat, rollc, frozen, _x0, velp, omgp = pt
    start, partner, hist, touch, jside, rstart, rentry, op, q = nb
    wkind, wmat, wgeom, whist, wtouch = wl
    codes, params = md
    n = f.shape[0]
    nblocks = (n + BLOCK - 1) // BLOCK
    for b in prange(nblocks):
        i0, i1 = b * BLOCK, min(n, (b + 1) * BLOCK)
        wall_rows(i0, i1, pos, velp, omgp, rad, mass, inertia, mat, rollc, frozen, wkind, wmat, wgeom, whist, wtouch,
                  codes, params, dt, f, tq, worst)
        op[i0:i1, :] = 0.0
        buf = np.empty(NB * K)
        cidx = np.empty((3, K), np.int64)
        pair_rows(i0, i1, pos, velp, omgp, rad, mass, inertia, mat, rollc, start, partner, hist, touch,
                  codes, params, dt, buf, cidx, op, q, jside, worst, False)
    for b in prange(nblocks):
        i0, i1 = b * BLOCK, min(n, (b + 1) * BLOCK)
        gather_rows(i0, i1, touch, jside, rstart, rentry, q)
        finish_rows(i0, i1, vel, omg, f, tq, op, q, mass, inertia, frozen, dt, gx, gy, gz, viscous_kg_s)
    return 0
