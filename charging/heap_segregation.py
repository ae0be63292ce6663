"""Radial size segregation on a ring's pile (profile path, material key `heap_segregation`).

A ring of burden lands at the crest r_c and runs down both flanks of its pile.  Coarse
particles roll further than fines, which percolate into the surface near the impact
point: seed 001 §4.3.1 (Fig. 27, the coarser pellets "distribute somewhat more towards the
center"), and our DEM of seed 002's furnace (docs/cases.md, d_norm falling from the axis
to the wall).  Seed 004 (§1) puts it for a continuum model: "the segregation coefficient
must be adjusted by experiments".  The parameterisation here has one such coefficient, a
segregation index s ∈ [0, 1] between a ring mixed as charged (s = 0) and one sorted by
size along its run-out (s = 1):

    t(r)    = |r − r_c|                      distance from the crest (m)
    u(t)    = M(|r − r_c| < t) / M           the share of the ring's mass nearer the crest
    sorted: the class whose cumulative mass interval [F_{k−1}, F_k) holds u, finest first
            (smoothed: d_k and 1/d_k interpolated in u between the intervals' midpoints)
    local:  f_k(r) = (1 − s)·f_k + s·[sorted at u(t(r))]

so the local mean diameter and inverse Sauter diameter are

    δd̄(r)     = s·(D(u) − d̄),        D(u) the smoothed sorted diameter, d̄ = Σ f_k·d_k
    δ(1/d32)  = s·(I(u) − 1/d32),    I(u) the smoothed sorted 1/d, 1/d32 = Σ f_k/d_k

taken at the nodes and linear between them, each less its mean over the ring's volume
⟨g⟩ = ∫ h·g·ξ dξ / ∫ h·ξ dξ (h the ring's thickness; exact by Simpson on each piece, where
h·g·ξ is a cubic).  With ⟨δ⟩ = 0 the ring keeps its mean diameter and specific surface
exactly (the smoothing and the nodes would otherwise shift them by a little; removing that
mean lets the toes' sizes pass the coarsest class by a few per cent at s = 1: the tests bound
it).  Fines sit under the crest, the coarse classes at the
toes.  s = 0 leaves the layer uniform (nothing stored: the old model to the bit).  The
mixed layer of coke collapse is not segregated.  What it reproduces of the DEM, and at
what s: docs/physics.md ("Radial size segregation on the fast path").
"""

from __future__ import annotations

import numpy as np

from .segregation_kernel import ring_shift_kernel, volume_integral

#: midpoint sub-samples per piece between nodes for the mass coordinate u
SUBSAMPLES = 32


def ring_shift(xi: np.ndarray, r_m: np.ndarray, r_crest_m: float, thickness: np.ndarray, s: float,
               diameters_m, mass_fractions) -> np.ndarray | None:
    """(δ(1/d32) [1/m], δd̄ [m]) at the nodes ξ (radii r_m) of a ring of nodal thickness h with
    its crest at r_crest_m, for classes d_k (finest first) of mass fractions f_k: shape (2, n);
    None where there is nothing to shift (s = 0, an empty ring, or a single class).  The
    arithmetic is the numba kernel charging/segregation_kernel.py."""
    xi, r_m = np.asarray(xi, float), np.asarray(r_m, float)
    d, f = np.asarray(diameters_m, float), np.asarray(mass_fractions, float)
    h = np.maximum(np.asarray(thickness, float), 0.0)
    if not s > 0.0 or len(d) < 2 or not volume_integral(xi, h, np.ones_like(h)) > 0.0:
        return None
    return ring_shift_kernel(xi, r_m, float(r_crest_m), h, float(s), d, f, SUBSAMPLES)
