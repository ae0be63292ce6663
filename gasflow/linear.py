"""A linear solver (plain, and as a FiPy solver) that reuses a factorisation across the nonlinear iterations.

Successive Newton/Picard matrices differ only by the change of the face
coefficients, which shrinks as the iteration converges.  The matrix L is the
symmetric negative-definite diffusion matrix, so the solver runs conjugate
gradients on −L, preconditioned by the sparse LU factors of an earlier matrix L0,
until ‖b − Lx‖ ≤ tolerance·‖b‖.  A fresh factor converges in one step; a stale one
in a few (one triangular solve each, ~1/30 of a factorisation).  When the iteration
stagnates (the matrix has moved too far) L is factorised afresh; when a stale factor
needed more than 8 steps, the next matrix is factorised before its solve.

An iteration that stagnates with a fresh factor (or a stale one below 1e-11·‖b‖)
has reached the rounding floor of the matrix and is accepted: the floor is
~1e-15·‖b‖ for a typical bed and ~1e-9·‖b‖ at a neighbour permeability contrast
of 1e6.

The factorisation is a banded Cholesky factor of −L (numba kernels below) when the half
bandwidth is at most ``BAND_MAX`` (it is nr in FiPy's numbering; 40 for the 40×90 demo grid,
where it is built in about 3.5 ms against SuperLU's 8–9 ms), and otherwise (or when numba's
JIT is disabled, or a pivot is not positive) SuperLU (``scipy.sparse.linalg.splu``) with the
minimum-degree ordering of A+Aᵀ and diagonal pivots: the matrix is a symmetric diffusion
M-matrix, for which both are stable; SuperLU's ordering has about half the fill of FiPy's
default (COLAMD with partial pivoting).  A fresh factor that stops above 1e-8·‖b‖ is redone
with SuperLU and partial pivoting.

The tolerance is explicit and tight (TOOLCHAIN trap 2: FiPy's default lets a
solve be skipped).
"""

from __future__ import annotations

import numpy as np
from numba import config as _numba_config
from numba import njit
from scipy.sparse.linalg import splu

#: the banded Cholesky factor is used up to this half bandwidth (FiPy numbering: nr); beyond, SuperLU
BAND_MAX = 96


@njit(cache=True)
def _band_factor(indptr, indices, data, bw):  # pragma: no cover (jitted)
    """Cholesky factor of C = −A (A symmetric negative definite, CSR) in lower band storage
    ab[j, i − j] = C[i, j], i ≥ j; (ab, ok) with ok False at a non-positive pivot."""
    n = indptr.size - 1
    ab = np.zeros((n, bw + 1))
    for i in range(n):
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j <= i:
                ab[j, i - j] = -data[p]
    for j in range(n):
        d = ab[j, 0]
        if not d > 0.0:
            return ab, False
        lj = np.sqrt(d)
        ab[j, 0] = lj
        m = min(bw, n - 1 - j)
        inv = 1.0 / lj
        for i in range(1, m + 1):
            ab[j, i] *= inv
        for k in range(1, m + 1):
            lk = ab[j, k]
            if lk != 0.0:
                for i in range(k, m + 1):
                    ab[j + k, i - k] -= ab[j, i] * lk
    return ab, True


@njit(cache=True)
def _band_solve(ab, b):  # pragma: no cover (jitted)
    """x = −C⁻¹ b = A⁻¹ b from the band factor of C = −A."""
    n, w1 = ab.shape
    bw = w1 - 1
    y = b.copy()
    for j in range(n):
        y[j] /= ab[j, 0]
        yj = y[j]
        m = min(bw, n - 1 - j)
        for i in range(1, m + 1):
            y[j + i] -= ab[j, i] * yj
    for j in range(n - 1, -1, -1):
        m = min(bw, n - 1 - j)
        acc = y[j]
        for i in range(1, m + 1):
            acc -= ab[j, i] * y[j + i]
        y[j] = acc / ab[j, 0]
    return -y


class _BandFactor:
    """Banded Cholesky of −A (numba): about 3× faster to build than SuperLU's factor at 40×90."""

    def __init__(self, ab):
        self.ab = ab

    def solve(self, r):
        return _band_solve(self.ab, np.ascontiguousarray(r, dtype=float))


def _bandwidth(a):
    rows = np.repeat(np.arange(a.shape[0]), np.diff(a.indptr))
    return int(np.max(np.abs(rows - a.indices))) if a.nnz else 0


class ReusedLU:
    """LU with factor reuse; see the module docstring.  Counts ``factorizations`` and ``steps``.

    ``_solve_(L, x, b)`` is FiPy's solver interface; this plain class needs no FiPy (the fast path
    calls it directly, and so does not import FiPy at all); ``ReusedLUSolver`` is the FiPy solver.
    """

    def __init__(self, tolerance=1e-13, iterations=25):
        self.tolerance = tolerance
        self.iterations = iterations
        self._lu = None
        self._shape = None
        self.factorizations = 0
        self.steps = 0
        self.last_iterations = 0
        self.last_residual = 0.0

    def _setConvergence(self, suite, code, iterations, residual, **kw):
        self.last_iterations = iterations
        self.last_residual = residual

    def reset(self):
        self._lu = None

    def _factor(self, a, pivoting=False):
        self._shape = a.shape
        self.factorizations += 1
        if not pivoting and not _numba_config.DISABLE_JIT:
            a = a.tocsr()
            bw = _bandwidth(a)
            if bw <= BAND_MAX:
                ab, ok = _band_factor(a.indptr.astype(np.int64), a.indices.astype(np.int64),
                                      a.data.astype(float), bw)
                if ok:
                    self._lu = _BandFactor(ab)
                    return
        csc = a.tocsc()
        if pivoting:
            self._lu = splu(csc, permc_spec="COLAMD")
        else:
            self._lu = splu(csc, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                            options=dict(SymmetricMode=True))

    def _pcg(self, a, b, x, target, max_steps):
        """Conjugate gradients on −L (SPD), preconditioned by the stored factor; returns (x, ‖r‖, ok).

        ok is False when the iteration stagnates (residual not halved in 6 steps) or breaks down.
        """
        b_norm = float(np.linalg.norm(b))
        r = b - a @ x
        rn = float(np.linalg.norm(r))
        best_x, best = x.copy(), rn
        if rn <= target:
            return x, rn, True
        z = self._lu.solve(r)          # ≈ L⁻¹ r  (both signs flipped: fine for CG on −L)
        p = z.copy()
        rz = float(r @ z)
        history = [rn]
        for _ in range(max_steps):
            ap = a @ p
            pap = float(p @ ap)
            if not (rz * pap > 0.0 and np.isfinite(pap)):
                return best_x, best, False
            alpha = rz / pap
            x = x + alpha * p
            r = r - alpha * ap
            self.steps += 1
            rn = float(np.linalg.norm(r))
            if rn < best:
                best_x, best = x.copy(), rn
            history.append(rn)
            if rn <= target:
                break
            if len(history) > 6 and rn > 0.5 * history[-7]:
                break                  # stagnation
            if len(history) > 3 and rn > 0.5 * history[-4] and rn <= self.accept_stale * b_norm:
                break                  # at the rounding floor already
            z = self._lu.solve(r)
            rz_new = float(r @ z)
            p = z + (rz_new / rz) * p
            rz = rz_new
        # the recursive residual drifts: check the true one
        r = b - a @ best_x
        true = float(np.linalg.norm(r))
        return best_x, true, true <= target

    def _solve_(self, L, x, b):
        a = L.tocsr() if hasattr(L, "tocsr") else L
        b = np.asarray(b, dtype=float)
        x = np.array(x, dtype=float)
        bnorm = float(np.linalg.norm(b))
        if bnorm == 0.0:
            x[:] = 0.0
            self._setConvergence(suite="scipy", code=0, iterations=0, residual=0.0)
            return x
        target = self.tolerance * bnorm
        steps0 = self.steps
        fresh = False
        if self._lu is None or self._shape != a.shape or self._refresh:
            self._factor(a)
            fresh = True
        x, rn, ok = self._pcg(a, b, x, target, self.iterations)
        if not ok and not fresh and rn > self.accept_stale * bnorm:
            self._factor(a)                                   # the matrix moved too far
            fresh = True
            x, rn, ok = self._pcg(a, b, x, target, self.iterations)
        if not ok and rn > self.floor_limit * bnorm:
            self._factor(a, pivoting=True)                    # a bad factor (not seen in practice)
            x, rn, ok = self._pcg(a, b, x, target, self.iterations)
        # Otherwise the iteration stopped at the rounding floor of the matrix: accept it.
        # A stale factor that needed many steps is renewed for the next solve.
        self._refresh = (not fresh) and (self.steps - steps0) > self.refresh_steps
        self._setConvergence(suite="scipy", code=0, iterations=self.steps - steps0, residual=rn)
        return x

    #: renew the factor for the next solve when a stale one needed more steps than this
    refresh_steps = 8
    _refresh = False
    #: a stale factor stalling below this residual (relative to ‖b‖) is accepted
    accept_stale = 1e-11
    #: a solve stopping above this residual (relative to ‖b‖) is redone with a pivoting factor
    floor_limit = 1e-8


def _fipy_solver_class():
    from fipy.solvers.scipy import LinearLUSolver

    class ReusedLUSolver(ReusedLU, LinearLUSolver):
        """ReusedLU as a FiPy solver (``eq.solve(var, solver=...)``)."""

        def __init__(self, tolerance=1e-13, iterations=25):
            LinearLUSolver.__init__(self, tolerance=tolerance, iterations=iterations)
            ReusedLU.__init__(self, tolerance=tolerance, iterations=iterations)

        def _setConvergence(self, *args, **kw):
            ReusedLU._setConvergence(self, *args, **kw)
            LinearLUSolver._setConvergence(self, *args, **kw)

    return ReusedLUSolver


def __getattr__(name):      # ReusedLUSolver is built on first use, so that importing this module needs no FiPy
    if name == "ReusedLUSolver":
        cls = _fipy_solver_class()
        globals()[name] = cls
        return cls
    raise AttributeError(name)
