"""A periodic angular sector 0 ≤ θ < Θ about the furnace axis instead of the full 360°.

The two sides of the sector (the half-planes θ = 0 and θ = Θ through the vertical axis
x = y = 0) are identified: a particle at x seen across the seam is at R·x, R the rotation
by +Θ about z,

    R = [[cos Θ, −sin Θ, 0], [sin Θ, cos Θ, 0], [0, 0, 1]].

Seam contacts.  At every neighbour-list rebuild the *seam list* holds the pairs (i, j)
for which particle i and the image R·x_j of particle j are within R_i + R_j + skin.
Only the +Θ image is used, so each physical contact across the seam is one entry: the
pair seen from j with the −Θ image of i is the same contact and is not listed (for
Θ = 180° the ±Θ images coincide and only pid_i < pid_j is listed).  Each step the
contact law (forces.contact, the same as for ordinary pairs) is evaluated between i and
the image of j, with j's velocity and angular velocity rotated by R; the force and torque
on the image are rotated back by R⁻¹ onto j.  Newton's third law holds between i and the
image, so the vertical momentum and the angular momentum about the axis are conserved
(the horizontal momentum is not, as for any rotational periodicity).  The seam forces
are added after the ordinary sums and the second half kick; since the kick is linear in
the force this equals adding them in the sum (``seam_forces`` adds Δv = (Δt/2)·F/m too).

Wrap.  Between rebuilds a particle may stray beyond a side by at most skin/2 (the list
margin covers it); at each rebuild a particle with θ < 0 is rotated by +Θ and one with
θ ≥ Θ by −Θ: position, velocity, angular velocity, their predicted values, force,
torque and its wall-contact springs are rotated.  Contact history follows the contact,
keyed by (owner pid, partner pid, image index k: the contact is between x_owner and
R^k·x_partner, its springs in the owner's frame): wrapping the owner by R^m changes k to
k + m and rotates the springs by R^m, wrapping the partner changes k to k − m; a key
with k = −1 is the same contact as (partner, owner, +1) with the springs rotated by R and
the tangential spring reversed (the rolling spring ξ_r is symmetric in the pair).

Conditions (refused otherwise):

* 0 < Θ ≤ 180° and 360°/Θ an integer (the sector tiles the furnace);
* all walls axisymmetric about the same axis: planes with a vertical normal, cylinders and
  cones on the axis, wall translation vertical only;
* the axis region is excluded: every particle centre at r ≥ r_min with
  r_min·sin(Θ/2) ≥ c and, for Θ < 180°, r_min·sin Θ ≥ c, c = 2·R_max + skin.  Then no pair
  is both an ordinary and a seam pair, nor a seam pair through both sides, and no particle
  sees its own image.  The scene puts a frictionless inner cylinder (``Cylinder(r_axis,
  inside=False)``, a wall material with μ = 0) of radius r_axis ≥ r_min at the axis; the
  full-360° reference has the same cylinder.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._jit import jit
from .forces import contact
from .registry import P_CN, P_CT, P_CTN, P_GR, P_KN, P_KR, P_KT, P_MU, P_MUR, P_MUT
from .walls import G_VEL, WALL_CONE, WALL_CYLINDER, WALL_PLANE


@jit
def seam_forces(pt, sm, md, dt, cs, sn, worst):
    """Contacts of the seam list: i against the image R·x_j; adds F, T and (Δt/2)·F/m to both.

    ``sm`` = (i slots, j slots, history (S, 6), touch (S,)); (cs, sn) = (cos Θ, sin Θ).
    """
    pos, vel, omg, f, tq, rad, mass, inertia, mat, rollc, frozen, _x0, velp, omgp = pt
    si, sj, hist, touch = sm
    codes, params = md
    h = 0.5 * dt
    for e in range(si.shape[0]):
        i = si[e]
        j = sj[e]
        xj = cs * pos[j, 0] - sn * pos[j, 1]
        yj = sn * pos[j, 0] + cs * pos[j, 1]
        dx = xj - pos[i, 0]
        dy = yj - pos[i, 1]
        dz = pos[j, 2] - pos[i, 2]
        ri = rad[i]
        rj = rad[j]
        rsum = ri + rj
        d2 = dx * dx + dy * dy + dz * dz
        if d2 >= rsum * rsum:
            if touch[e]:
                for c in range(6):
                    hist[e, c] = 0.0
                touch[e] = 0
            continue
        touch[e] = 1
        r = math.sqrt(d2)
        nx, ny, nz = dx / r, dy / r, dz / r
        delta = rsum - r
        li = ri - 0.5 * delta
        lj = rj - 0.5 * delta
        vjx = cs * velp[j, 0] - sn * velp[j, 1]
        vjy = sn * velp[j, 0] + cs * velp[j, 1]
        wjx = cs * omgp[j, 0] - sn * omgp[j, 1]
        wjy = sn * omgp[j, 0] + cs * omgp[j, 1]
        wjz = omgp[j, 2]
        wix, wiy, wiz = omgp[i, 0], omgp[i, 1], omgp[i, 2]
        sx = li * wix + lj * wjx
        sy = li * wiy + lj * wjy
        sz = li * wiz + lj * wjz
        vx = vjx - velp[i, 0] - (sy * nz - sz * ny)
        vy = vjy - velp[i, 1] - (sz * nx - sx * nz)
        vz = velp[j, 2] - velp[i, 2] - (sx * ny - sy * nx)
        ma = mat[i]
        mb = mat[j]
        mi = mass[i]
        mj = mass[j]
        (fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz, h0, h1, h2, h3, h4, h5) = contact(
            (codes[ma, mb, 0], codes[ma, mb, 1], codes[ma, mb, 2], codes[ma, mb, 3], codes[ma, mb, 4]),
            (params[ma, mb, P_KN], params[ma, mb, P_KT], params[ma, mb, P_CN], params[ma, mb, P_CT],
             params[ma, mb, P_MU], params[ma, mb, P_MUR], params[ma, mb, P_KR], params[ma, mb, P_GR],
             params[ma, mb, P_CTN], params[ma, mb, P_MUT]), dt, delta, (nx, ny, nz), (vx, vy, vz),
            (wix - wjx, wiy - wjy, wiz - wjz), ri * rj / rsum, mi * mj / (mi + mj),
            (inertia[i], inertia[j]), ri, rj, li, lj, rollc[i], rollc[j],
            (hist[e, 0], hist[e, 1], hist[e, 2], hist[e, 3], hist[e, 4], hist[e, 5]))
        hist[e, 0], hist[e, 1], hist[e, 2] = h0, h1, h2
        hist[e, 3], hist[e, 4], hist[e, 5] = h3, h4, h5
        # on the image −F, T_j; back onto j by R⁻¹
        fjx = -(cs * fx + sn * fy)
        fjy = -(-sn * fx + cs * fy)
        fjz = -fz
        tjx2 = cs * tjx + sn * tjy
        tjy2 = -sn * tjx + cs * tjy
        f[i, 0] += fx
        f[i, 1] += fy
        f[i, 2] += fz
        tq[i, 0] += tix
        tq[i, 1] += tiy
        tq[i, 2] += tiz
        f[j, 0] += fjx
        f[j, 1] += fjy
        f[j, 2] += fjz
        tq[j, 0] += tjx2
        tq[j, 1] += tjy2
        tq[j, 2] += tjz
        if not frozen[i]:
            a = h / mi
            b = h / inertia[i]
            vel[i, 0] += a * fx
            vel[i, 1] += a * fy
            vel[i, 2] += a * fz
            omg[i, 0] += b * tix
            omg[i, 1] += b * tiy
            omg[i, 2] += b * tiz
        if not frozen[j]:
            a = h / mj
            b = h / inertia[j]
            vel[j, 0] += a * fjx
            vel[j, 1] += a * fjy
            vel[j, 2] += a * fjz
            omg[j, 0] += b * tjx2
            omg[j, 1] += b * tjy2
            omg[j, 2] += b * tjz
        ratio = delta / min(ri, rj)
        worst[i] = max(worst[i], ratio)
        worst[j] = max(worst[j], ratio)
    return 0


def seam_forces_ref(pos, vel, omg, rad, mass, inertia, mat, rollc, si, sj, hist, codes, params, dt, theta_rad):
    """Plain-numpy twin of ``seam_forces`` (forces and torques only, no kick): each entry is
    an ordinary pair (i, image of j) of reference.contact_ref, the image's share rotated back."""
    from .reference import contact_ref

    c, s = math.cos(theta_rad), math.sin(theta_rad)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    n = len(pos)
    f = np.zeros((n, 3))
    t = np.zeros((n, 3))
    new_hist = hist.copy()
    for e, (i, j) in enumerate(zip(si, sj)):
        xj, vj, wj = rot @ pos[j], rot @ vel[j], rot @ omg[j]
        d = xj - pos[i]
        r = np.linalg.norm(d)
        delta = rad[i] + rad[j] - r
        if delta <= 0:
            new_hist[e] = 0.0
            continue
        nn = d / r
        li, lj = rad[i] - delta / 2, rad[j] - delta / 2
        v = vj - vel[i] - np.cross(li * omg[i] + lj * wj, nn)
        fi, ti, tj, h = contact_ref(codes[mat[i], mat[j]], params[mat[i], mat[j]], dt, np.array([delta]),
                                    nn[None], v[None], (omg[i] - wj)[None],
                                    np.array([rad[i] * rad[j] / (rad[i] + rad[j])]),
                                    np.array([mass[i] * mass[j] / (mass[i] + mass[j])]),
                                    np.array([1.0 / (1.0 / inertia[i] + 1.0 / inertia[j])]),
                                    np.array([rad[i]]), np.array([rad[j]]), np.array([li]), np.array([lj]),
                                    np.array([rollc[i]]), np.array([rollc[j]]), hist[e][None])
        new_hist[e] = h[0]
        f[i] += fi[0]
        t[i] += ti[0]
        f[j] -= rot.T @ fi[0]
        t[j] += rot.T @ tj[0]
    return f, t, new_hist


def _rotate_xy(a: np.ndarray, ang: np.ndarray) -> None:
    """Rotate the x, y components of the rows of ``a`` (…, 3) by the angles ``ang`` in place."""
    c, s = np.cos(ang), np.sin(ang)
    x = a[..., 0].copy()
    a[..., 0] = c * x - s * a[..., 1]
    a[..., 1] = s * x + c * a[..., 1]


@dataclass
class SeamList:
    i: np.ndarray       # (S,) int32 slots (real particle)
    j: np.ndarray       # (S,) int32 slots (particle whose +Θ image is used)
    hist: np.ndarray    # (S, 6) springs in i's frame
    touch: np.ndarray   # (S,) uint8

    def as_tuple(self):
        return (self.i, self.j, self.hist, self.touch)

    @classmethod
    def empty(cls) -> "SeamList":
        return cls(np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros((0, 6)), np.zeros(0, np.uint8))


class Sector:
    """A periodic sector of ``theta_deg`` about the z axis (module docstring)."""

    def __init__(self, theta_deg: float):
        t = float(theta_deg)
        if not 0.0 < t <= 180.0:
            raise ValueError(f"sector_deg = {theta_deg} must be in (0, 180] for a periodic sector")
        nsec = 360.0 / t
        if abs(nsec - round(nsec)) > 1e-9:
            raise ValueError(f"sector_deg = {theta_deg}: 360/sector_deg = {nsec:.6g} must be an integer")
        self.theta_deg = t
        self.n_sectors = int(round(nsec))
        self.theta_rad = math.radians(t)
        self.cos = math.cos(self.theta_rad)
        self.sin = math.sin(self.theta_rad)
        self.wraps = 0

    # ---- conditions ---------------------------------------------------------------------
    def r_min_m(self, cutoff_m: float) -> float:
        """Smallest allowed centre radius for a contact cut-off c (module docstring)."""
        s = math.sin(0.5 * self.theta_rad)
        if self.n_sectors > 2:
            s = min(s, math.sin(self.theta_rad))
        return cutoff_m / s

    def check_walls(self, walls, kinds, geoms) -> None:
        for w, (k, g) in enumerate(zip(kinds, geoms)):
            vel = g[G_VEL:G_VEL + 3]
            if vel[0] != 0.0 or vel[1] != 0.0:
                raise ValueError(f"sector: wall {w} ({walls[w]!r}) translates horizontally; a periodic sector "
                                 "needs walls symmetric about the axis")
            if k == WALL_PLANE:
                if g[3] != 0.0 or g[4] != 0.0:
                    raise ValueError(f"sector: plane wall {w} is not horizontal; a periodic sector needs walls "
                                     "symmetric about the axis")
            elif k in (WALL_CYLINDER, WALL_CONE):
                if g[0] != 0.0 or g[1] != 0.0:
                    raise ValueError(f"sector: wall {w} is not on the furnace axis (axis_xy_m must be (0, 0))")
            else:
                raise ValueError(f"sector: wall {w} ({walls[w]!r}) is of a kind the periodic sector does not know")

    # ---- rebuild ------------------------------------------------------------------------
    def _key(self, own, par, k, npid):
        return (own.astype(np.int64) * npid + par.astype(np.int64)) * 4 + (k.astype(np.int64) + 1)

    def before_rebuild(self, eng):
        """Gather the touching contacts by pid, wrap the particles into [0, Θ), transform keys."""
        p = eng.particles
        npid = max(int(eng.next_pid), 1)
        own, par, ks, hs = [], [], [], []
        nl = eng.nlist
        if nl is not None and len(nl.partner):
            lp = eng._list_pid
            rows = np.repeat(np.arange(len(nl.start) - 1), np.diff(nl.start))
            t = nl.touch.astype(bool)
            own.append(lp[rows[t]])
            par.append(lp[nl.partner[t]])
            ks.append(np.zeros(int(t.sum()), np.int64))
            hs.append(nl.hist[t])
        sl = getattr(eng, "seam", None)
        if sl is not None and len(sl.i):
            t = sl.touch.astype(bool)
            lp = eng._seam_pid
            own.append(lp[0][t])
            par.append(lp[1][t])
            ks.append(np.ones(int(t.sum()), np.int64))
            hs.append(sl.hist[t])
        if own:
            own = np.concatenate(own)
            par = np.concatenate(par)
            k = np.concatenate(ks)
            h = np.concatenate(hs).copy()
        else:
            own = par = k = np.zeros(0, np.int64)
            h = np.zeros((0, 6))
        # wrap
        n = len(p)
        m = np.zeros(n, np.int64)
        if n:
            th = np.arctan2(p.position_m[:, 1], p.position_m[:, 0])
            m = -np.floor(th / self.theta_rad).astype(np.int64)
            m[(th >= 0.0) & (th < self.theta_rad)] = 0
        moved = np.nonzero(m)[0]
        if len(moved):
            ang = m[moved] * self.theta_rad
            for a in (p.position_m, p.velocity_m_s, p.omega_rad_s, p.velocity_pred_m_s, p.omega_pred_rad_s,
                      p.force_n, p.torque_n_m):
                sub = a[moved]
                _rotate_xy(sub, ang)
                a[moved] = sub
            nw = len(eng.walls)
            if nw:
                wh = eng.wall_hist.reshape(n, nw, 6)
                for off in (0, 3):
                    sub = wh[moved, :, off:off + 3]
                    _rotate_xy(sub, np.repeat(ang[:, None], nw, axis=1))
                    wh[moved, :, off:off + 3] = sub
            self.wraps += len(moved)
            # contact keys follow the wrap
            mp = np.zeros(npid, np.int64)
            mp[p.pid[moved]] = m[moved]
            mo = mp[own] if len(own) else np.zeros(0, np.int64)
            mq = mp[par] if len(par) else np.zeros(0, np.int64)
            if len(own):
                rot = mo != 0
                if rot.any():
                    for off in (0, 3):
                        sub = h[rot, off:off + 3]
                        _rotate_xy(sub, mo[rot] * self.theta_rad)
                        h[rot, off:off + 3] = sub
                k = k + mo - mq
        return self._canonical(own, par, k, h, npid)

    def _canonical(self, own, par, k, h, npid):
        """Keys in the form the lists use: k = 0 with own < par, k = +1 (own < par for Θ = 180°)."""
        nsec = self.n_sectors
        k = np.mod(k + 1, nsec) - 1 if nsec > 2 else np.mod(k, 2)   # k ∈ {−1, 0, 1, …}; for Θ = 180°: {0, 1}
        keep = (k >= -1) & (k <= 1)
        own, par, k, h = own[keep], par[keep], k[keep], h[keep]
        swap = ((k == 0) & (own > par)) | (k == -1) | ((k == 1) & (nsec == 2) & (own > par))
        if swap.any():
            # (o, p, −1) ≡ (p, o, +1): rotate by R; (o, p, +1) ≡ (p, o, −1) ≡ (p, o, +1) for Θ = 180°
            rot = swap & (k != 0)
            for off in (0, 3):
                sub = h[rot, off:off + 3]
                _rotate_xy(sub, np.full(int(rot.sum()), self.theta_rad))
                h[rot, off:off + 3] = sub
            h[swap, 0:3] *= -1.0
            own2 = np.where(swap, par, own)
            par = np.where(swap, own, par)
            own = own2
            k = np.where(k == -1, 1, k)
        key = self._key(own, par, k, npid)
        order = np.argsort(key, kind="stable")
        return key[order], h[order], npid

    def after_rebuild(self, eng, old) -> None:
        """Build the seam list and give both lists the history of their contacts by key."""
        from scipy.spatial import cKDTree

        key_old, h_old, npid = old
        p = eng.particles
        n = len(p)
        cut = 2.0 * float(p.radius_m.max()) + eng.skin_m if n else 0.0
        if n:
            r = np.hypot(p.position_m[:, 0], p.position_m[:, 1])
            need = self.r_min_m(cut)
            if r.min() < need * (1.0 - 1e-9):
                k = int(np.argmin(r))
                raise ValueError(
                    f"sector {self.theta_deg}°: particle pid {int(p.pid[k])} is at r = {r[k]:.4g} m from the axis; "
                    f"a periodic sector needs every centre at r >= {need:.4g} m (c = 2·R_max + skin = {cut:.4g} m, "
                    "r·sin(Θ/2) >= c and r·sin Θ >= c): put an inner cylinder on the axis")
        nl = eng.nlist
        # ordinary list: history by key (replaces the pid carry-over, identical where no particle wrapped)
        if len(nl.partner):
            rows = np.repeat(np.arange(n), np.diff(nl.start))
            key = self._key(p.pid[rows], p.pid[nl.partner], np.zeros(len(rows), np.int64), npid)
            self._assign(key, key_old, h_old, nl.hist, nl.touch)
        # seam list
        si = sj = np.zeros(0, np.int64)
        if n:
            th = np.arctan2(p.position_m[:, 1], p.position_m[:, 0])
            d0 = np.where(th <= 0.5 * np.pi, r * np.sin(np.clip(th, 0.0, None)), r)
            phi = self.theta_rad - th
            d1 = np.where(phi <= 0.5 * np.pi, r * np.sin(np.clip(phi, 0.0, None)), r)
            a = np.nonzero(d0 < cut)[0]     # their +Θ images lie beyond side Θ
            b = np.nonzero(d1 < cut)[0]
            if self.n_sectors == 2:         # Θ = 180°: R = R⁻¹, a seam pair may face either way
                a = b = np.nonzero((d0 < cut) | (d1 < cut))[0]
            if len(a) and len(b):
                img = p.position_m[a].copy()
                _rotate_xy(img, np.full(len(a), self.theta_rad))
                tree = cKDTree(p.position_m[b])
                hits = tree.query_ball_point(img, cut)
                cnt = np.array([len(x) for x in hits], np.int64)
                if cnt.sum():
                    sj = np.repeat(a, cnt)
                    si = b[np.concatenate([np.asarray(x, np.int64) for x in hits if len(x)])]
                    dd = np.linalg.norm(p.position_m[si] - np.repeat(img, cnt, axis=0), axis=1)
                    ok = (dd < p.radius_m[si] + p.radius_m[sj] + eng.skin_m) & (si != sj)
                    ok &= ~((p.frozen[si] != 0) & (p.frozen[sj] != 0))
                    if self.n_sectors == 2:
                        ok &= p.pid[si] < p.pid[sj]
                    si, sj = si[ok], sj[ok]
                    o = np.lexsort((sj, si))
                    si, sj = si[o], sj[o]
        hist = np.zeros((len(si), 6))
        touch = np.zeros(len(si), np.uint8)
        if len(si):
            self._assign(self._key(p.pid[si], p.pid[sj], np.ones(len(si), np.int64), npid), key_old, h_old,
                         hist, touch)
        eng.seam = SeamList(si.astype(np.int32), sj.astype(np.int32), hist, touch)
        eng._seam_pid = (p.pid[si].copy(), p.pid[sj].copy())

    @staticmethod
    def _assign(key, key_old, h_old, hist, touch) -> None:
        hist[:] = 0.0
        touch[:] = 0
        if len(key_old) == 0 or len(key) == 0:
            return
        pos = np.searchsorted(key_old, key)
        pos = np.minimum(pos, len(key_old) - 1)
        hit = key_old[pos] == key
        hist[hit] = h_old[pos[hit]]
        touch[hit] = 1
