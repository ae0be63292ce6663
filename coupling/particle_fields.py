"""Cell fields from particles (the DEM path): porosity, Sauter diameter, shape, ore fraction.

Volume binning on the axisymmetric (r, z) cell grid:

* every parcel's volume V_i = (4/3)·π·R_i³ is spread over the cells by K fixed sample
  points in its sphere (K = 32, the same quasi-uniform set for every parcel), so a parcel
  larger than a cell shares its volume correctly;
* because parcels may be as large as cells (coarse-graining), the solid volume S and the
  cell volume under the surface V are both summed over a window of (2·h_r + 1) ×
  (2·h_z + 1) cells around each cell, h = ceil(d_parcel,mean / (2·cell size)); then
  ε = 1 − S_window / V_window (a box-filtered solid fraction);
* cells cut by the burden surface z_s(r): the cell volume counted in V is the part below
  the surface, π·(r₂² − r₁²)·clip(z_s(r_c) − z₁, 0, Δz); a cell with nothing below the
  surface is free board (ε = 1, as on the fast path);
* Sauter diameter d₃₂ = Σ V_i / Σ (V_i / d_i), with d_i the TRUE particle diameter of
  the parcel's class (the gas sees the particles, not the parcels); shape factor
  φ = (Σ V_i / Σ (V_i/(φ_i d_i))) / d₃₂; ore fraction = ore solid volume / solid volume;
  all with the same window;
* where the parcels' bed has a floor (the initial bed was turned into parcels only
  to `dem.initial_bed_depth_m`), cells lower than one window above that floor keep the
  layer-mapped fields of the fast path; the floor is the bottom of the connected stack of
  parcels in the column (`bed_floor`), so a parcel that fell through to the bottom of the
  domain does not open a near-void column between itself and the bed;
* `dem.bed_porosity = "materials"`: the porosity of the cells filled from parcels is the
  materials' own bed porosity ε_k (the case's, the profile model's), blended by the window's
  solid volume S_k of each material with the grid's mixing rule,
  1 − ε = Σ S_k / Σ (S_k / (1 − ε_k)); the parcels still give d, φ, ore fraction, where the
  bed is, and which cells are near-void.  Coarse spheres pack to ε ≈ 0.40 where the case's
  lumps have 0.44–0.48 (docs/validation.md, "Where the centre gas goes"), so the default,
  "parcels", gives the DEM's packing to the gas and "materials" the case's;
* the surface is the upper envelope of the parcels, so a cell just under it may hold no
  parcel centre's volume: such burden cells (and any with ε > EPS_MAX) get ε = EPS_MAX =
  0.95, a near-void the gas passes freely, with the layer's d, φ and ore fraction; a
  window that holds more solid than the densest packing allows (ε < EPS_MIN = 0.26: a
  parcel larger than the window, or a cell cut by the surface) is capped at 0.26.
A sector of Θ degrees holds Θ/360 of every ring's volume.
"""

from __future__ import annotations

import math

import numpy as np

from charging import exact

K_POINTS = 32
EPS_MAX = 0.95
EPS_MIN = 0.26   # the densest packing of equal spheres (FCC): a window that holds more solid
                 # (parcels larger than the window, cells cut by the surface) is capped here


def ball_points(k: int = K_POINTS) -> np.ndarray:
    """k fixed points uniformly distributed in the unit ball (deterministic)."""
    rng = np.random.default_rng(20261214)
    pts = []
    while len(pts) < k:
        p = rng.uniform(-1.0, 1.0, 3)
        if exact.dot(p, p) <= 1.0:
            pts.append(p)
    pts = np.array(pts)
    return pts - pts.mean(axis=0)       # centred: the volume's centroid is the sphere's


def _window_sum(a: np.ndarray, hr: int, hz: int) -> np.ndarray:
    """Sum of a over the (2hr+1) × (2hz+1) window around each cell (clipped at the edges)."""
    c = np.pad(np.cumsum(np.cumsum(a, axis=0), axis=1), ((1, 0), (1, 0)))
    nr, nz = a.shape
    i = np.arange(nr)
    j = np.arange(nz)
    i0, i1 = np.clip(i - hr, 0, nr), np.clip(i + hr + 1, 0, nr)
    j0, j1 = np.clip(j - hz, 0, nz), np.clip(j + hz + 1, 0, nz)
    return c[i1][:, j1] - c[i0][:, j1] - c[i1][:, j0] + c[i0][:, j0]


def bin_particles(r_edges_m, z_edges_m, position_m, radius_m, true_diameter_m, shape_factor, ore_fraction,
                  particle_density_kg_m3, material, n_materials: int, surface_z_m: np.ndarray,
                  sector_deg: float = 360.0, material_porosity=None) -> dict[str, np.ndarray]:
    """Particle cell fields; see the module docstring.  surface_z_m at the cell-centre radii.
    With `material_porosity` (the bed porosity of each material, n_materials) the result also
    holds "porosity_materials", the materials' porosity blended by the window's solid shares."""
    r_edges_m = np.asarray(r_edges_m, float)
    z_edges_m = np.asarray(z_edges_m, float)
    nr, nz = len(r_edges_m) - 1, len(z_edges_m) - 1
    share = sector_deg / 360.0
    ring = math.pi * np.diff(r_edges_m**2) * share
    dz = np.diff(z_edges_m)
    below = np.clip(surface_z_m[:, None] - z_edges_m[None, :-1], 0.0, dz[None, :])
    v_below = ring[:, None] * below
    out = {k: np.zeros((nr, nz)) for k in ("solid", "inv_d", "inv_phid", "ore", "mass")}
    by_mat = np.zeros((n_materials, nr, nz))
    n = len(radius_m)
    counts = np.zeros((nr, nz))
    if n:
        pts = ball_points()
        vol = (4.0 / 3.0) * math.pi * radius_m**3 / len(pts)
        x = position_m[:, None, 0] + radius_m[:, None] * pts[None, :, 0]
        y = position_m[:, None, 1] + radius_m[:, None] * pts[None, :, 1]
        z = position_m[:, None, 2] + radius_m[:, None] * pts[None, :, 2]
        r = np.hypot(x, y).ravel()
        ir = np.clip(np.searchsorted(r_edges_m, r, side="right") - 1, 0, nr - 1)
        iz = np.clip(np.searchsorted(z_edges_m, z.ravel(), side="right") - 1, 0, nz - 1)
        flat = ir * nz + iz
        w = np.repeat(vol, len(pts))
        rep = lambda a: np.repeat(np.asarray(a, float), len(pts))  # noqa: E731
        size = nr * nz
        out["solid"] = np.bincount(flat, w, size).reshape(nr, nz)
        out["inv_d"] = np.bincount(flat, w / rep(true_diameter_m), size).reshape(nr, nz)
        out["inv_phid"] = np.bincount(flat, w / (rep(shape_factor) * rep(true_diameter_m)), size).reshape(nr, nz)
        out["ore"] = np.bincount(flat, w * rep(ore_fraction), size).reshape(nr, nz)
        out["mass"] = np.bincount(flat, w * rep(particle_density_kg_m3), size).reshape(nr, nz)
        mats = np.repeat(np.asarray(material, np.int64), len(pts))
        by_mat = np.bincount(mats * size + flat, w, n_materials * size).reshape(n_materials, nr, nz)
        counts = np.bincount(flat, None, size).reshape(nr, nz)
        d_mean = 2.0 * float(np.mean(radius_m))
    else:
        d_mean = 0.0
    dr = float(np.min(np.diff(r_edges_m)))
    dzm = float(np.min(dz))
    hr = int(math.ceil(0.5 * d_mean / dr)) if n else 0
    hz = int(math.ceil(0.5 * d_mean / dzm)) if n else 0
    sw = {k: _window_sum(v, hr, hz) for k, v in out.items()}
    vw = _window_sum(v_below, hr, hz)
    filled = (v_below > 0.0) & (sw["solid"] > 0.0)
    one = np.where(filled, 1.0, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        porosity = np.where(filled, 1.0 - sw["solid"] / np.where(filled, vw, 1.0), 1.0)
        d32 = np.where(filled, sw["solid"] / np.where(filled, sw["inv_d"], 1.0), 0.0)
        phi = np.where(filled, sw["solid"] / np.where(filled, sw["inv_phid"], 1.0) / np.where(filled, d32, 1.0), 0.0)
        ore = np.where(filled, sw["ore"] / np.where(filled, sw["solid"], 1.0), 0.0)
        rho = np.where(filled, sw["mass"] / np.where(filled, sw["solid"], 1.0), 0.0)
    capped = filled & (porosity < EPS_MIN)
    porosity = np.where(capped, EPS_MIN, np.minimum(porosity, 1.0))
    material_out = np.where(filled, np.argmax(by_mat, axis=0), -1).astype(np.int32) if n else np.full((nr, nz), -1, np.int32)
    res = {"porosity": porosity, "sauter_diameter_m": d32 * one, "shape_factor": phi * one, "ore_fraction": ore,
           "particle_density_kg_m3": rho, "material": material_out, "window_cells": np.array([hr, hz]),
           "parcel_count_points": counts, "solid_volume_m3": out["solid"], "capped_cells": int(capped.sum())}
    if material_porosity is not None:
        res["porosity_materials"] = blended_porosity(
            np.stack([_window_sum(by_mat[k], hr, hz) for k in range(n_materials)]), material_porosity, filled)
    return res


def blended_porosity(solid_by_material_m3: np.ndarray, material_porosity, filled: np.ndarray) -> np.ndarray:
    """1 − ε = Σ S_k / Σ (S_k / (1 − ε_k)) where `filled` (the grid's mixing rule, coupling/grid.py,
    for the solid volumes S_k of the materials in a cell); 1 (free board) elsewhere."""
    eps_k = np.asarray(material_porosity, float).reshape((-1,) + (1,) * (solid_by_material_m3.ndim - 1))
    solid = solid_by_material_m3.sum(axis=0)
    bulk = (solid_by_material_m3 / (1.0 - eps_k)).sum(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(filled & (bulk > 0.0), 1.0 - solid / np.where(bulk > 0.0, bulk, 1.0), 1.0)


def bed_floor(position_m, radius_m, r_edges_m) -> np.ndarray:
    """Bottom of the parcels' bed per radial cell column (+inf where there is none).

    The lowest bottom z − R of the column's parcels (centre in the column) that belong to the
    bed: the connected stack that reaches down from the column's highest parcel.  The stack
    is built from every parcel whose sphere reaches into the column (r + R > r₁, r − R < r₂),
    so a sparse column is joined through its neighbours; going down, a parcel joins it while
    its top z + R lies within the largest parcel radius of the stack's bottom.  A parcel
    that fell through the support to the bottom of the domain, with free space between it
    and the bed, is not part of the stack: counting it would put the floor there and turn
    every cell between it and the support into parcel fields, i.e. near-void (ε = EPS_MAX),
    a chimney the gas would take."""
    nr = len(r_edges_m) - 1
    floor = np.full(nr, np.inf)
    if not len(radius_m):
        return floor
    pos, rad = np.asarray(position_m, float), np.asarray(radius_m, float)
    r = np.hypot(pos[:, 0], pos[:, 1])
    ir = np.clip(np.searchsorted(r_edges_m, r, side="right") - 1, 0, nr - 1)
    bottom, top = pos[:, 2] - rad, pos[:, 2] + rad
    gap = float(rad.max())
    for i in range(nr):
        own = ir == i
        if not own.any():
            continue
        near = np.flatnonzero((r + rad > r_edges_m[i]) & (r - rad < r_edges_m[i + 1]))
        if not len(near):           # own parcels only beyond the grid's outer edge (clipped into it)
            floor[i] = float(np.min(bottom[own]))
            continue
        order = near[np.argsort(-top[near], kind="stable")]
        reach = np.minimum.accumulate(bottom[order])            # the stack's bottom after each parcel
        joins = top[order][1:] >= reach[:-1] - gap
        cut = int(np.argmin(joins)) if not joins.all() else len(order) - 1
        in_stack = own & (bottom >= reach[cut])
        if in_stack.any():          # else only strays of its own: the column keeps the layer fields
            floor[i] = float(np.min(bottom[in_stack]))
    return floor


def merge_with_layers(layer_cells: dict, dem_cells: dict, z_edges_m, floor_z_m: np.ndarray, window_z: int,
                      bed_porosity: str = "parcels") -> dict:
    """Particle fields above the parcels' floor (plus one window), the layer fields below.
    bed_porosity "materials": those cells take `dem_cells["porosity_materials"]`; near-void
    cells are still found from the parcels' own porosity."""
    z_lo = np.asarray(z_edges_m)[:-1]
    dz = float(np.min(np.diff(z_edges_m)))
    use = z_lo[None, :] >= (floor_z_m[:, None] + (window_z + 1) * dz)
    # the free board above the surface is free board in both
    burden = layer_cells["burden_fraction"] > 0.0
    void = use & burden & (dem_cells["porosity"] > EPS_MAX)
    dem_ok = use & ~void
    out = dict(layer_cells)
    for k in ("porosity", "sauter_diameter_m", "shape_factor", "ore_fraction", "particle_density_kg_m3", "material"):
        out[k] = np.where(dem_ok, dem_cells[k], layer_cells[k])
    if bed_porosity == "materials":
        out["porosity"] = np.where(dem_ok, dem_cells["porosity_materials"], out["porosity"])
    elif bed_porosity != "parcels":
        raise ValueError(f"bed_porosity must be 'parcels' or 'materials', got {bed_porosity!r}")
    out["porosity"] = np.where(void, EPS_MAX, out["porosity"])
    out["from_particles"] = (dem_ok.astype(np.int8) + 2 * void.astype(np.int8))   # 1: parcels, 2: near-void
    return out
