"""Numba kernel of the heap segregation's ring shift (charging/heap_segregation.py).

The same arithmetic as the module docstring there: the ring's volume by Simpson on each
piece between nodes, the mass coordinate u by the midpoint rule with `sub` points on each
piece that holds the ring (a stable sort of the points' distances from the crest), the sorted
classes' 1/d and d interpolated in u between the classes' midpoints, and each row less its
mean over the ring's volume.  Tested against the numpy form and a plain-loop reference
(tests/test_heap_segregation.py, tests/test_kernels_nojit.py).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def volume_integral(xi, h, g):
    """∫₀¹ h·g·ξ dξ for h, g linear between the nodes ξ (Simpson on each piece: exact)."""
    total = 0.0
    for i in range(xi.size - 1):
        a, b = xi[i], xi[i + 1]
        hm, gm = 0.5 * (h[i] + h[i + 1]), 0.5 * (g[i] + g[i + 1])
        total += (b - a) / 6.0 * (h[i] * g[i] * a + 4.0 * hm * gm * 0.5 * (a + b) + h[i + 1] * g[i + 1] * b)
    return total


@njit(cache=True)
def ring_shift_kernel(xi, r, r_c, h, s, d, f, sub):
    """(δ(1/d32), δd̄) at the nodes, shape (2, n), for h ≥ 0 with a positive volume and s > 0."""
    n = xi.size
    ones = np.ones(n)
    vol = volume_integral(xi, h, ones)
    held = 0
    for i in range(n - 1):
        if h[i] > 0.0 or h[i + 1] > 0.0:
            held += 1
    ts = np.empty(held * sub)
    w = np.empty(held * sub)
    k = 0
    for i in range(n - 1):
        if not (h[i] > 0.0 or h[i + 1] > 0.0):
            continue
        dxi = xi[i + 1] - xi[i]
        for j in range(sub):
            q = (j + 0.5) / sub
            x = xi[i] + q * dxi
            w[k] = (h[i] + q * (h[i + 1] - h[i])) * x * dxi
            ts[k] = abs(r[i] + q * (r[i + 1] - r[i]) - r_c)
            k += 1
    order = np.argsort(ts, kind="mergesort")
    ts_sorted = ts[order]
    cum = np.zeros(held * sub + 1)
    for m in range(held * sub):
        cum[m + 1] = cum[m] + w[order[m]]
    mid = np.cumsum(f) - 0.5 * f
    inv_mean = 0.0
    d_mean = 0.0
    for c in range(d.size):
        inv_mean += f[c] / d[c]
        d_mean += f[c] * d[c]
    out = np.zeros((2, n))
    support = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        support[i] = h[i] > 0.0 or (i > 0 and h[i - 1] > 0.0) or (i + 1 < n and h[i + 1] > 0.0)
    for i in range(n):
        if support[i]:
            u = cum[np.searchsorted(ts_sorted, abs(r[i] - r_c))] / cum[-1]
            out[0, i] = s * (np.interp(u, mid, 1.0 / d) - inv_mean)
            out[1, i] = s * (np.interp(u, mid, d) - d_mean)
    for row in range(2):
        mean = volume_integral(xi, h, out[row]) / vol
        for i in range(n):
            if support[i]:
                out[row, i] -= mean
    return out
