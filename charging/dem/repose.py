"""Angle of repose of a heap from particle positions (one function for every code's output).

Method (applied unchanged to bfsim's and LAMMPS's final positions, benchmarks/pile_peer.py):

1. Surface profile.  About the heap's axis (x_c, y_c), each sphere's top z_i + R_i is put
   in a radial bin k = ⌊r_i / w⌋ (w the bin width, r_i = |(x_i, y_i) − (x_c, y_c)|) and an
   angular sector s = ⌊S·(φ_i + π)/(2π)⌋.  The surface height of bin k is the median over
   its non-empty sectors of the highest top in the sector:

       h_k = median_s  max_{i ∈ (k, s)} (z_i + R_i),      r_k = (k + ½)·w.

   The sector maxima follow the free surface; the median over sectors discards the odd
   sphere perched on the surface or a sector that slid further (a max over the whole
   annulus would follow the single highest sphere).
2. Flank.  With the base level z_b (the top of the rough base) and the heap height
   H = max_k h_k − z_b, the flank is the bins outward of the highest bin whose height lies
   in [z_b + f_lo·H, z_b + f_hi·H] (default the middle 60 %, f_lo = 0.2, f_hi = 0.8):
   the rounded crest and the toe are left out.  It ends at the toe, the first bin outward
   that lies below z_b + f_lo·H: spheres strewn on the base beyond it (a heap of elastic
   spheres, e = 1, throws some 0.3 m out) are not fitted.  (For the 7.5 cm heap of cases/lab/pile.toml
   with bins of one diameter the middle half held 7–8 bins, and which bins entered moved with
   the crest height, a scatter of 1.3–1.7° between seeds; the middle 60 % holds 9–10 and
   scatters by 0.8–1.3°, docs/validation.md.)
3. Fit.  A least-squares line h = c₀ + c₁·r through the flank bins; the angle of repose is

       θ = arctan(−c₁)    [degrees].

For an ideal cone z = z_b + (r_0 − r)·tan θ sampled by its surface points every sector
maximum sits at the inner edge of the bin, h_k = z_b + (r_0 − k·w)·tan θ, a line of slope
exactly −tan θ: the method has no bias for a cone (tests/test_dem_lab.py: synthetic cones
of 20°, 30°, 40° within 0.5°).  A sphere-resolved surface adds a roughness of about one
radius, the same at every r, which shifts c₀ and not c₁.
"""

from __future__ import annotations

import math

import numpy as np


def surface_profile(position_m: np.ndarray, radius_m, bin_width_m: float, sectors: int = 8,
                    centre_xy_m=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """(r_k [m], h_k [m]) of step 1; h_k is NaN for an empty bin."""
    pos = np.asarray(position_m, float).reshape(-1, 3)
    top = pos[:, 2] + np.broadcast_to(np.asarray(radius_m, float), (len(pos),))
    dx, dy = pos[:, 0] - centre_xy_m[0], pos[:, 1] - centre_xy_m[1]
    r = np.hypot(dx, dy)
    k = np.floor(r / bin_width_m).astype(np.int64)
    s = np.minimum((sectors * (np.arctan2(dy, dx) + math.pi) / (2.0 * math.pi)).astype(np.int64), sectors - 1)
    nb = int(k.max()) + 1 if len(k) else 0
    smax = np.full((nb, sectors), -np.inf)
    np.maximum.at(smax, (k, s), top)
    h = np.full(nb, np.nan)
    for b in range(nb):
        row = smax[b][np.isfinite(smax[b])]
        if len(row):
            h[b] = float(np.median(row))
    return (np.arange(nb) + 0.5) * bin_width_m, h


def repose_angle(position_m: np.ndarray, radius_m, *, base_z_m: float, bin_width_m: float, sectors: int = 8,
                 flank_low: float = 0.2, flank_high: float = 0.8, centre_xy_m=(0.0, 0.0)) -> dict:
    """The angle of repose [deg] of the heap (steps 1–3) and what it was fitted to.

    Returns ``angle_deg``, ``heap_height_m`` (H), the profile ``r_m``, ``h_m``, the fitted
    bins ``flank`` (bool mask), the line ``fit_intercept_m``, ``fit_slope`` and the fit's
    ``rms_m``.  ``angle_deg`` is NaN when fewer than 3 bins lie on the flank.
    """
    r, h = surface_profile(position_m, radius_m, bin_width_m, sectors, centre_xy_m)
    res = {"r_m": r, "h_m": h, "angle_deg": math.nan, "heap_height_m": math.nan, "flank": np.zeros(len(r), bool),
           "fit_intercept_m": math.nan, "fit_slope": math.nan, "rms_m": math.nan, "base_z_m": float(base_z_m),
           "bin_width_m": float(bin_width_m), "sectors": int(sectors), "flank_low": float(flank_low),
           "flank_high": float(flank_high)}
    if not np.isfinite(h).any():
        return res
    peak = int(np.nanargmax(h))
    height = float(h[peak]) - base_z_m
    res["heap_height_m"] = height
    lo, hi = base_z_m + flank_low * height, base_z_m + flank_high * height
    flank = np.zeros(len(r), bool)
    flank[peak:] = np.isfinite(h[peak:]) & (h[peak:] >= lo) & (h[peak:] <= hi)
    toe = np.nonzero(np.isfinite(h[peak:]) & (h[peak:] < lo))[0]
    if len(toe):            # the flank ends at the toe: spheres strewn beyond it are not the heap
        flank[peak + toe[0]:] = False
    res["flank"] = flank
    if flank.sum() < 3:
        return res
    slope, intercept = np.polyfit(r[flank], h[flank], 1)
    res["fit_slope"], res["fit_intercept_m"] = float(slope), float(intercept)
    res["rms_m"] = float(np.sqrt(np.mean((intercept + slope * r[flank] - h[flank]) ** 2)))
    res["angle_deg"] = math.degrees(math.atan(-slope))
    return res


def plot_profile(path, results: dict[str, dict], title: str = "") -> None:
    """A PNG of one or more heap profiles (label → repose_angle result) with their fitted lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.0), dpi=120)
    for (label, res), colour in zip(results.items(), ("C0", "C3", "C2", "C1")):
        r, h, fl = res["r_m"], res["h_m"], res["flank"]
        ax.plot(r, h, "o", ms=3, color=colour, alpha=0.5, label=f"{label}: surface h(r)")
        ax.plot(r[fl], h[fl], "o", ms=4, color=colour)
        if np.isfinite(res["angle_deg"]):
            rr = np.array([r[fl].min(), r[fl].max()])
            ax.plot(rr, res["fit_intercept_m"] + res["fit_slope"] * rr, "-", color=colour, lw=2,
                    label=f"{label}: fit {res['angle_deg']:.2f}°")
    ax.axhline(next(iter(results.values()))["base_z_m"], color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("r [m]")
    ax.set_ylabel("surface height [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
