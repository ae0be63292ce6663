"""The linear system of one Newton step, assembled directly with scipy.sparse (the fast path).

Each nonlinear step solves the finite-volume equation that solver.py poses to FiPy:

    DiffusionTermNoCorrection(coeff=D) + S − ImplicitSourceTerm(coeff=π) = 0

on the ``CylindricalGrid2D`` of the grid, with the top faces constrained to w = 0.  FiPy
turns it into L·w = b with, for every interior face f between cells P and N,

    c_f = D_f·A_f / d_f,   L[P,N] = L[N,P] = c_f,   L[P,P] −= c_f,   L[N,N] −= c_f,

for every top face (value constraint w = 0) L[P,P] −= c_f (and b[P] −= c_f·0), for the other
boundary faces nothing (no flux), and for the sources b[P] = −S_P·V_P, L[P,P] −= π_P·V_P.
Building that through FiPy's term machinery costs about 20 ms per step on a 40×90 grid, 2/3
of a whole solve; the same matrix from cached sparsity costs about 0.1 ms.  The areas A_f,
centre distances d_f and volumes V_P are those of mesh.Grid, which a test shows are FiPy's;
``tests/test_gasflow_fast.py`` checks the matrix against FiPy's and the solution of the fast
path against the FiPy path to 1e-10.  The numbering is FiPy's (cell i + j·nr), so the same
linear solvers apply.
"""

from __future__ import annotations

import threading

import numpy as np
from scipy.sparse import csr_matrix

from .mesh import Grid


class FiniteVolumeSystem:
    """FiPy's matrix and right-hand side for face coefficients and cell sources, on one grid."""

    def __init__(self, grid: Grid):
        nr, nz = grid.shape
        self.shape = (nr, nz)
        n = nr * nz
        self.n = n
        ids = np.arange(n).reshape((nr, nz), order="F")
        # geometric factors A_f/d_f, in the face layouts of the solver: z (nr, nz+1), r (nr+1, nz)
        self.geo_z = grid.area_z[:, None] / grid.dist_z[None, :] * np.ones((nr, nz + 1))
        self.geo_r = grid.area_r / grid.dist_r[:, None]
        self.volume_f = grid.volume.ravel(order="F")
        # interior faces: z between (i, j) and (i, j+1), r between (i, j) and (i+1, j)
        zp = ids[:, :-1].ravel(order="F")
        zn = ids[:, 1:].ravel(order="F")
        rp = ids[:-1, :].ravel(order="F")
        rn = ids[1:, :].ravel(order="F")
        self.z_lo, self.z_hi = zp, zn
        self.r_lo, self.r_hi = rp, rn
        self.top_cells = ids[:, -1]
        rows = np.concatenate([zp, zn, rp, rn, np.arange(n)])
        cols = np.concatenate([zn, zp, rn, rp, np.arange(n)])
        # CSR order of the entries (rows, then columns), fixed for the grid
        order = np.lexsort((cols, rows))
        self.order = order
        self.indices = cols[order].astype(np.int32)
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=n))]).astype(np.int32)
        self.nz_face = zp.size
        self.nr_face = rp.size

    def assemble(self, dz_face, dr_face, source, pin=None):
        """(L csr, b) for face coefficients dz_face (nr, nz+1), dr_face (nr+1, nz), cell sources (nr, nz).

        Column 0 of dz_face (the bottom) and rows 0 and nr of dr_face (axis, wall) carry no flux;
        column nz of dz_face is the top, held at w = 0.  ``pin`` (nr, nz) is the implicit sink π.
        """
        cz = dz_face[:, 1:-1] * self.geo_z[:, 1:-1]
        cr = dr_face[1:-1] * self.geo_r[1:-1]
        ct = dz_face[:, -1] * self.geo_z[:, -1]
        cz_f = cz.ravel(order="F")
        cr_f = cr.ravel(order="F")
        n = self.n
        # each cell: − Σ of its faces' couplings (bincount sums in a fixed order: deterministic)
        diag = -(np.bincount(self.z_lo, cz_f, minlength=n) + np.bincount(self.z_hi, cz_f, minlength=n)
                 + np.bincount(self.r_lo, cr_f, minlength=n) + np.bincount(self.r_hi, cr_f, minlength=n))
        diag[self.top_cells] -= ct
        if pin is not None:
            diag -= pin.ravel(order="F") * self.volume_f
        data = np.concatenate([cz_f, cz_f, cr_f, cr_f, diag])[self.order]
        mat = csr_matrix((data, self.indices, self.indptr), shape=(n, n))
        b = -source.ravel(order="F") * self.volume_f
        return mat, b


_CACHE: dict = {}
_LOCK = threading.Lock()


def fv_system(grid: Grid) -> FiniteVolumeSystem:
    """The (immutable, shareable) assembler for a grid, cached by its edges."""
    key = (grid.r_edges_m.tobytes(), grid.z_edges_m.tobytes())
    with _LOCK:
        fv = _CACHE.get(key)
        if fv is None:
            fv = FiniteVolumeSystem(grid)
            if len(_CACHE) > 8:
                _CACHE.pop(next(iter(_CACHE)))
            _CACHE[key] = fv
    return fv
