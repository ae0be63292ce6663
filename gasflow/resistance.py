"""Face resistances of the Ergun law from the current mass fluxes.

Mass-flux form (ergun.py): −ρ∇p = R(|m|)·m with R = a + b|m|.  In a cell of
interior fraction χ, the superficial mass flux through the open area is m/χ, so a
half cell of height (or width) h adds h·R(|m|/χ)/χ to the face resistance per full
area.  Each face combines its two half cells in series (the normal flux is the
same on both sides):

    R_f = (h_P·R_P + h_N·R_N) / (h_P + h_N)

and the face conducts  m_n = −(s/R_f)·∂_n w  in the potential w of solver.py.

Inside a cell the components k (free board, burden, layer groups; medium.py) are
combined per direction:

* vertical flow crosses stacked components in SERIES (same m_z in all):
      R_z = Σ_k f_k·(a_k + b_k·|m_k|),   |m_k| = (m_z² + x_k²)^{1/2}
  (exact for 1D series flow: f_z = Σ φ_k f_k for both f1 and f2);
* radial flow runs through the BURDEN components in PARALLEL (same radial gradient g):
      x_k·(a_k + b_k·|m_k|) = g,   Σ_k w_k·x_k = m_r,   C_par = Σ_k w_k / (a_k + b_k·|m_k|)
  (w_k = f_k / β' the shares within the burden, β' = Σ_{k≥1} f_k), solved per cell side
  by a small vectorised Newton iteration on (g, x_k); the free-board share of a cut
  cell is then added in SERIES:  R_r = f_0·R_0 + β'/C_par.

The free board is in series radially too because the parallel rule makes a cell with
a sliver of free board a radial short circuit whose strength is set by the arbitrary
free-board permeability: on a cut inclined surface it made the surface gas profile
depend on that choice by 1–2 % and converged only at first order, while the series
rule is independent of it (1e-5) and already grid-converged on coarse grids (see
docs/gasflow.md).  Gas still moves freely in the free-board cells above.

With ``anisotropic=False`` both directions use the series rule (one isotropic
resistance per cell).  Both rules agree in cells with one burden component.

For Newton's method the tangent resistance R' = d(m·R)/dm of the normal flux is
returned too:  series  R' = Σ f_k (a_k + b_k (|m_k| + m_n²/|m_k|)),  parallel
1/R' = Σ f_k / (a_k + b_k (|m_k| + x_k²/|m_k|)).  The tangential flux is lagged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import config as _numba_config
from numba import njit

from .medium import Medium


@njit(cache=True)
def _parallel_kernel(f, a, b, x, n, t, floor2, iters):  # pragma: no cover (jitted)
    """ResistanceModel._parallel_numpy cell by cell: updates x (Nc, M) in place, returns (R, R')."""
    nc, m = f.shape
    r = np.empty(m)
    rt = np.empty(m)
    rk = np.empty(nc)
    hp = np.empty(nc)
    w = np.empty(nc)
    for c in range(m):
        t2 = t[c] * t[c] + floor2
        wsum = 0.0
        gnum = 0.0
        for k in range(nc):
            xk = x[k, c]
            mag = np.sqrt(xk * xk + t2)
            rk[k] = a[k, c] + b[k, c] * mag
            hp[k] = rk[k] + b[k, c] * xk * xk / mag
            w[k] = f[k, c] / hp[k]
            wsum += w[k]
            gnum += w[k] * xk * rk[k]
        g = gnum / wsum
        for _ in range(iters):
            res_m = 0.0
            wres = 0.0
            for k in range(nc):
                res_m += f[k, c] * x[k, c]
                wres += w[k] * (x[k, c] * rk[k] - g)
            res_m -= n[c]
            dg = (-res_m + wres) / wsum
            wsum = 0.0
            for k in range(nc):
                xk = x[k, c] + (dg - (x[k, c] * rk[k] - g)) / hp[k]
                x[k, c] = xk
                mag = np.sqrt(xk * xk + t2)
                rk[k] = a[k, c] + b[k, c] * mag
                hp[k] = rk[k] + b[k, c] * xk * xk / mag
                w[k] = f[k, c] / hp[k]
                wsum += w[k]
            g = g + dg
        sf = 0.0
        for k in range(nc):
            sf += f[k, c] / rk[k]
        r[c] = 1.0 / sf
        rt[c] = 1.0 / wsum
    return r, rt


@njit(cache=True)
def _faces_kernel(mr_f, mz_f, ic, active, a_ser, b_ser, bf, mid, xk_m, rp_i, rpt_i, rp_o, rpt_o,
                  f0_m, fb_m, a0, b0, hz, hr, floor2):  # pragma: no cover (jitted)
    """ResistanceModel.evaluate (without r_burden_z) cell by cell; see evaluate for the rules.

    mid[i, j] is the cell's index among the multi-component cells (−1: none); xk_m (Nc, M) their
    components' radial fluxes at the centre; rp_*, rpt_* (M,) the parallel-split radial R, R' of
    their inner and outer half cells.
    """
    nr, nz = ic.shape
    nc = bf.shape[0]
    inf = np.inf
    rlo = np.empty((nr, nz))
    rlo_t = np.empty((nr, nz))
    rhi = np.empty((nr, nz))
    rhi_t = np.empty((nr, nz))
    rin = np.empty((nr, nz))
    rin_t = np.empty((nr, nz))
    rout = np.empty((nr, nz))
    rout_t = np.empty((nr, nz))
    for j in range(nz):
        for i in range(nr):
            if not active[i, j]:
                rlo[i, j] = inf
                rlo_t[i, j] = inf
                rhi[i, j] = inf
                rhi_t[i, j] = inf
                rin[i, j] = inf
                rin_t[i, j] = inf
                rout[i, j] = inf
                rout_t[i, j] = inf
                continue
            c = ic[i, j]
            mr_c = 0.5 * (mr_f[i, j] + mr_f[i + 1, j]) * c
            mz_c = 0.5 * (mz_f[i, j] + mz_f[i, j + 1]) * c
            m = mid[i, j]
            a = a_ser[i, j]
            b = b_ser[i, j]
            # vertical half cells: series over the components, tangential = their radial flux
            for side in range(2):
                n = mz_f[i, j + side] * c
                n2 = n * n
                if m < 0:
                    mag = np.sqrt(n2 + mr_c * mr_c + floor2)
                    r = a + b * mag
                    rt = r + b * n2 / mag
                else:
                    sm = 0.0
                    sd = 0.0
                    for k in range(nc):
                        t = xk_m[k, m]
                        mag = np.sqrt(n2 + t * t + floor2)
                        sm += bf[k, i, j] * mag
                        sd += bf[k, i, j] / mag
                    r = a + sm
                    rt = r + sd * n2
                if side == 0:
                    rlo[i, j] = r * c
                    rlo_t[i, j] = rt * c
                else:
                    rhi[i, j] = r * c
                    rhi_t[i, j] = rt * c
            # radial half cells: series (one tangential flux), or the parallel split of the burden
            # with the free-board share in series
            for side in range(2):
                n = mr_f[i + side, j] * c
                n2 = n * n
                mag = np.sqrt(n2 + mz_c * mz_c + floor2)
                if m < 0:
                    r = a + b * mag
                    rt = r + b * n2 / mag
                else:
                    r0 = a0 + b0 * mag
                    if side == 0:
                        r = f0_m[m] * r0 + fb_m[m] * rp_i[m]
                        rt = f0_m[m] * (r0 + b0 * n2 / mag) + fb_m[m] * rpt_i[m]
                    else:
                        r = f0_m[m] * r0 + fb_m[m] * rp_o[m]
                        rt = f0_m[m] * (r0 + b0 * n2 / mag) + fb_m[m] * rpt_o[m]
                if side == 0:
                    rin[i, j] = r * c
                    rin_t[i, j] = rt * c
                else:
                    rout[i, j] = r * c
                    rout_t[i, j] = rt * c
    rz = np.empty((nr, nz + 1))
    rz_t = np.empty((nr, nz + 1))
    for i in range(nr):
        rz[i, 0] = inf
        rz_t[i, 0] = inf
        for j in range(nz - 1):
            wl = hz[j] / (hz[j] + hz[j + 1])
            wu = 1.0 - wl
            rz[i, j + 1] = wl * rhi[i, j] + wu * rlo[i, j + 1]
            rz_t[i, j + 1] = wl * rhi_t[i, j] + wu * rlo_t[i, j + 1]
        rz[i, nz] = rhi[i, nz - 1]
        rz_t[i, nz] = rhi_t[i, nz - 1]
    rr = np.empty((nr + 1, nz))
    rr_t = np.empty((nr + 1, nz))
    for j in range(nz):
        rr[0, j] = inf
        rr_t[0, j] = inf
        rr[nr, j] = inf
        rr_t[nr, j] = inf
    for i in range(nr - 1):
        wi = hr[i] / (hr[i] + hr[i + 1])
        wo = 1.0 - wi
        for j in range(nz):
            rr[i + 1, j] = wi * rout[i, j] + wo * rin[i + 1, j]
            rr_t[i + 1, j] = wi * rout_t[i, j] + wo * rin_t[i + 1, j]
    return rz, rz_t, rr, rr_t, rlo


@dataclass
class FaceResistance:
    rz: np.ndarray       # (nr, nz+1) series resistance per full area, inf where closed
    rz_t: np.ndarray     # tangent
    rr: np.ndarray       # (nr+1, nz)
    rr_t: np.ndarray
    r_bottom_cell: np.ndarray  # (nr, nz) vertical resistance of each cell's lower half (per full area)
    r_burden_z: np.ndarray | None  # (nr, nz) the burden components' own vertical resistance (per open area)


class ResistanceModel:
    """Evaluates face resistances for one medium and grid; keeps the local Newton state."""

    def __init__(self, medium: Medium, dr, dz, anisotropic: bool, flux_floor: float):
        self.m = medium
        self.hr = 0.5 * np.asarray(dr, dtype=float)
        self.hz = 0.5 * np.asarray(dz, dtype=float)
        self.anisotropic = bool(anisotropic)
        self.floor2 = float(flux_floor) ** 2
        chi = medium.chi
        self.inv_chi = np.where(medium.active, 1.0 / np.where(medium.active, chi, 1.0), 0.0)
        # Cells whose burden has several components: the radial parallel rule applies.
        n_burden = (medium.frac[1:] > 0).sum(axis=0)
        multi = medium.active & (n_burden > 1)
        self.idx = np.nonzero(multi) if self.anisotropic else None
        self.n_multi = 0 if self.idx is None else len(self.idx[0])
        if self.n_multi:
            sel = (slice(None),) + self.idx
            f = medium.frac[sel].copy()
            self.f0_m = f[0].copy()                 # free-board share (in series)
            self.fb_m = 1.0 - self.f0_m             # burden share β'
            f[0] = 0.0
            self.f_m = f / f.sum(axis=0)            # shares within the burden
            self.a_m = medium.a[sel]
            self.b_m = medium.b[sel]
            self.a0 = float(medium.a[0].flat[0])    # free board (uniform)
            self.b0 = float(medium.b[0].flat[0])
            self.x_state = {}
        self.bf = medium.b * medium.frac
        self.a_series = np.sum(medium.a * medium.frac, axis=0)
        self.b_series = np.sum(self.bf, axis=0)
        burden = medium.frac.copy()
        burden[0] = 0.0
        tot = burden.sum(axis=0)
        self.burden_w = burden / np.where(tot > 0, tot, 1.0)
        self.has_burden = tot > 0
        # for the kernel
        nr, nz = chi.shape
        self.mid = np.full((nr, nz), -1, dtype=np.int64)
        if self.n_multi:
            self.mid[self.idx] = np.arange(self.n_multi)
        self.active_c = np.ascontiguousarray(medium.active)
        self.bf_c = np.ascontiguousarray(self.bf, dtype=float)

    # -- component laws -------------------------------------------------------------
    def _series(self, n, t):
        """R, R' of the series rule; n (nr,nz) normal, t tangential ((nr,nz) or (Nc,nr,nz))."""
        n2 = n * n
        mag = np.sqrt(n2 + t * t + self.floor2)
        bf = self.bf
        if mag.ndim == n.ndim:          # one tangential flux for all components
            s = self.b_series * mag
            r = self.a_series + s
            rt = r + self.b_series * n2 / mag
        else:
            s = np.sum(bf * mag, axis=0)
            r = self.a_series + s
            rt = r + np.sum(bf / mag, axis=0) * n2
        return r, rt

    def _parallel(self, key, n, t, iters):
        """Local Newton for the parallel split of a normal radial flux n over the components."""
        if _numba_config.DISABLE_JIT:          # as plain Python the kernel would be slow: numpy instead
            return self._parallel_numpy(key, n, t, iters)
        x = self.x_state.get(key)
        if x is None:
            x = np.broadcast_to(n, self.f_m.shape).copy()
            iters = max(iters, 8)
        else:
            x = x.copy()
        r, rt = _parallel_kernel(self.f_m, self.a_m, self.b_m, x, np.ascontiguousarray(n, dtype=float),
                                 np.ascontiguousarray(t, dtype=float), self.floor2, iters)
        self.x_state[key] = x
        return r, rt, x

    def _parallel_numpy(self, key, n, t, iters):
        """The same local Newton in numpy (the reference of the kernel; tests compare them)."""
        f, a, b = self.f_m, self.a_m, self.b_m
        x = self.x_state.get(key)
        if x is None:
            x = np.broadcast_to(n, f.shape).copy()
            iters = max(iters, 8)
        t2 = t * t + self.floor2
        mag = np.sqrt(x * x + t2)
        rk = a + b * mag
        hp = rk + b * x * x / mag
        w = f / hp
        g = np.sum(w * x * rk, axis=0) / np.sum(w, axis=0)
        for _ in range(iters):
            res_k = x * rk - g
            res_m = np.sum(f * x, axis=0) - n
            wsum = np.sum(w, axis=0)
            dg = (-res_m + np.sum(w * res_k, axis=0)) / wsum
            x = x + (dg - res_k) / hp
            g = g + dg
            mag = np.sqrt(x * x + t2)
            rk = a + b * mag
            hp = rk + b * x * x / mag
            w = f / hp
        self.x_state[key] = x
        r = 1.0 / np.sum(f / rk, axis=0)
        rt = 1.0 / np.sum(w, axis=0)
        return r, rt, x

    # -- faces --------------------------------------------------------------------
    def _evaluate_kernel(self, mr_f, mz_f, iters):
        """evaluate(burden=False) with the cell loop in numba (_faces_kernel); the same rules."""
        ic = self.inv_chi
        mr_f = np.ascontiguousarray(mr_f, dtype=float)
        mz_f = np.ascontiguousarray(mz_f, dtype=float)
        if self.n_multi:
            sel = self.idx
            mr_c = (0.5 * (mr_f[:-1] + mr_f[1:]) * ic)[sel]
            mz_c = (0.5 * (mz_f[:, :-1] + mz_f[:, 1:]) * ic)[sel]
            _, _, xm = self._parallel("c", mr_c, mz_c, iters)
            xm = xm.copy()
            xm[0] = mr_c                    # the free board carries the full radial flux (series)
            rp_i, rpt_i, _ = self._parallel("i", mr_f[:-1][sel] * ic[sel], mz_c, iters)
            rp_o, rpt_o, _ = self._parallel("o", mr_f[1:][sel] * ic[sel], mz_c, iters)
            f0, fb, a0, b0 = self.f0_m, self.fb_m, self.a0, self.b0
        else:
            xm = np.zeros((1, 1))
            rp_i = rpt_i = rp_o = rpt_o = f0 = fb = np.zeros(1)
            a0 = b0 = 0.0
        rz, rz_t, rr, rr_t, rlo = _faces_kernel(mr_f, mz_f, ic, self.active_c, self.a_series, self.b_series,
                                                self.bf_c, self.mid, np.ascontiguousarray(xm), rp_i, rpt_i,
                                                rp_o, rpt_o, f0, fb, a0, b0, self.hz, self.hr, self.floor2)
        return FaceResistance(rz=rz, rz_t=rz_t, rr=rr, rr_t=rr_t, r_bottom_cell=rlo, r_burden_z=None)

    def evaluate(self, mr_f, mz_f, iters=3, burden=True) -> FaceResistance:
        """Face resistances at the face fluxes; ``burden=False`` skips ``r_burden_z`` (None then),
        which only the reported fluidisation check needs."""
        if not burden and not _numba_config.DISABLE_JIT:
            return self._evaluate_kernel(mr_f, mz_f, iters)
        med = self.m
        ic = self.inv_chi
        mr_c = 0.5 * (mr_f[:-1] + mr_f[1:]) * ic        # per open area, cell centre
        mz_c = 0.5 * (mz_f[:, :-1] + mz_f[:, 1:]) * ic
        # Vertical: the components' own radial flux at the centre (parallel split).
        if self.n_multi:
            xk = np.broadcast_to(mr_c, med.frac.shape).copy()
            _, _, xm = self._parallel("c", mr_c[self.idx], mz_c[self.idx], iters)
            xm = xm.copy()
            xm[0] = mr_c[self.idx]          # the free board carries the full radial flux (series)
            xk[(slice(None),) + self.idx] = xm
        else:
            xk = mr_c
        n_lo = mz_f[:, :-1] * ic
        n_hi = mz_f[:, 1:] * ic
        rlo, rlo_t = self._series(n_lo, xk)
        rhi, rhi_t = self._series(n_hi, xk)
        # Radial.
        n_in = mr_f[:-1] * ic
        n_out = mr_f[1:] * ic
        rin, rin_t = self._series(n_in, mz_c)
        rout, rout_t = self._series(n_out, mz_c)
        if self.n_multi:
            sel = self.idx
            t_sel = mz_c[sel]
            for key, n, (r, rt) in (("i", n_in, (rin, rin_t)), ("o", n_out, (rout, rout_t))):
                ns = n[sel]
                rp, rpt, _ = self._parallel(key, ns, t_sel, iters)
                mag0 = np.sqrt(ns * ns + t_sel * t_sel + self.floor2)
                r0 = self.a0 + self.b0 * mag0
                r[sel] = self.f0_m * r0 + self.fb_m * rp
                rt[sel] = self.f0_m * (r0 + self.b0 * ns * ns / mag0) + self.fb_m * rpt
        # Per full area; closed cells → inf.
        inact = ~med.active
        def full(r):
            with np.errstate(divide="ignore", invalid="ignore"):
                out = r * ic
            out[inact] = np.inf
            return out
        rlo, rlo_t, rhi, rhi_t = full(rlo), full(rlo_t), full(rhi), full(rhi_t)
        rin, rin_t, rout, rout_t = full(rin), full(rin_t), full(rout), full(rout_t)

        nr, nz = med.chi.shape
        hz, hr = self.hz, self.hr
        rz = np.full((nr, nz + 1), np.inf)
        rz_t = np.full((nr, nz + 1), np.inf)
        wl = hz[:-1] / (hz[:-1] + hz[1:])
        wu = 1.0 - wl
        rz[:, 1:-1] = wl * rhi[:, :-1] + wu * rlo[:, 1:]
        rz_t[:, 1:-1] = wl * rhi_t[:, :-1] + wu * rlo_t[:, 1:]
        rz[:, -1] = rhi[:, -1]
        rz_t[:, -1] = rhi_t[:, -1]
        rr = np.full((nr + 1, nz), np.inf)
        rr_t = np.full((nr + 1, nz), np.inf)
        wi = (hr[:-1] / (hr[:-1] + hr[1:]))[:, None]
        wo = 1.0 - wi
        rr[1:-1] = wi * rout[:-1] + wo * rin[1:]
        rr_t[1:-1] = wi * rout_t[:-1] + wo * rin_t[1:]

        # The burden's own vertical resistance at the cell centre (fluidisation check).
        rb = None
        if burden:
            mag = np.sqrt(mz_c * mz_c + xk * xk + self.floor2)
            rb = np.einsum("k...,k...->...", self.burden_w, med.a + med.b * mag)
        return FaceResistance(rz=rz, rz_t=rz_t, rr=rr, rr_t=rr_t, r_bottom_cell=rlo, r_burden_z=rb)
