"""Pair contacts in chunks: gather, vectorised contact law, scatter (used by forces.py).

The rows of the half list are swept in slot order; touching pairs are copied into a
chunk of K contacts of one material pair, stored as a structure of arrays in a flat
buffer (``buf[field·K + c]``, a layout LLVM can prove free of aliasing, which it cannot
for many separate arrays), the contact law of forces.contact runs over the chunk in one
branch-free loop per part (normal, tangential, rolling; the model functions are written
branch-free for this) that LLVM vectorises (AVX2 vsqrtpd/vdivpd), and the results are
scattered back in chunk order: the history, the owner's sum P_i, and the partner's share
(straight into Q_j, or into the entry's jside slot for the prange variant).  A chunk is
flushed when full or when the material pair changes, so the sums keep the row order
whatever the chunk boundaries (serial and parallel bit-identical).
"""

from __future__ import annotations

import math

from ._jit import jit, jit_inline
from .contact_normal import damping_coefficient, normal_elastic
from .contact_rolling import rolling_constant, rolling_sds
from .contact_twisting import twisting_torque
from .contact_tangential import tangential_force, tangential_stiffness
from .registry import (DAMP_NONE, P_CN, P_CT, P_CTN, P_GR, P_KN, P_KR, P_KT, P_MU, P_MUR, P_MUT, ROLL_AREA,
                       ROLL_CONSTANT, ROLL_SDS, TANG_NONE, TWIST_CONSTANT)

K = 128  # contacts per chunk: the chunk buffer (NB·K doubles, 50 kB) stays in L1/L2
# rows of the chunk buffer: inputs, then scratch, then outputs (history is updated in place)
(B_DX, B_DY, B_DZ, B_RSUM, B_RI, B_RJ, B_RSTAR, B_MSTAR, B_DVX, B_DVY, B_DVZ,
 B_WIX, B_WIY, B_WIZ, B_WJX, B_WJY, B_WJZ, B_H0, B_H1, B_H2, B_H3, B_H4, B_H5,
 B_AI, B_AJ, B_II, B_IJ,
 B_NX, B_NY, B_NZ, B_A, B_FNE, B_SQ, B_VTX, B_VTY, B_VTZ, B_LI, B_LJ,
 B_FX, B_FY, B_FZ, B_TIX, B_TIY, B_TIZ, B_TJX, B_TJY, B_TJZ, B_RATIO) = range(48)
NB = 48


@jit_inline
def chunk_math(k, buf, cn, cd, ct, cr, cw, kn, kt, c_n, c_t, mu, mu_r, k_r, g_r, c_tn, mu_tw, dt):
    """The contact law of ``contact`` over k contacts of one material pair in ``buf``.

    One loop per part (normal, tangential, rolling, twisting), each free of data-dependent branches
    so that it vectorises; the model codes are the same for the whole chunk.
    """
    damped = cd != DAMP_NONE
    for c in range(k):
        dx, dy, dz = buf[B_DX * K + c], buf[B_DY * K + c], buf[B_DZ * K + c]
        r = math.sqrt(dx * dx + dy * dy + dz * dz)
        inv_r = 1.0 / r
        nx, ny, nz = dx * inv_r, dy * inv_r, dz * inv_r
        delta = buf[B_RSUM * K + c] - r
        ri, rj = buf[B_RI * K + c], buf[B_RJ * K + c]
        li = ri - 0.5 * delta
        lj = rj - 0.5 * delta
        sx = li * buf[B_WIX * K + c] + lj * buf[B_WJX * K + c]
        sy = li * buf[B_WIY * K + c] + lj * buf[B_WJY * K + c]
        sz = li * buf[B_WIZ * K + c] + lj * buf[B_WJZ * K + c]
        vx = buf[B_DVX * K + c] - (sy * nz - sz * ny)
        vy = buf[B_DVY * K + c] - (sz * nx - sx * nz)
        vz = buf[B_DVZ * K + c] - (sx * ny - sy * nx)
        fne, sn, a = normal_elastic(cn, delta, buf[B_RSTAR * K + c], kn)
        sq = math.sqrt(sn * buf[B_MSTAR * K + c]) if damped else 0.0
        vn = vx * nx + vy * ny + vz * nz
        fn = fne - c_n * sq * vn
        buf[B_NX * K + c], buf[B_NY * K + c], buf[B_NZ * K + c] = nx, ny, nz
        buf[B_A * K + c], buf[B_FNE * K + c], buf[B_SQ * K + c] = a, fne, sq
        buf[B_VTX * K + c], buf[B_VTY * K + c], buf[B_VTZ * K + c] = vx - vn * nx, vy - vn * ny, vz - vn * nz
        buf[B_LI * K + c], buf[B_LJ * K + c] = li, lj
        buf[B_FX * K + c], buf[B_FY * K + c], buf[B_FZ * K + c] = -fn * nx, -fn * ny, -fn * nz
        buf[B_TIX * K + c], buf[B_TIY * K + c], buf[B_TIZ * K + c] = 0.0, 0.0, 0.0
        buf[B_TJX * K + c], buf[B_TJY * K + c], buf[B_TJZ * K + c] = 0.0, 0.0, 0.0
        buf[B_RATIO * K + c] = delta / min(ri, rj)
    if ct != TANG_NONE:
        proportional = c_tn >= 0.0
        for c in range(k):
            nx, ny, nz = buf[B_NX * K + c], buf[B_NY * K + c], buf[B_NZ * K + c]
            vtx, vty, vtz = buf[B_VTX * K + c], buf[B_VTY * K + c], buf[B_VTZ * K + c]
            st = tangential_stiffness(ct, kt, buf[B_A * K + c])
            if proportional:
                eta_t = c_tn * buf[B_SQ * K + c]
            else:
                eta_t = damping_coefficient(cd, c_t, st, buf[B_MSTAR * K + c])
            ftx, fty, ftz, h0, h1, h2 = tangential_force(
                st, eta_t, mu * buf[B_FNE * K + c], nx, ny, nz, vtx, vty, vtz,
                buf[B_H0 * K + c], buf[B_H1 * K + c], buf[B_H2 * K + c], dt)
            buf[B_H0 * K + c], buf[B_H1 * K + c], buf[B_H2 * K + c] = h0, h1, h2
            buf[B_FX * K + c] += ftx
            buf[B_FY * K + c] += fty
            buf[B_FZ * K + c] += ftz
            cx = ny * ftz - nz * fty
            cy = nz * ftx - nx * ftz
            cz = nx * fty - ny * ftx
            li, lj = buf[B_LI * K + c], buf[B_LJ * K + c]
            buf[B_TIX * K + c], buf[B_TIY * K + c], buf[B_TIZ * K + c] = li * cx, li * cy, li * cz
            buf[B_TJX * K + c], buf[B_TJY * K + c], buf[B_TJZ * K + c] = lj * cx, lj * cy, lj * cz
    if cr == ROLL_SDS:
        for c in range(k):
            tx, ty, tz, h3, h4, h5 = rolling_sds(
                mu_r, k_r, g_r, buf[B_FNE * K + c], buf[B_RSTAR * K + c],
                buf[B_NX * K + c], buf[B_NY * K + c], buf[B_NZ * K + c],
                buf[B_WIX * K + c] - buf[B_WJX * K + c], buf[B_WIY * K + c] - buf[B_WJY * K + c],
                buf[B_WIZ * K + c] - buf[B_WJZ * K + c],
                buf[B_H3 * K + c], buf[B_H4 * K + c], buf[B_H5 * K + c], dt)
            buf[B_H3 * K + c], buf[B_H4 * K + c], buf[B_H5 * K + c] = h3, h4, h5
            buf[B_TIX * K + c] += tx
            buf[B_TIY * K + c] += ty
            buf[B_TIZ * K + c] += tz
            buf[B_TJX * K + c] -= tx
            buf[B_TJY * K + c] -= ty
            buf[B_TJZ * K + c] -= tz
    elif cr == ROLL_CONSTANT or cr == ROLL_AREA:
        for c in range(k):
            fne = buf[B_FNE * K + c]
            if cr == ROLL_CONSTANT:
                mi = mu_r * buf[B_RI * K + c] * fne
                mj = mu_r * buf[B_RJ * K + c] * fne
            else:
                mi = 0.375 * buf[B_AI * K + c] * buf[B_A * K + c] * fne
                mj = 0.375 * buf[B_AJ * K + c] * buf[B_A * K + c] * fne
            tix, tiy, tiz, tjx, tjy, tjz = rolling_constant(
                mi, mj, buf[B_II * K + c], buf[B_IJ * K + c],
                buf[B_NX * K + c], buf[B_NY * K + c], buf[B_NZ * K + c],
                buf[B_WIX * K + c] - buf[B_WJX * K + c], buf[B_WIY * K + c] - buf[B_WJY * K + c],
                buf[B_WIZ * K + c] - buf[B_WJZ * K + c], dt)
            buf[B_TIX * K + c] += tix
            buf[B_TIY * K + c] += tiy
            buf[B_TIZ * K + c] += tiz
            buf[B_TJX * K + c] += tjx
            buf[B_TJY * K + c] += tjy
            buf[B_TJZ * K + c] += tjz
    if cw == TWIST_CONSTANT:
        for c in range(k):
            qx, qy, qz = twisting_torque(
                cw, mu_tw, buf[B_FNE * K + c], buf[B_RI * K + c], buf[B_RJ * K + c],
                buf[B_II * K + c], buf[B_IJ * K + c],
                buf[B_NX * K + c], buf[B_NY * K + c], buf[B_NZ * K + c],
                buf[B_WIX * K + c] - buf[B_WJX * K + c], buf[B_WIY * K + c] - buf[B_WJY * K + c],
                buf[B_WIZ * K + c] - buf[B_WJZ * K + c], dt)
            buf[B_TIX * K + c] += qx
            buf[B_TIY * K + c] += qy
            buf[B_TIZ * K + c] += qz
            buf[B_TJX * K + c] -= qx
            buf[B_TJY * K + c] -= qy
            buf[B_TJZ * K + c] -= qz


@jit
def flush(k, buf, cidx, ma, mb, codes, params, dt, hist, op, q, jside, worst, scatter):
    """Evaluate a chunk and scatter it, in chunk order: history, own sums P_i, partner sums."""
    chunk_math(k, buf, codes[ma, mb, 0], codes[ma, mb, 1], codes[ma, mb, 2], codes[ma, mb, 3], codes[ma, mb, 4],
               params[ma, mb, P_KN], params[ma, mb, P_KT], params[ma, mb, P_CN], params[ma, mb, P_CT],
               params[ma, mb, P_MU], params[ma, mb, P_MUR], params[ma, mb, P_KR], params[ma, mb, P_GR],
               params[ma, mb, P_CTN], params[ma, mb, P_MUT], dt)
    for c in range(k):
        e, i, j = cidx[0, c], cidx[1, c], cidx[2, c]
        for h in range(6):
            hist[e, h] = buf[(B_H0 + h) * K + c]
        fx, fy, fz = buf[B_FX * K + c], buf[B_FY * K + c], buf[B_FZ * K + c]
        op[i, 0] += fx
        op[i, 1] += fy
        op[i, 2] += fz
        op[i, 3] += buf[B_TIX * K + c]
        op[i, 4] += buf[B_TIY * K + c]
        op[i, 5] += buf[B_TIZ * K + c]
        if scatter:
            q[j, 0] += -fx
            q[j, 1] += -fy
            q[j, 2] += -fz
            q[j, 3] += buf[B_TJX * K + c]
            q[j, 4] += buf[B_TJY * K + c]
            q[j, 5] += buf[B_TJZ * K + c]
        else:
            jside[e, 0] = -fx
            jside[e, 1] = -fy
            jside[e, 2] = -fz
            jside[e, 3] = buf[B_TJX * K + c]
            jside[e, 4] = buf[B_TJY * K + c]
            jside[e, 5] = buf[B_TJZ * K + c]
        worst[i] = max(worst[i], buf[B_RATIO * K + c])


@jit
def pair_rows(i0, i1, pos, vel, omg, rad, mass, inertia, mat, rollc, start, partner, hist, touch,
              codes, params, dt, buf, cidx, op, q, jside, worst, scatter):
    """Sweep rows i0..i1: reset lost contacts, gather touching pairs into chunks, flush them.

    ``vel``, ``omg`` are the velocities the dashpots see (the predicted v*, ω* of
    integrate.py).  A chunk is flushed when full or when the material pair changes.
    """
    nm = codes.shape[0]
    k = 0
    cur = -1
    for i in range(i0, i1):
        xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
        ri, mi, mati = rad[i], mass[i], mat[i]
        for e in range(start[i], start[i + 1]):
            j = partner[e]
            dx = pos[j, 0] - xi
            dy = pos[j, 1] - yi
            dz = pos[j, 2] - zi
            rj = rad[j]
            rsum = ri + rj
            if dx * dx + dy * dy + dz * dz >= rsum * rsum:
                if touch[e]:
                    for h in range(6):
                        hist[e, h] = 0.0
                    touch[e] = 0
                continue
            touch[e] = 1
            matj = mat[j]
            pair = mati * nm + matj
            if k == K or (k > 0 and pair != cur):
                flush(k, buf, cidx, cur // nm, cur % nm, codes, params, dt, hist, op, q, jside, worst, scatter)
                k = 0
            cur = pair
            mj = mass[j]
            buf[B_DX * K + k], buf[B_DY * K + k], buf[B_DZ * K + k] = dx, dy, dz
            buf[B_RSUM * K + k], buf[B_RI * K + k], buf[B_RJ * K + k] = rsum, ri, rj
            buf[B_RSTAR * K + k] = ri * rj / rsum
            buf[B_MSTAR * K + k] = mi * mj / (mi + mj)
            buf[B_DVX * K + k] = vel[j, 0] - vel[i, 0]
            buf[B_DVY * K + k] = vel[j, 1] - vel[i, 1]
            buf[B_DVZ * K + k] = vel[j, 2] - vel[i, 2]
            buf[B_WIX * K + k], buf[B_WIY * K + k], buf[B_WIZ * K + k] = omg[i, 0], omg[i, 1], omg[i, 2]
            buf[B_WJX * K + k], buf[B_WJY * K + k], buf[B_WJZ * K + k] = omg[j, 0], omg[j, 1], omg[j, 2]
            for h in range(6):
                buf[(B_H0 + h) * K + k] = hist[e, h]
            buf[B_AI * K + k], buf[B_AJ * K + k] = rollc[i], rollc[j]
            buf[B_II * K + k], buf[B_IJ * K + k] = inertia[i], inertia[j]
            cidx[0, k], cidx[1, k], cidx[2, k] = e, i, j
            k += 1
    if k > 0:
        flush(k, buf, cidx, cur // nm, cur % nm, codes, params, dt, hist, op, q, jside, worst, scatter)
