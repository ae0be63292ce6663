"""The initial bed of a DEM cycle: frozen support parcels in the top of the profile bed.

The support is what the first dump lands on.  It is not the bed: the cell fields below the
charged dumps stay the layer bed's (coupling.particle_fields), and nothing lies under it but
empty shaft down to the domain bottom.  So it must hold every parcel, and it has two parts:

* **The seal**: the two lowest layers at every radius, which never thaw.  Spheres of
  diameter d on coaxial shells at most L = 0.75·d apart, from one touching the wall to one
  touching the pole (a periodic sector) or to a sphere on the axis (360°), at most L apart
  along each shell, in two layers 0.5·d apart, the upper turned by half a spacing.  The
  seal's spheres overlap one another; they never move, and frozen–frozen pairs exert no
  force (charging.dem.neighbours).  The largest opening of one layer, a square of side L,
  lets through a sphere of radius L/√2 − d/2 = 0.03·d, an eighth of the smallest parcel's
  radius (d is at most 2.2 × the smallest parcel diameter by default): a parcel would have to be
  squeezed by 87 % of its radius to pass one layer, and the second layer's openings lie
  offset from the first layer's (turned by half a spacing).  A chosen d
  (dem.support_diameter_ratio) may be up to 4 × the smallest parcel diameter: an opening of
  0.24 of the smallest parcel's radius, a squeeze of 76 %.
* **Above the seal**: the lattice of earlier versions, spheres 1.001·d apart (no two touch:
  they may thaw and move), on m shells Δr = (R − d/2)/m ≥ 1.001·d apart from the wall
  inward, in horizontal layers 0.866·1.001·d apart with every other layer turned by half
  a spacing and a sphere on the axis in every other layer (held like the seal: never
  thawed or banked, and left out of the surface estimates, module charging.dem_bed).  Its openings (0.21·d in a
  square of side 1.001·d, 0.5·d around the axis in a layer without the axis sphere,
  the gap to the pole) do let small parcels in; the seal stops them.  A site closer than
  1.001·d to a seal site (where the seal steps up with a sloping surface) is left out.

Until 2026-12-15 the whole support was the second kind, with its lowest layer (the code
said two) never thawing: parcels fell through it at the axis, at the pole of a sector and,
squeezed by a heavy parcel landing on them, elsewhere (docs/physics.md, "The initial bed").
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from .dem.particles import Particles
from .dem.sector import _rotate_xy

#: the seal's site spacing and layer spacing, in support diameters
SEAL_SPACING = 0.75
SEAL_LAYER_GAP = 0.5


def support_diameter_m(classes, ratio: float | None = None) -> float:
    """d = `ratio` (dem.support_diameter_ratio) × the smallest parcel diameter if given, else
    2.2 × the smallest parcel diameter, at most the smallest of the materials' largest."""
    d_min = min(c.diameter_m for cl in classes.values() for c in cl)
    if ratio is not None:
        return float(ratio) * d_min
    return min(2.2 * d_min, min(max(c.diameter_m for c in cl) for cl in classes.values()))


def _shell_sites(r: float, per_tile: int, tiles: int, sector_deg: float, z: float, half_turn: bool) -> np.ndarray:
    """`per_tile` × `tiles` sites evenly on the circle of radius r at height z (one on the
    axis for r = 0), turned by half a spacing if `half_turn`.  The count is a multiple of
    the sector's tiles, so that a shell's image across the seam is its own sites; a sector
    keeps the sites k < per_tile by index, not by angle (a site at θ = Θ computed through
    arctan2 may land a rounding error inside it)."""
    if r <= 0.0:
        return np.array([[0.0, 0.0, z]])
    n = tiles * max(per_tile, 1)
    k = np.arange(n // tiles if sector_deg < 360.0 else n)
    th = (k + (0.5 if half_turn else 0.0)) * 2.0 * math.pi / n
    return np.column_stack([r * np.cos(th), r * np.sin(th), np.full(len(k), z)])


def _images(pos: np.ndarray, sector_deg: float) -> np.ndarray:
    """The sites and their images one sector turn either way (the neighbours across the seam)."""
    if sector_deg >= 360.0 or len(pos) == 0:
        return pos
    out = [pos]
    for sgn in (1.0, -1.0):
        img = pos.copy()
        _rotate_xy(img, np.full(len(pos), math.radians(sgn * sector_deg)))
        out.append(img)
    return np.vstack(out)


def lattice_bed(burden, classes: dict, depth_m: float, sector_deg: float,
                r_axis_m: float = 0.0, diameter_m: float | None = None) -> tuple[Particles, np.ndarray, np.ndarray]:
    """Frozen parcels filling the top `depth_m` of the bed (below its surface): the seal and
    the lattice above it (module docstring).  Each site takes the density and DEM material
    of the layer it lies in.  Returns (particles, material per parcel (case index), held
    mask: the seal and the spheres on the axis, which never thaw, are never banked and are
    left out of the surface estimates).  The packing is regular: no random draw.
    `diameter_m`: the support diameter d (default: `support_diameter_m(classes)`, the 2.2 rule)."""
    t = burden.throat
    surf = burden.surface()
    r_nodes = burden.radii(surf)
    dia = diameter_m if diameter_m is not None else support_diameter_m(classes)
    a = 0.5 * dia
    gap = 1.001 * dia     # spacing above the seal: those spheres do not touch (no δ = 0 contacts)
    dz = 0.866 * gap
    z_lo = max(float(surf.min()) - depth_m, t.throat_bottom_m)
    z_hi = float(surf.max())
    n_layers = int(max(z_hi - z_lo, 0.0) / dz) + 1
    tiles = max(int(round(360.0 / sector_deg)), 1)
    R = t.radius_m

    def surface_at(r):
        return np.interp(r, r_nodes, surf)

    def lowest_layer(r):
        """Index of the lowest lattice layer inside the slab at radius r."""
        return np.maximum(np.ceil((surface_at(r) - depth_m - (z_lo + 0.5 * gap)) / dz - 1e-9), 0).astype(np.int64)

    # the seal: shells at most L apart from the wall to the pole (sector) or the axis (360°)
    L = SEAL_SPACING * dia
    r_out = R - 1.001 * a
    r_in = r_axis_m + 1.001 * a if sector_deg < 360.0 else 0.0
    m_s = max(int(math.ceil((r_out - r_in) / L)), 1)
    seal_r = np.linspace(r_out, r_in, m_s + 1) if r_out > r_in else np.array([max(r_out, r_in)])
    seal = []
    for r in seal_r:
        z0 = z_lo + 0.5 * gap + float(lowest_layer(r)) * dz
        per_tile = math.ceil(2.0 * math.pi * r / (L * tiles))          # at most L apart
        for j in range(2):
            z = z0 + j * SEAL_LAYER_GAP * dia
            if z + a <= surface_at(r):
                seal.append(_shell_sites(r, per_tile, tiles, sector_deg, z, j == 1))
    seal = np.vstack(seal) if seal else np.zeros((0, 3))

    # above the seal: the lattice whose spheres do not touch
    m = max(int((R - 0.5 * gap) / gap), 1)
    s_r = (R - 0.5 * gap) / m
    radii = R - 0.5 * gap - s_r * np.arange(m)
    layers = z_lo + 0.5 * gap + np.arange(n_layers) * dz
    pts = [np.column_stack([np.zeros(len(layers[::2])), np.zeros(len(layers[::2])), layers[::2]])]
    idx = [np.arange(0, n_layers, 2)]
    for r in radii:
        per_tile = int(2.0 * math.pi * r / (gap * tiles))               # at least 1.001·d apart
        for j, z in enumerate(layers):
            pts.append(_shell_sites(r, per_tile, tiles, sector_deg, z, j % 2 == 1))
            idx.append(np.full(len(pts[-1]), j))
    pts, idx = np.vstack(pts), np.concatenate(idx)
    r = np.hypot(pts[:, 0], pts[:, 1])
    z = pts[:, 2]
    keep = (z + a <= surface_at(r)) & (idx >= lowest_layer(r) + 2)
    if sector_deg < 360.0:          # clear of the pole (360°: the axis sites stay)
        keep &= r >= r_axis_m + 0.5 * gap
    pts = pts[keep]
    if len(pts) and len(seal):
        near, _ = cKDTree(_images(seal, sector_deg)).query(pts, distance_upper_bound=gap)
        pts = pts[~np.isfinite(near)]
    # the spheres on the axis are held like the seal: a polar cell of the innermost ring is
    # narrower than a parcel, so a support sphere there, deep under the charged parcels around
    # it, would stand for the surface at the axis (charging.dem_bed, DemCharger.surface)
    on_axis = np.hypot(pts[:, 0], pts[:, 1]) < 1e-12
    held = np.concatenate([np.ones(len(seal), bool), on_axis])
    pts = np.vstack([seal, pts])
    r, z = np.hypot(pts[:, 0], pts[:, 1]), pts[:, 2]
    layer = np.zeros(len(pts), np.int64)
    for k in range(len(burden.info)):
        layer[z > np.interp(r, burden.radii(burden.bottom_of(k)), burden.bottom_of(k))] = k
    mat = np.array([burden.info[k].material for k in layer], np.int64)
    ok = np.array([mm in classes for mm in mat], bool)          # a mixed layer: not represented by parcels
    # a seal site in such a layer stays (a hole in the seal would let parcels through), as
    # the first material with parcels: it never moves, and only its contacts see the material
    mat[held & ~ok] = next(iter(classes))
    ok |= held
    pts, mat, held = pts[ok], mat[ok], held[ok]
    if len(pts) == 0:
        return Particles.empty(), np.zeros(0, np.int64), np.zeros(0, bool)
    rho = np.array([classes[mm][0].density_kg_m3 for mm in mat])
    dm = np.array([classes[mm][0].dem_material for mm in mat], np.int32)
    p = Particles.create(pts, radius_m=a, density_kg_m3=rho, material=dm, frozen=True, dump_id=0)
    return p, mat, held
