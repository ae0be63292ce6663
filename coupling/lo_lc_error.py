"""The standard error of a DEM cycle's Lo/Lc at each station (summary.json's ``lo_lc_se``).

The stock line at r is the mean, over the radial bin's polar cells, of each cell's highest parcel
top (charging/dem_surface.py), and a layer's thickness is the mean of its cells'
(`charging.dem_surface.dump_cell_thickness`).  Its spread over the cells gives the mean's
standard error, and Lo/Lc, a ratio of two such means, carries it on (the delta method).  Checked
against many draws of hand-made cells (tests/test_lo_lc_error.py) and against the scatter between
seeds, which it was not fitted to (docs/physics.md, "What the scatter above the floor is").
"""

from __future__ import annotations

import numpy as np


def bin_moments(ore_cells: np.ndarray, coke_cells: np.ndarray, min_coke_m: float) -> np.ndarray:
    """Per radial bin, from its polar cells ((bins, cells) thickness [m], NaN: no cell there;
    charging.dem_surface.dump_cell_thickness): the mean ore and coke thickness ō, c̄ over the n
    cells that hold both, and the variances of those means and their covariance, s_o²/n,
    s_c²/n, s_oc/n (sample moments).  (bins, 5); NaN rows where fewer than two cells hold both
    layers, or c̄ < min_coke_m."""
    out = np.full((len(ore_cells), 5), np.nan)
    for i, (o, c) in enumerate(zip(ore_cells, coke_cells)):
        ok = np.isfinite(o) & np.isfinite(c)
        n = int(ok.sum())
        if n < 2:
            continue
        o, c = o[ok], c[ok]
        om, cm = float(np.mean(o)), float(np.mean(c))
        if not cm >= min_coke_m:
            continue
        out[i] = (om, cm, float(np.var(o, ddof=1)) / n, float(np.var(c, ddof=1)) / n,
                  float(np.sum((o - om) * (c - cm))) / (n - 1) / n)
    return out


def ratio_standard_error(m: np.ndarray) -> np.ndarray:
    """The standard error of ō/c̄ from rows of `bin_moments` (ō, c̄, V_o, V_c, C_oc), to first
    order (the delta method): se² = (V_o − 2 R C_oc + R² V_c) / c̄², R = ō/c̄."""
    m = np.atleast_2d(m)
    r = m[:, 0] / m[:, 1]
    return np.sqrt(np.maximum(m[:, 2] - 2.0 * r * m[:, 4] + r * r * m[:, 3], 0.0)) / m[:, 1]


def lo_lc_standard_error(ore_cells: np.ndarray, coke_cells: np.ndarray, min_coke_m: float) -> np.ndarray:
    """Per radial bin, the standard error of its Lo/Lc = ō/c̄ from its polar cells
    (`bin_moments`, `ratio_standard_error`); NaN where `bin_moments` has none."""
    return ratio_standard_error(bin_moments(ore_cells, coke_cells, min_coke_m))


def station_standard_error(moments: np.ndarray, r_max_m: float, radii: np.ndarray) -> np.ndarray:
    """The standard error of Lo/Lc at the stations, from `bin_moments` at the centres of equal
    radial bins over [0, r_max_m].  A station's thickness is linear between the two bins with
    moments around it, w·(bin a) + (1 − w)·(bin b) (flat beyond the end ones), as the stock line
    is (`surface_at_nodes`), so its means' variances are w²V_a + (1 − w)²V_b (the cells of two
    bins are apart) and its ratio's error follows (`ratio_standard_error`).  Between two bins
    that is less than either bin's own error: halfway, 1/√2 of it.  NaN where no bin has
    moments."""
    ok = np.flatnonzero(np.isfinite(moments[:, 0]))
    out = np.full(len(radii), np.nan)
    if len(ok) == 0:
        return out
    centres = (ok + 0.5) * r_max_m / len(moments)
    for j, r in enumerate(radii):
        k = int(np.searchsorted(centres, r))
        if k == 0 or k == len(ok):
            row = moments[ok[min(k, len(ok) - 1)]]
        else:
            w = (centres[k] - r) / (centres[k] - centres[k - 1])        # the weight of the bin inside
            a, b = moments[ok[k - 1]], moments[ok[k]]
            row = np.concatenate([w * a[:2] + (1.0 - w) * b[:2], w * w * a[2:] + (1.0 - w) ** 2 * b[2:]])
        out[j] = ratio_standard_error(row)[0]
    return out


def lo_lc_se(cycle_record: dict, ore_cells: np.ndarray, coke_cells: np.ndarray, min_coke_m: float, r_max_m: float,
             radii: np.ndarray) -> list:
    """A DEM cycle's ``lo_lc_se``: each station's standard error of Lo/Lc from the polar cells of
    the bins around it (`bin_moments`, `station_standard_error`); None where the station has no
    Lo/Lc or no bin has moments.  Checked against the scatter between seeds, which it was not
    fitted to (docs/physics.md, "What the scatter above the floor is")."""
    se = station_standard_error(bin_moments(ore_cells, coke_cells, min_coke_m), r_max_m, radii)
    return [None if lo is None or not np.isfinite(e) else float(e) for lo, e in zip(cycle_record["lo_lc"], se)]
