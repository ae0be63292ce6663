"""The burden surface taken from particles: z(r) and z(r, θ).

The surface of a bed of spheres at (r, θ) is the top of the highest sphere above that
point.  Per cell of a polar grid (radial bin × azimuthal sector) the surface height is
max(z_i + R_i) over the particles whose centres lie in the cell (cells about 30° wide in
any sector, `surface_sectors`); z(r) is the mean of the sectors' heights (sectors without particles are left out), and bins without any
particle are filled by linear interpolation from their neighbours (at the ends: the
nearest); with a periodic sector, so are the bins inside its pole's reach
(`surface_at_nodes`, r_min_m).  Bins narrower than a parcel give a noisy surface; the
default is 24 bins over the throat radius.
"""

from __future__ import annotations

import math

import numpy as np


def polar_surface(position_m: np.ndarray, radius_m: np.ndarray, r_max_m: float, n_bins: int,
                  n_sectors: int = 12, sector_deg: float = 360.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(r bin centres [m], z(r) [m], z(r, θ) [m] (n_bins, n_sectors), NaN where empty)."""
    edges = np.linspace(0.0, r_max_m, n_bins + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    zmap = np.full((n_bins, n_sectors), np.nan)
    if len(position_m) == 0:
        return centres, np.full(n_bins, np.nan), zmap
    x, y, z = position_m[:, 0], position_m[:, 1], position_m[:, 2]
    r = np.hypot(x, y)
    ib = np.clip((r / r_max_m * n_bins).astype(np.int64), 0, n_bins - 1)
    th = np.mod(np.arctan2(y, x), 2.0 * math.pi)
    js = np.clip((th / math.radians(sector_deg) * n_sectors).astype(np.int64), 0, n_sectors - 1)
    flat = ib * n_sectors + js
    top = np.full(n_bins * n_sectors, -np.inf)
    np.maximum.at(top, flat, z + radius_m)
    top[~np.isfinite(top)] = np.nan
    zmap = top.reshape(n_bins, n_sectors)
    with np.errstate(invalid="ignore"):
        counts = np.sum(np.isfinite(zmap), axis=1)
        zr = np.where(counts > 0, np.nansum(np.nan_to_num(zmap, nan=0.0), axis=1) / np.maximum(counts, 1), np.nan)
    return centres, fill_gaps(zr), zmap


SURFACE_CELL_DEG = 30.0   # azimuthal width of the stock line's polar cells, whatever the sector


def surface_sectors(sector_deg: float) -> int:
    """Azimuthal cells of the stock-line estimate over a sector of `sector_deg`: cells about
    SURFACE_CELL_DEG wide (12 over 360°, 6 over a 180° sector), at least one.

    The cell's height is the top of its highest parcel, the maximum of the parcel tops in it,
    which grows with the number of parcels a cell holds.  Twelve cells over every sector, as
    before 2026-12-24, made a 180° sector's cells half as wide as the full furnace's: the same
    parcels read 0.05 m lower on average, 11 % of demo-dem's first coke layer (42.0 against
    47.1 m³ on the sector run's dump 1 parcels; 41.3 against 46.7 m³ on the full furnace's,
    docs/validation.md, "Off the axis: the surface estimate, then the descent")."""
    return max(1, int(round(sector_deg / SURFACE_CELL_DEG)))


def dump_cell_thickness(position_m: np.ndarray, radius_m: np.ndarray, dump_id: np.ndarray, dumps, r_max_m: float,
                        n_bins: int, sector_deg: float = 360.0, r_min_m: float = 0.0) -> np.ndarray:
    """Each of ``dumps``' (ascending dump numbers) vertical thickness per polar cell of the
    stock-line estimate, read off the parcels at one time: (len(dumps), n_bins, cells) [m].

    The top of the parcels of dumps up to k (every earlier dump and the bed, by ``dump_id``)
    less the top of those before k, cell by cell (`polar_surface`'s cells, `surface_sectors`
    of them per bin); NaN where either top has no parcel, and in the bins `surface_at_nodes`
    leaves out inside ``r_min_m``.  The stock line's z(r) is the mean of such cells' tops, so
    a layer's thickness at r is the mean of its cells here, and their spread over the cells is
    what makes it scatter between draws (coupling/lo_lc_error.py)."""
    ns = surface_sectors(sector_deg)
    dumps = [int(k) for k in dumps]
    tops = []
    for last in [dumps[0] - 1] + dumps:
        keep = dump_id <= last
        tops.append(polar_surface(position_m[keep], radius_m[keep], r_max_m, n_bins, n_sectors=ns,
                                  sector_deg=sector_deg)[2])
    h = np.diff(np.stack(tops), axis=0)
    h[:, _left_out(r_max_m, n_bins, r_min_m), :] = np.nan
    return h


def fill_gaps(z: np.ndarray) -> np.ndarray:
    """Linear interpolation over NaN entries (nearest value at the ends)."""
    ok = np.isfinite(z)
    if ok.all() or not ok.any():
        return z
    k = np.arange(len(z))
    return np.interp(k, k[ok], z[ok])


def _left_out(r_max_m: float, n_bins: int, r_min_m: float) -> np.ndarray:
    """The radial bins `surface_at_nodes` treats as empty: those whose outer edge is at most
    `r_min_m` (none when `r_min_m` is 0)."""
    return np.linspace(0.0, r_max_m, n_bins + 1)[1:] <= r_min_m if r_min_m > 0.0 else np.zeros(n_bins, bool)


def filled_below_m(r_max_m: float, n_bins: int, r_min_m: float) -> float:
    """The radius inside which `surface_at_nodes` returns no measured height [m].

    The bins left out (`_left_out`) take the height of the first bin kept, so every radius
    inside that bin's centre gets it (flat): there z(r) is a copy, not the parcels' surface.
    0 when nothing is left out (360°, the profile path)."""
    kept = np.nonzero(~_left_out(r_max_m, n_bins, r_min_m))[0]
    if len(kept) == 0:
        return float(r_max_m)
    return 0.0 if kept[0] == 0 else float((kept[0] + 0.5) * r_max_m / n_bins)


def surface_at_nodes(position_m, radius_m, node_r_m: np.ndarray, r_max_m: float, n_bins: int,
                     sector_deg: float = 360.0, r_min_m: float = 0.0) -> np.ndarray:
    """z(r) of the particles at the given radii (linear between bin centres, flat beyond).

    Bins whose outer edge is at most `r_min_m` are treated as empty and filled like any
    empty bin (from the nearest bin outside).  A periodic sector passes its pole's radius
    plus the largest parcel radius: a bin cut by the pole holds only the centres of parcels
    small enough to sit in the sliver next to it, often low ones down the pole's side, and
    its mean top lies far under the surface beside it (in demo-dem's 180° sector, 0.3-0.85 m
    under the next bin in cycles 2-3 before 2026-12-23)."""
    centres, zr, _ = polar_surface(position_m, radius_m, r_max_m, n_bins, n_sectors=surface_sectors(sector_deg),
                                   sector_deg=sector_deg)
    gone = _left_out(r_max_m, n_bins, r_min_m)
    if gone.any():
        zr = fill_gaps(np.where(gone, np.nan, zr))
    if not np.isfinite(zr).any():
        return np.full(len(node_r_m), -np.inf)
    return np.interp(node_r_m, centres, zr)
