"""Plain-numpy reference implementations of the jitted kernels, for the tests.

Written from the equations in the kernels' docstrings, vectorised over contacts and
without the kernels' code (stumpy's practice of a naive twin for every fast kernel).
Slow and simple: all pairs, no neighbour list, no sorting.
"""

from __future__ import annotations

import numpy as np

from .registry import (DAMP_NONE, NORMAL_HERTZ, P_CN, P_CT, P_GR, P_KN, P_KR, P_KT, P_MU, P_MUR, P_MUT,
                       ROLL_AREA, ROLL_CONSTANT, ROLL_SDS, TANG_LINEAR, TANG_MINDLIN, TWIST_CONSTANT)
from .walls import WALL_CONE, WALL_CYLINDER, WALL_PLANE, WALL_PLATE


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _rotate(n, h):
    """History projected on the plane ⟂ n and rescaled to its length."""
    p = h - _dot(h, n)[:, None] * n
    old = np.linalg.norm(h, axis=-1)
    new = np.linalg.norm(p, axis=-1)
    s = np.divide(old, new, out=np.zeros_like(old), where=new > 0)
    return p * s[:, None]


def contact_ref(code, par, dt, delta, n, v, w, rstar, mstar, ired, ri, rj, li, lj, ai, aj, hist):
    """Vectorised twin of forces.contact: arrays of K contacts; code (5,), par (NPARAM,).

    Returns F_i (K,3), T_i (K,3), T_j (K,3), new history (K,6).
    """
    cn, cd, ct, cr, cw = (int(c) for c in code)
    k = len(delta)
    a = np.sqrt(rstar * delta)
    if cn == NORMAL_HERTZ:
        fne = 4.0 / 3.0 * par[P_KN] * np.sqrt(rstar) * delta**1.5
        sn = 2.0 * par[P_KN] * a
    else:
        fne = par[P_KN] * delta
        sn = np.full(k, par[P_KN])
    vn = _dot(v, n)
    eta_n = np.zeros(k) if cd == DAMP_NONE else par[P_CN] * np.sqrt(sn * mstar)
    f = -(fne - eta_n * vn)[:, None] * n
    ti = np.zeros((k, 3))
    tj = np.zeros((k, 3))
    h = np.array(hist, dtype=float, copy=True)
    if ct in (TANG_MINDLIN, TANG_LINEAR):
        st = 8.0 * par[P_KT] * a if ct == TANG_MINDLIN else np.full(k, par[P_KT])
        vt = v - vn[:, None] * n
        eta_t = np.zeros(k) if cd == DAMP_NONE else par[P_CT] * np.sqrt(st * mstar)
        xi = _rotate(n, h[:, 0:3]) + vt * dt
        ft = st[:, None] * xi + eta_t[:, None] * vt
        mag = np.linalg.norm(ft, axis=-1)
        cap = par[P_MU] * fne
        slip = mag > cap
        scale = np.where(slip, np.divide(cap, mag, out=np.zeros_like(mag), where=mag > 0), 1.0)
        ft = ft * scale[:, None]
        xi = np.where(slip[:, None], (ft - eta_t[:, None] * vt) / st[:, None], xi)
        h[:, 0:3] = xi
        f = f + ft
        c = np.cross(n, ft)
        ti += li[:, None] * c
        tj += lj[:, None] * c
    if cr == ROLL_SDS:
        vr = rstar[:, None] * np.cross(w, n)
        xr = _rotate(n, h[:, 3:6]) + vr * dt
        fr = -par[P_KR] * xr - par[P_GR] * vr
        mag = np.linalg.norm(fr, axis=-1)
        cap = par[P_MUR] * fne
        slip = mag > cap
        scale = np.where(slip, np.divide(cap, mag, out=np.zeros_like(mag), where=mag > 0), 1.0)
        fr = fr * scale[:, None]
        xr = np.where(slip[:, None], -(fr + par[P_GR] * vr) / par[P_KR], xr)
        h[:, 3:6] = xr
        tr = rstar[:, None] * np.cross(n, fr)
        ti += tr
        tj -= tr
    elif cr in (ROLL_CONSTANT, ROLL_AREA):
        wt = w - _dot(w, n)[:, None] * n
        wm = np.linalg.norm(wt, axis=-1)
        u = np.divide(wt, wm[:, None], out=np.zeros_like(wt), where=wm[:, None] > 0)
        if cr == ROLL_CONSTANT:
            mi, mj = par[P_MUR] * ri * fne, par[P_MUR] * rj * fne
        else:
            mi, mj = 0.375 * ai * a * fne, 0.375 * aj * a * fne
        lim = ired * wm / dt if dt > 0 else np.full(k, np.inf)
        ti += -np.minimum(mi, lim)[:, None] * u
        tj += np.minimum(mj, lim)[:, None] * u
        h[:, 3:6] = 0.0
    else:
        h[:, 3:6] = 0.0
    if cw == TWIST_CONSTANT:
        # a couple −min(μ_tw·(R_i + R_j)/2·F_ne, I_red·|ω_n|/Δt)·sign(ω_n)·n on i, its opposite on j
        wn = _dot(w, n)
        lim = ired * np.abs(wn) / dt if dt > 0 else np.full(k, np.inf)
        tw = -(np.minimum(par[P_MUT] * 0.5 * (ri + rj) * fne, lim) * np.sign(wn))[:, None] * n
        ti += tw
        tj -= tw
    return f, ti, tj, h


def plate_ref(g, x, radius):
    """Twin of the plate branch of walls.wall_geometry, by brute force.

    The nearest point of the rectangle is found as the best of its interior projection
    (when the foot of the perpendicular lies inside), its four edges (segment projections)
    and its corners, not by clamping: an independent statement of the same distance.
    """
    c, u, w = g[0:3], g[3:6], g[6:9]
    hu, hw = g[18], g[19]
    m = np.cross(u, w)
    p = x - c
    s = p @ m
    a, b = p @ u, p @ w
    cand = []
    inside = (np.abs(a) <= hu) & (np.abs(b) <= hw)
    foot = c + a[:, None] * u + b[:, None] * w
    cand.append(np.where(inside[:, None], foot, np.nan))
    corners = [c + su * hu * u + sw * hw * w for su in (-1, 1) for sw in (-1, 1)]
    for e0, e1 in ((0, 1), (2, 3), (0, 2), (1, 3)):
        q0, q1 = corners[e0], corners[e1]
        seg = q1 - q0
        t = np.clip((x - q0) @ seg / (seg @ seg), 0.0, 1.0)
        cand.append(q0 + t[:, None] * seg)
    cand = np.stack(cand)                                   # (5, K, 3)
    dist = np.linalg.norm(x[None] - cand, axis=-1)
    dist = np.where(np.isnan(dist), np.inf, dist)
    best = np.argmin(dist, axis=0)
    q = cand[best, np.arange(len(x))]
    d = dist[best, np.arange(len(x))]
    diff = q - x
    n = np.where(d[:, None] > 0, diff / np.where(d > 0, d, 1.0)[:, None],
                 np.where(s[:, None] < 0, m, -m))
    delta = radius - d
    if g[20] > 0:                                           # one-sided
        delta = np.where((s < 0) & (delta > 0), -1.0, delta)
    omega = g[12:15]
    vel = g[9:12] + np.cross(omega, q - g[15:18])
    return delta, n, vel, np.tile(omega, (len(x), 1))


def wall_ref(kind, g, x, radius):
    """Vectorised twin of walls.wall_geometry: (δ, n, wall velocity at contact, Ω vector)."""
    k = len(x)
    if kind == WALL_PLANE:
        nrm = g[3:6]
        d = (x - g[0:3]) @ nrm
        return radius - d, np.tile(-nrm, (k, 1)), np.tile(g[9:12], (k, 1)), np.zeros((k, 3))
    if kind == WALL_PLATE:
        return plate_ref(g, x, radius)
    rel = x[:, :2] - g[0:2]
    r = np.linalg.norm(rel, axis=-1)
    er = np.where(r[:, None] > 0, rel / np.where(r > 0, r, 1.0)[:, None], np.array([1.0, 0.0]))
    if kind == WALL_CYLINDER:
        inside = g[5] > 0
        d = g[2] - r if inside else r - g[2]
        sgn = 1.0 if inside else -1.0
        n = np.column_stack([sgn * er, np.zeros(k)])
        outside_z = (x[:, 2] < g[3]) | (x[:, 2] > g[4])
        d = np.where(outside_z, radius + 1.0, d)
    else:
        assert kind == WALL_CONE
        p0 = np.array([g[2], g[3]])
        p1 = np.array([g[4], g[5]])
        q = np.column_stack([r, x[:, 2]])
        seg = p1 - p0
        t = np.clip((q - p0) @ seg / (seg @ seg), 0.0, 1.0)
        diff = q - (p0 + t[:, None] * seg)
        d = np.linalg.norm(diff, axis=-1)
        n = -np.column_stack([diff[:, 0:1] * er, diff[:, 1]]) / np.where(d > 0, d, 1.0)[:, None]
    c = x + (d[:, None] * n)
    om = g[12]
    vel = np.tile(g[9:12], (k, 1)).astype(float)
    vel[:, 0] -= om * (c[:, 1] - g[1])
    vel[:, 1] += om * (c[:, 0] - g[0])
    return radius - d, n, vel, np.column_stack([np.zeros(k), np.zeros(k), np.full(k, om)])


def all_forces_ref(pos, vel, omg, rad, mass, inertia, mat, rollc, pid, codes, params, dt,
                   pair_hist: dict, walls=None, wall_hist: dict | None = None):
    """Forces and torques of every particle by brute force over all pairs (owner = lower pid).

    pair_hist {(pid_i, pid_j): (6,)} and wall_hist {(pid, w): (6,)} are updated in place.
    walls = (kind, material, geometry) arrays as from walls.pack_walls.
    """
    n = len(pos)
    f = np.zeros((n, 3))
    t = np.zeros((n, 3))
    for i in range(n):
        for j in range(n):
            if pid[j] <= pid[i]:
                continue
            d = pos[j] - pos[i]
            r = np.linalg.norm(d)
            delta = rad[i] + rad[j] - r
            key = (int(pid[i]), int(pid[j]))
            if delta <= 0:
                pair_hist.pop(key, None)
                continue
            nn = d / r
            li, lj = rad[i] - delta / 2, rad[j] - delta / 2
            v = vel[j] - vel[i] - np.cross(li * omg[i] + lj * omg[j], nn)
            hist = pair_hist.get(key, np.zeros(6))
            fi, ti, tj, h = contact_ref(codes[mat[i], mat[j]], params[mat[i], mat[j]], dt, np.array([delta]),
                                        nn[None], v[None], (omg[i] - omg[j])[None],
                                        np.array([rad[i] * rad[j] / (rad[i] + rad[j])]),
                                        np.array([mass[i] * mass[j] / (mass[i] + mass[j])]),
                                        np.array([1.0 / (1.0 / inertia[i] + 1.0 / inertia[j])]),
                                        np.array([rad[i]]), np.array([rad[j]]), np.array([li]), np.array([lj]),
                                        np.array([rollc[i]]), np.array([rollc[j]]), hist[None])
            pair_hist[key] = h[0]
            f[i] += fi[0]
            f[j] -= fi[0]
            t[i] += ti[0]
            t[j] += tj[0]
    if walls is not None:
        kind, wmat, geom = walls
        for w in range(len(kind)):
            delta, nn, uw, om = wall_ref(kind[w], geom[w], pos, rad)
            for i in np.nonzero(delta > 0)[0]:
                key = (int(pid[i]), w)
                li = rad[i] - delta[i]
                v = uw[i] - vel[i] - np.cross(li * omg[i], nn[i])
                hist = wall_hist.get(key, np.zeros(6))
                fi, ti, _tj, h = contact_ref(codes[mat[i], wmat[w]], params[mat[i], wmat[w]], dt,
                                             delta[i:i + 1], nn[i:i + 1], v[None],
                                             (omg[i] - om[i])[None],
                                             rad[i:i + 1], mass[i:i + 1], inertia[i:i + 1], rad[i:i + 1],
                                             rad[i:i + 1], np.array([li]), np.array([0.0]), rollc[i:i + 1],
                                             np.array([0.0]), hist[None])
                wall_hist[key] = h[0]
                f[i] += fi[0]
                t[i] += ti[0]
            for i in np.nonzero(delta <= 0)[0]:
                wall_hist.pop((int(pid[i]), w), None)
    return f, t


def neighbour_pairs_ref(pos, rad, pid, frozen, skin_m):
    """All pairs (pid_i, pid_j), pid_i < pid_j, within R_i + R_j + skin, frozen–frozen left out."""
    out = set()
    n = len(pos)
    for i in range(n):
        d = np.linalg.norm(pos - pos[i], axis=-1)
        for j in np.nonzero(d < rad + rad[i] + skin_m)[0]:
            if pid[j] > pid[i] and not (frozen[i] and frozen[j]):
                out.add((int(pid[i]), int(pid[j])))
    return out
