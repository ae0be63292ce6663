"""The (r, z) cell grid and the exact layer → cell mapping.

The grid spans r ∈ [0, r_w(domain bottom)] and z ∈ [domain bottom, throat
top].  Each burden surface becomes a graph over r in physical coordinates,
(xi·r_w(z), z) at the nodes, continued down the wall beyond its wall point
(outside the wall there is no burden), and `overlap.column_integrals`
gives every cell's volume under it exactly.  A layer's share of a cell is
the difference of its top and bottom surfaces.  Consecutive layers of one
dump and material are merged first (they have the same properties).

Mixing rule for cells holding several layers (documented in docs/physics.md),
with V_k the volume of layer k in the cell and s_k = V_k·(1 − ε_k) its solid
volume:
  porosity         ε  = 1 − Σ s_k / Σ V_k
  Sauter diameter  d  = Σ s_k / Σ (s_k / d_k)           (keeps the specific surface)
  shape factor     φ  = (Σ s_k / Σ (s_k / (φ_k·d_k))) / d
  ore fraction        = Σ s_k·f_ore,k / Σ s_k          (solid volume share of ore)
  particle density    = Σ s_k·ρ_p,k / Σ s_k
  material            = the material with the largest volume in the cell
Cells with no burden (free board) get ε = 1, d = φ = 0, material −1.

Heap segregation (charging/heap_segregation.py) shifts a layer's inverse Sauter diameter by
δ_i at the nodes.  A group's shift in a cell is its thickness-weighted nodal mean
δ̄_i = Σ_l Δζ_l,i·δ_l,i / Σ_l Δζ_l,i over the group's layers, taken at the cell centre's
relative radius xi = r_c / r_w(z_c); the cell's s_k/d_k is then s_k·(1/d32 + δ̄).  The
specific surface summed over the grid matches the layers' own to the grid's resolution
(tests/test_heap_segregation.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from charging.burden import Burden
from charging.geometry import Throat

from .overlap import column_integrals


@dataclass
class CellGrid:
    r_edges_m: np.ndarray
    z_edges_m: np.ndarray

    @classmethod
    def for_throat(cls, throat: Throat, nr: int, nz: int) -> "CellGrid":
        return cls(np.linspace(0.0, throat.max_radius_m, nr + 1),
                   np.linspace(throat.domain_bottom_m, throat.top_m, nz + 1))

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.r_edges_m) - 1, len(self.z_edges_m) - 1

    def cell_volumes_m3(self) -> np.ndarray:
        ring = math.pi * np.diff(self.r_edges_m**2)
        return np.outer(ring, np.diff(self.z_edges_m))

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        return 0.5 * (self.r_edges_m[1:] + self.r_edges_m[:-1]), 0.5 * (self.z_edges_m[1:] + self.z_edges_m[:-1])


def surface_polyline(throat: Throat, xi: np.ndarray, z: np.ndarray, r_max: float) -> tuple[np.ndarray, np.ndarray]:
    """The surface as a graph over r, continued along the wall to r_max."""
    r = xi * throat.wall_radius(z)
    rs, zs = [r], [z]
    z_end = float(z[-1])
    if z_end > throat.throat_bottom_m and r_max > throat.radius_m:
        rs.append([throat.radius_m])
        zs.append([throat.throat_bottom_m])
    if r_max > float(r[-1]) + 1e-12:
        rs.append([r_max])
        zs.append([throat.domain_bottom_m])
    return np.concatenate(rs), np.concatenate(zs)


def surface_volume_under(throat: Throat, grid: CellGrid, xi, z) -> np.ndarray:
    rp, zp = surface_polyline(throat, xi, z, float(grid.r_edges_m[-1]))
    return 2.0 * math.pi * column_integrals(rp, zp, grid.r_edges_m, grid.z_edges_m)


def layer_groups(burden: Burden) -> list[tuple[int, int]]:
    """(first, last) layer indices of runs with the same dump and material."""
    groups = []
    start = 0
    for k in range(1, len(burden.info) + 1):
        if k == len(burden.info) or (burden.info[k].dump, burden.info[k].material) != (
                burden.info[start].dump, burden.info[start].material):
            groups.append((start, k - 1))
            start = k
    return groups


def cell_xi(burden: Burden, grid: CellGrid) -> np.ndarray:
    """The relative radius xi = r_c / r_w(z_c) of the cell centres, clipped to [0, 1]."""
    rc, zc = grid.centres()
    return np.clip(rc[:, None] / burden.throat.wall_radius(zc)[None, :], 0.0, 1.0)


def group_shift_at_cells(burden: Burden, first: int, last: int, thickness: np.ndarray,
                         xi_cells: np.ndarray) -> np.ndarray | None:
    """δ̄(1/d32) of layers first..last at the cells [1/m] (module docstring), or None where none
    is segregated; ``thickness`` (layers × nodes) the layers' ζ thickness, ``xi_cells`` cell_xi."""
    layers = range(first, last + 1)
    if all(burden.info[k].size_shift is None for k in layers):
        return None
    num = np.zeros_like(burden.xi)
    den = np.zeros_like(burden.xi)
    for k in layers:
        den += thickness[k]
        if burden.info[k].size_shift is not None:
            num += thickness[k] * burden.info[k].size_shift[0]
    nodal = np.where(den > 0.0, num / np.where(den > 0.0, den, 1.0), 0.0)
    return np.interp(xi_cells, burden.xi, nodal)


def map_burden(burden: Burden, grid: CellGrid, layer_stack: dict | None = None) -> dict[str, np.ndarray]:
    """Cell fields of the burden (see the module docstring for the mixing rule).

    When `layer_stack` is a dict it is filled with the layers inside the cells, for a gas
    solve that resolves layers thinner than a cell: `fractions` (G, nr, nz), each
    material's share of the cell's burden volume, and its `porosity`, `diameter_m`,
    `shape_factor` (G,).  Layers of one material are merged: both the series rule
    (Σ φ_k·f_k) and the parallel rule (Σ φ_k·K_k) are linear in the shares φ_k of layers
    with the same properties, so the merge is exact and G is the number of materials."""
    t = burden.throat
    nmat = len(burden.materials)
    shape = grid.shape
    vol_mat = np.zeros((nmat,) + shape)
    solid = np.zeros(shape)
    inv_d = np.zeros(shape)
    inv_phid = np.zeros(shape)
    ore_solid = np.zeros(shape)
    solid_mass = np.zeros(shape)
    below = surface_volume_under(t, grid, burden.xi, burden.base_z)
    group_vols, group_mats = [], []
    shifted = set()   # the materials with a segregated group
    thickness = xi_cells = None
    if any(info.size_shift is not None for info in burden.info):
        thickness = np.maximum(np.diff(t.zeta(np.vstack([burden.base_z] + burden.tops)), axis=0), 0.0)
        xi_cells = cell_xi(burden, grid)
        solid_mat, surf_mat = np.zeros((nmat,) + shape), np.zeros((nmat,) + shape)   # Σ s, Σ s/d per material
    for first, last in layer_groups(burden):
        above = surface_volume_under(t, grid, burden.xi, burden.tops[last])
        v = np.maximum(above - below, 0.0)
        below = above
        m = burden.materials[burden.info[first].material]
        if layer_stack is not None:
            mi = burden.info[first].material
            if mi in group_mats:
                group_vols[group_mats.index(mi)] += v
            else:
                group_vols.append(v.copy())
                group_mats.append(mi)
        s = v * (1.0 - m.porosity)
        vol_mat[burden.info[first].material] += v
        solid += s
        shift = None if thickness is None else group_shift_at_cells(burden, first, last, thickness, xi_cells)
        surf = s / m.sauter_diameter_m if shift is None else s * (1.0 / m.sauter_diameter_m + shift)
        if thickness is not None:
            if shift is not None:
                shifted.add(burden.info[first].material)
            solid_mat[burden.info[first].material] += s
            surf_mat[burden.info[first].material] += surf
        inv_d += surf
        inv_phid += surf / m.shape_factor
        ore_solid += s * m.ore_solid_fraction
        solid_mass += s * m.particle_density_kg_m3
    burden_vol = vol_mat.sum(axis=0)
    cell_vol = grid.cell_volumes_m3()
    interior = surface_volume_under(t, grid, burden.xi, np.full_like(burden.xi, t.top_m))
    filled = burden_vol > 1e-12 * cell_vol
    safe = np.where(filled, 1.0, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        porosity = np.where(filled, 1.0 - solid / np.where(filled, burden_vol, 1.0), 1.0)
        d32 = np.where(filled, solid / np.where(filled, inv_d, 1.0), 0.0)
        phi = np.where(filled, (solid / np.where(filled, inv_phid, 1.0)) / np.where(filled, d32, 1.0), 0.0)
        ore = np.where(filled, ore_solid / np.where(filled, solid, 1.0), 0.0)
        rho_p = np.where(filled, solid_mass / np.where(filled, solid, 1.0), 0.0)
    material = np.where(filled, np.argmax(vol_mat, axis=0), -1).astype(np.int32)
    if layer_stack is not None:
        share = np.where(filled, 1.0 / np.where(filled, burden_vol, 1.0), 0.0)
        mats = [burden.materials[i] for i in group_mats]
        layer_stack["fractions"] = np.array(group_vols).reshape((-1,) + shape) * share
        layer_stack["porosity"] = np.array([m.porosity for m in mats])
        layer_stack["diameter_m"] = np.array([m.sauter_diameter_m for m in mats])
        if shifted:   # a segregated material's diameter per cell: (G, nr, nz)
            d_g = np.broadcast_to(layer_stack["diameter_m"][:, None, None], (len(mats),) + shape).copy()
            for g, mi in enumerate(group_mats):
                if mi in shifted:
                    srf = surf_mat[mi]
                    d_g[g] = np.where(srf > 0.0, solid_mat[mi] / np.where(srf > 0.0, srf, 1.0), d_g[g])
            layer_stack["diameter_m"] = d_g
        layer_stack["shape_factor"] = np.array([m.shape_factor for m in mats])
        layer_stack["particle_density_kg_m3"] = np.array([m.particle_density_kg_m3 for m in mats])
    return {
        "porosity": porosity,
        "sauter_diameter_m": d32 * safe,
        "shape_factor": phi * safe,
        "ore_fraction": ore,
        "particle_density_kg_m3": rho_p,
        "material": material,
        "burden_fraction": burden_vol / cell_vol,
        "interior_fraction": interior / cell_vol,
        "burden_volume_m3": burden_vol,
    }
