"""Dot products and weighted sums in an order of IEEE operations that no processor changes.

numpy's ``@``, ``np.dot`` and ``np.linalg.norm`` of a vector call BLAS, and OpenBLAS picks
its kernels by the processor it runs on, so the same product can differ in its last bit from
one machine to another.  Measured here (OPENBLAS_CORETYPE): a matrix times a vector (30 × 201)
gave other last bits under the Nehalem, Sandybridge and Prescott kernels than under the
Haswell ones this AMD EPYC gets; a dot product of two vectors did not, but an AVX-512
machine's kernels were not available to try.  In a DEM run a last bit grows, through the
heap's chaos, to the scatter between draws (docs/dem.md, "Across machines the bits are not
promised").  These helpers use numpy's elementwise products and its pairwise ``np.sum``,
whose order is fixed by the array's length, wherever a product enters the charging.  (What
made a DEM run another draw under another kernel was scipy's solve_ivp in the chute slide,
now integrated without it: charging/trajectory.py.)
"""

from __future__ import annotations

import math

import numpy as np


def dot(a, b) -> float:
    """Σ a_i b_i of two vectors."""
    return float(np.sum(np.asarray(a, float) * np.asarray(b, float)))


def norm(v) -> float:
    """|v| of a vector."""
    return math.sqrt(dot(v, v))


def rows_dot(a: np.ndarray, v) -> np.ndarray:
    """a_i · v for each row a_i of an (n, 3) array and a 3-vector v."""
    return a[:, 0] * v[0] + a[:, 1] * v[1] + a[:, 2] * v[2]


def weighted_sum(a: np.ndarray, w: np.ndarray) -> np.ndarray | float:
    """Σ_j a_..j w_j over the last axis (a vector: a float)."""
    s = np.sum(np.asarray(a, float) * w, axis=-1)
    return float(s) if np.ndim(s) == 0 else s
