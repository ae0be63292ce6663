"""The initial bed's support parcels (charging.dem_support.lattice_bed).

* No parcel that may thaw overlaps another, also across the seam of a periodic sector (a
  site at θ = Θ, the image of θ = 0, once slipped in by rounding: two coincident parcels at
  the first step of a 30° or 90° sector).  The seal's parcels overlap one another: they
  never thaw.
* Nothing passes the support: a voxel flood fill of the space a sphere's centre can reach
  (free = farther than R_support + ρ from every support centre, inside the wall, outside
  the pole) finds no path from above the support to below it for a sphere of half the
  smallest parcel's radius (a parcel squeezed by 50 %), at the axis or pole, mid-radius, the
  sector's seam and the wall.  The flood fill is checked first against a square lattice,
  whose opening is known in closed form.  The support before 2026-12-15 fails it (at the
  axis and the pole even for the unsqueezed parcel)."""

import copy
import dataclasses
import math

import numpy as np
import pytest

from cases import loads_case
from scipy import ndimage
from scipy.spatial import cKDTree

from charging.dem.sector import Sector
from charging.dem_support import lattice_bed
from coupling.model import build_model
from coupling.simulation import Simulation

from .conftest import ROOT


@pytest.fixture(scope="module")
def quick():
    model = build_model(loads_case((ROOT / "cases" / "demo-dem-quick.toml").read_text()))
    return model, Simulation(model).state.burden


def _images(pos, sector_deg):
    """The sites and their images one sector turn either way (the seam's neighbours)."""
    if sector_deg >= 360.0:
        return pos
    out = [pos]
    for sgn in (1.0, -1.0):
        a = math.radians(sgn * sector_deg)
        c, s = math.cos(a), math.sin(a)
        out.append(np.column_stack([c * pos[:, 0] - s * pos[:, 1], s * pos[:, 0] + c * pos[:, 1], pos[:, 2]]))
    return np.vstack(out)


@pytest.mark.parametrize("sector_deg", [30.0, 90.0, 180.0, 360.0])
def test_support_sites_never_overlap_across_the_seam(quick, sector_deg):
    model, burden = quick
    classes = model.charger.classes
    bed, mats, seal = lattice_bed(burden, classes, 0.6, sector_deg, r_axis_m=0.0 if
                                  sector_deg >= 360.0 else 0.3)
    assert len(bed) > 20 and len(mats) == len(bed) == len(seal) and 0 < seal.sum() < len(seal)
    pos = bed.position_m
    th = np.mod(np.arctan2(pos[:, 1], pos[:, 0]), 2 * math.pi)
    assert np.all(th < math.radians(sector_deg) + 1e-9)
    allp = _images(pos, sector_deg)
    d = np.linalg.norm(pos[~seal, None, :] - allp[None, :, :], axis=2)   # each parcel that may thaw
    d[d == 0.0] = np.inf                      # a site against itself
    assert d.min() >= 2.0 * bed.radius_m.max() * (1.0 - 1e-9), "two support parcels overlap"


def _passes(centres, a, rho, x0, y0, half, wall_r, pole_r=0.0, sector_deg=360.0):
    """True if a sphere of radius rho can go from above the spheres (radius a) to below
    them within the box |x − x0|, |y − y0| < half (voxels of rho/2; the box's sides closed)."""
    h = 0.5 * rho
    c = _images(centres, sector_deg)
    c = c[(np.abs(c[:, 0] - x0) < half + 2 * a) & (np.abs(c[:, 1] - y0) < half + 2 * a)]
    zs = np.arange(c[:, 2].min() - 2 * a - rho, c[:, 2].max() + 2 * a + rho, h)
    X, Y, Z = np.meshgrid(np.arange(x0 - half, x0 + half, h), np.arange(y0 - half, y0 + half, h), zs, indexing="ij")
    pts = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    dist, _ = cKDTree(c).query(pts, distance_upper_bound=a + rho)
    r = np.hypot(pts[:, 0], pts[:, 1])
    free = (~np.isfinite(dist) & (r <= wall_r - rho) & (r >= pole_r + rho)).reshape(X.shape)
    lab, _n = ndimage.label(free)
    return bool((set(np.unique(lab[:, :, -1])) & set(np.unique(lab[:, :, 0]))) - {0})


@pytest.mark.parametrize("spacing", [1.0, 1.2])
def test_the_flood_fill_finds_a_square_lattices_opening(spacing):
    """Spheres of diameter 1 on a square lattice of side s: the opening lets through a
    sphere of radius s/√2 − 1/2 (0.207 for s = 1, 0.349 for s = 1.2), not a larger one."""
    g = np.arange(-3, 4) * spacing
    X, Y = np.meshgrid(g, g)
    centres = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    opening = spacing / math.sqrt(2.0) - 0.5
    x0 = 0.5 * spacing
    assert _passes(centres, 0.5, 0.93 * opening, x0, x0, spacing, 1e9)
    assert not _passes(centres, 0.5, 1.07 * opening, x0, x0, spacing, 1e9)


@pytest.mark.parametrize("case, sector_deg, support_x", [("demo-dem-quick.toml", 360.0, None),
                                                         ("mio-1to3.toml", 360.0, None), ("mio-1to3.toml", 90.0, None),
                                                         ("demo-dem-quick.toml", 360.0, 4.0),
                                                         ("mio-1to3.toml", 90.0, 4.0)])
def test_no_squeezed_parcel_passes_the_support(case, sector_deg, support_x):
    """support_x: dem.support_diameter_ratio (its largest allowed value, 4) in place of the
    default rule (2.2, at most the smallest of the materials' largest parcels)."""
    text = (ROOT / "cases" / case).read_text()
    if support_x is not None:
        text = text.replace("[dem]\n", f"[dem]\nsupport_diameter_ratio = {support_x!r}\n", 1)
    model = build_model(loads_case(text))
    ch = model.charger
    d_min = min(c.diameter_m for cl in ch.classes.values() for c in cl)
    burden = Simulation(model).state.burden
    R = model.throat.radius_m
    d_big = max(c.diameter_m for cl in ch.classes.values() for c in cl)
    pole = Sector(sector_deg).r_min_m(1.2 * d_big) + 0.5 * d_big if sector_deg < 360.0 else 0.0
    bed, _mats, _seal = lattice_bed(burden, ch.classes, ch.initial_bed_depth_m, sector_deg, r_axis_m=pole,
                                    diameter_m=ch.support_diameter_m)
    a = float(bed.radius_m.max())
    if support_x is not None:   # the charger's own bed (its _start) gets the chosen diameter too
        assert a == pytest.approx(0.5 * support_x * d_min, rel=1e-12)
        if sector_deg >= 360.0:
            ch._start(burden)
            np.testing.assert_allclose(ch.all_particles().radius_m, a, rtol=1e-12)
    rho = 0.5 * 0.5 * d_min
    half = 3.0 * a
    th = math.radians(min(sector_deg, 180.0))
    windows = {"axis or pole": (pole + half, 0.0),
               "mid-radius": (0.5 * R * math.cos(0.5 * th), 0.5 * R * math.sin(0.5 * th)),
               "wall": ((R - half) * math.cos(0.5 * th), (R - half) * math.sin(0.5 * th))}
    if sector_deg < 360.0:
        windows["seam"] = (0.6 * R, 0.0)
    for name, (x0, y0) in windows.items():
        assert not _passes(bed.position_m, a, rho, x0, y0, half, R, pole, sector_deg), f"{name}: a parcel falls through"


def test_no_parcel_that_may_move_overlaps_another_when_the_first_dump_starts():
    """The never-thawed mask is the seal's, by pid, whatever order the engine keeps the
    parcels in: with the seal within the freeze depth (the quick scene at 6×), the parcels
    thawed before the first dump overlap nothing (a mask taken in the engine's order
    thawed seal parcels, which overlap each other, and the overlap guard stopped the run)."""
    from coupling.tradeoff import rung_text
    text = rung_text((ROOT / "cases" / "demo-dem-quick.toml").read_text(), "q.toml", {"dem.coarse_grain": 6.0})
    model = build_model(loads_case(text))
    ch = model.charger
    burden = Simulation(model).state.burden
    ch._start(burden)
    ch._unfreeze_top(burden)
    p = ch.engine.particles
    moving = p.frozen == 0
    assert moving.any() and not ch.support[p.pid[moving]].any()
    pairs = cKDTree(p.position_m).query_pairs(2.0 * float(p.radius_m.max()) * (1.0 - 1e-9), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    close = np.linalg.norm(p.position_m[i] - p.position_m[j], axis=1) < (p.radius_m[i] + p.radius_m[j]) * (1.0 - 1e-9)
    assert not np.any(close & (moving[i] | moving[j])), "a parcel that may move overlaps another"


def test_the_seal_stays_whole_in_a_layer_without_parcels():
    """A layer whose material has no parcel classes (a mixed layer) gets no support parcels
    above the seal, but the seal keeps every site there (as the first material with
    parcels): a hole in it would let parcels through."""
    model = build_model(loads_case((ROOT / "cases" / "mio-1to3.toml").read_text()))
    ch = model.charger
    burden = Simulation(model).state.burden
    full, mats, seal = lattice_bed(burden, ch.classes, ch.initial_bed_depth_m, 360.0)
    assert set(mats.tolist()) == {1}              # the support lies in the top layer (sinter)
    mixed = copy.deepcopy(burden)                 # the top layer relabelled as a material without parcels
    mixed.info[-1] = dataclasses.replace(mixed.info[-1], material=99)
    part, mats_p, seal_p = lattice_bed(mixed, ch.classes, ch.initial_bed_depth_m, 360.0)
    assert seal_p.all() and set(mats_p.tolist()) == {next(iter(ch.classes))}
    np.testing.assert_array_equal(part.position_m, full.position_m[seal])


def test_the_surface_at_the_axis_is_the_charged_layers_not_a_support_sphere():
    """A flat layer of charged parcels over the support (a triangular grid without the nodes
    in the first polar cell, 0°-30° of the innermost ring, where the support's spheres on the
    axis are: the layer's neighbouring parcels cover it): the parcels' surface is the layer's
    top at every node, the axis included.  With the axis spheres
    counted, that cell's top was the support's, 0.2-0.4 m lower, and pulled the axis down
    (mio-1to3, 2026-12-15: -0.445 m instead of -0.354 m)."""
    from charging.dem.particles import Particles
    model = build_model(loads_case((ROOT / "cases" / "mio-1to3.toml").read_text()))
    ch = model.charger
    burden = Simulation(model).state.burden
    ch._start(burden)
    support = ch.all_particles()
    z_layer = float(np.max(support.position_m[:, 2] + support.radius_m)) + 0.3
    rad = 0.5 * min(c.diameter_m for c in ch.classes[1])
    step = 2.02 * rad
    i, j = np.meshgrid(np.arange(-120, 121), np.arange(-70, 71))
    x = step * (i + 0.5 * j)
    y = step * (math.sqrt(3) / 2) * j
    r = np.hypot(x, y)
    first_cell = (r < model.throat.radius_m / ch.case.dem.surface_bins) & (np.mod(np.arctan2(y, x), 2 * math.pi) <
                                                                           math.radians(30.0))
    keep = (r < model.throat.radius_m - rad) & ~first_cell
    grid = np.column_stack([x[keep], y[keep], np.full(keep.sum(), z_layer)])
    layer = Particles.create(grid, radius_m=rad, density_kg_m3=ch.classes[1][0].density_kg_m3,
                             material=ch.classes[1][0].dem_material, frozen=True, dump_id=1)
    ch._grow(ch.engine.add_particles(layer), 1)
    z = ch.surface(burden)
    np.testing.assert_allclose(z, z_layer + rad, atol=1e-9)
