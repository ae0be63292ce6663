"""The DEM path's conversions, checked against exact results: parcels, surface, cell fields, descent."""

import math

import numpy as np
import pytest

from charging.dem_setup import ParcelClass, dump_parcels
from charging.dem_surface import polar_surface
from coupling.particle_fields import ball_points, bin_particles


def test_dump_parcels_hold_the_dump_mass_exactly():
    rng = np.random.default_rng(3)
    classes = [ParcelClass(0, 0, d * 1e-3, 8 * d * 1e-3, f, 3300.0) for d, f in ((10, 0.2), (15, 0.3), (20, 0.5))]
    for mass in (1.0, 37.3, 12_345.0, 1.2e5):
        order, dens = dump_parcels(classes, mass, rng)
        m = np.array([dens[k] * math.pi / 6 * classes[k].diameter_m**3 for k in range(3)])
        assert math.fsum(m[order]) == pytest.approx(mass, rel=1e-12)
        # class shares by mass match the fractions to within one parcel
        for k, c in enumerate(classes):
            share = np.sum(order == k) * m[k]
            assert abs(share - mass * c.mass_fraction) <= m[k] * (1 + 1e-9) or np.sum(order == k) == 1


def test_surface_of_a_cone_of_spheres():
    """Sphere centres on the cone z = 0.5·r: the surface is the cone lifted by R, taken at
    each bin's outer edge (the highest sphere of a bin), within 5 mm."""
    rng = np.random.default_rng(1)
    n, R = 200_000, 0.02
    r = 3.0 * np.sqrt(rng.uniform(0, 1, n))
    th = rng.uniform(0, 2 * math.pi, n)
    pos = np.column_stack([r * np.cos(th), r * np.sin(th), 0.5 * r])
    centres, zr, zmap = polar_surface(pos, np.full(n, R), 3.0, 30)
    outer_edge = centres + 0.5 * 3.0 / 30
    np.testing.assert_allclose(zr, 0.5 * outer_edge + R, atol=0.005)
    assert zmap.shape == (30, 12) and np.isfinite(zmap).all()


def test_a_sectors_pole_sliver_does_not_set_the_axis_surface():
    """A 180° sector with its pole at r = 0.61 m: a flat bed of 0.3 m spheres whose tops are
    at z = 0 for r ≥ 0.76 m (they touch the pole), and three 0.12 m spheres low down the pole's
    side (centres at r = 0.64 m, z = -0.8 m), in the bin 0.45-0.675 m of 24 bins over 5.4 m.
    Without r_min_m that sliver bin sets the stock line at the axis 0.74 m under the bed;
    with the pole's radius + the largest parcel radius it is left out and the axis takes the
    bed's height, z = 0 (every bed sphere's top)."""
    from charging.dem_surface import surface_at_nodes
    rng = np.random.default_rng(7)
    n, R = 40_000, 0.15
    r = np.sqrt(rng.uniform(0.76**2, 5.25**2, n))
    th = rng.uniform(0.0, math.pi, n)
    bed = np.column_stack([r * np.cos(th), r * np.sin(th), np.full(n, -R)])
    th_s = np.array([0.5, 1.5, 2.5])
    sliver = np.column_stack([0.64 * np.cos(th_s), 0.64 * np.sin(th_s), np.full(3, -0.8)])
    pos = np.vstack([bed, sliver])
    rad = np.concatenate([np.full(n, R), np.full(3, 0.06)])
    nodes = np.array([0.0, 0.54, 1.08, 2.7])
    raw = surface_at_nodes(pos, rad, nodes, 5.4, 24, sector_deg=180.0)
    fixed = surface_at_nodes(pos, rad, nodes, 5.4, 24, sector_deg=180.0, r_min_m=0.61 + R)
    assert raw[0] == pytest.approx(-0.74, abs=1e-9)          # the sliver's mean top: the defect
    np.testing.assert_allclose(fixed, 0.0, atol=1e-12)
    np.testing.assert_array_equal(fixed[2:], raw[2:])          # bins outside the pole's reach: unchanged


def test_filled_below_is_where_the_surface_is_a_copy():
    """On a cone of spheres (z rising with r, so every bin differs) with the pole's reach at
    0.61 + 0.15 m: inside filled_below_m the surface is flat at its value there, just outside
    it rises, and the radius is the centre of the first bin kept (0.675-0.9 m of 24 bins over
    5.4 m: 0.7875 m).  Without a pole nothing is filled."""
    from charging.dem_surface import filled_below_m, surface_at_nodes
    rng = np.random.default_rng(3)
    n, R = 60_000, 0.05
    r = np.sqrt(rng.uniform(0.0, 5.4**2, n))
    th = rng.uniform(0.0, math.pi, n)
    pos = np.column_stack([r * np.cos(th), r * np.sin(th), 0.3 * r])
    rad = np.full(n, R)
    r_min = 0.61 + 0.15
    edge = filled_below_m(5.4, 24, r_min)
    assert edge == pytest.approx(0.7875)
    nodes = np.array([0.0, 0.3, edge - 1e-9, edge, edge + 0.05, 2.0])
    z = surface_at_nodes(pos, rad, nodes, 5.4, 24, sector_deg=180.0, r_min_m=r_min)
    np.testing.assert_allclose(z[:3], z[3], atol=1e-12)      # a copy inside
    assert z[4] > z[3] + 0.01 and z[5] > z[4]                 # measured outside: the cone rises
    assert filled_below_m(5.4, 24, 0.0) == 0.0
    assert filled_below_m(5.4, 24, 9.0) == 5.4                # every bin left out: nothing measured


def test_cubic_lattice_has_the_exact_porosity():
    """Spheres of diameter a on a simple cubic lattice of spacing a: ε = 1 − π/6 in the interior."""
    a = 0.05
    g = np.arange(-1.0 + a / 2, 1.0, a)
    gz = np.arange(a / 2, 1.0, a)
    x, y, z = np.meshgrid(g, g, gz, indexing="ij")
    pos = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    keep = np.hypot(pos[:, 0], pos[:, 1]) < 0.95
    pos = pos[keep]
    n = len(pos)
    r_edges = np.linspace(0.0, 1.0, 11)
    z_edges = np.linspace(0.0, 1.5, 16)
    rc = 0.5 * (r_edges[1:] + r_edges[:-1])
    out = bin_particles(r_edges, z_edges, pos, np.full(n, a / 2), np.full(n, 0.01), np.full(n, 0.7),
                        np.full(n, 1.0), np.full(n, 3000.0), np.zeros(n, int), 1, np.full(len(rc), 1.0))
    eps = out["porosity"]
    interior = eps[2:7, 2:8]
    np.testing.assert_allclose(interior, 1 - math.pi / 6, atol=0.01)
    assert np.all(eps[:, 10:] == 1.0)                      # above the surface: free board
    np.testing.assert_allclose(out["sauter_diameter_m"][2:7, 2:8], 0.01, rtol=1e-12)   # the TRUE diameter
    np.testing.assert_allclose(out["ore_fraction"][2:7, 2:8], 1.0)
    # every parcel's volume is binned once
    assert out["solid_volume_m3"].sum() == pytest.approx(n * math.pi / 6 * a**3, rel=1e-12)


def test_ball_points_are_centred_in_the_unit_ball():
    p = ball_points()
    assert p.shape == (32, 3)
    np.testing.assert_allclose(p.mean(axis=0), 0.0, atol=1e-15)
    assert np.all(np.einsum("ij,ij->i", p, p) <= 1.0 + 1e-9)


def test_parcels_larger_than_cells_never_give_porosity_below_the_densest_packing():
    """Big parcels packed densely on a fine grid, cut by the surface: ε stays in [0.26, 1]."""
    a = 0.3
    g = np.arange(-0.6, 0.61, a * 0.72)
    x, y, z = np.meshgrid(g, g, np.arange(a / 2, 0.9, a * 0.72), indexing="ij")
    pos = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    pos = pos[np.hypot(pos[:, 0], pos[:, 1]) < 0.6]
    n = len(pos)
    r_edges = np.linspace(0.0, 0.8, 17)
    z_edges = np.linspace(0.0, 1.2, 25)
    out = bin_particles(r_edges, z_edges, pos, np.full(n, a / 2), np.full(n, 0.02), np.full(n, 0.7),
                        np.zeros(n), np.full(n, 1000.0), np.zeros(n, int), 1, np.full(16, 0.7))
    eps = out["porosity"]
    assert np.all(eps >= 0.26) and np.all(eps <= 1.0)
    assert out["capped_cells"] > 0          # overlapping parcels: the cap is what holds


def _lowest_bottom(position_m, radius_m, r_edges_m):
    """The old rule, the reference where no parcel has strayed: the lowest parcel bottom of
    each column (kept in docs/regas.py, whose --old-floor option reproduces the old runs)."""
    import importlib.util
    from pathlib import Path
    spec = importlib.util.spec_from_file_location("regas", Path(__file__).resolve().parents[1] / "docs" / "regas.py")
    regas = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(regas)
    return regas.lowest_bottom(position_m, radius_m, r_edges_m)


def test_bed_floor_ignores_a_parcel_fallen_below_the_bed():
    """A cubic lattice bed of 0.05 m spheres from z = -0.5 m to 0 over r < 1 m: its floor is
    -0.525 m in every column, as the lowest-bottom rule gives.  One sphere 1.4 m below it, at
    the wall (it fell through the support, as in the coarse-graining 5 run of mio-1to3), must
    not pull the wall column's floor down to -1.925 m: that made 1.4 m of near-void cells, a
    chimney for the gas.  A column whose only own parcel is such a stray keeps no floor."""
    from coupling.particle_fields import bed_floor
    R = 0.025
    g = np.arange(-1.0 + R, 1.0, 2 * R)
    x, y, z = np.meshgrid(g, g, np.arange(-0.5, 0.0 + 1e-9, 2 * R), indexing="ij")
    pos = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    pos = pos[np.hypot(pos[:, 0], pos[:, 1]) < 1.0]
    rad = np.full(len(pos), R)
    edges = np.linspace(0.0, 1.2, 7)
    floor = bed_floor(pos, rad, edges)
    assert np.array_equal(floor, _lowest_bottom(pos, rad, edges))
    assert floor[:5] == pytest.approx(-0.525) and np.isinf(floor[5:]).all()
    stray = np.vstack([pos, [[0.97, 0.0, -1.9]], [[1.1, 0.0, -1.9]]])   # in the wall column and one beyond the bed
    floor2 = bed_floor(stray, np.full(len(stray), R), edges)
    assert floor2[:5] == pytest.approx(-0.525)
    assert _lowest_bottom(stray, np.full(len(stray), R), edges)[4] == pytest.approx(-1.925)   # the old rule's chimney
    # the stray at r = 1.1 m is the only own parcel of its column, and the bed's edge parcels
    # that reach into that column are 1.4 m above it: the column gets no floor (layer fields)
    assert np.isinf(floor2[5])
    # a parcel beyond the grid's outer edge is clipped into the last column, as before
    assert bed_floor(np.array([[5.0, 0.0, 0.1]]), np.array([0.05]), np.linspace(0.0, 1.0, 3))[1] == pytest.approx(0.05)


def test_the_charger_leaves_out_its_poles_reach(monkeypatch):
    """DemCharger.surface hands the surface estimate its pole's radius + the largest parcel
    radius in a sector (cases/demo-dem.toml: 180°, pole 0.61 m, parcels up to 0.36 m), and
    nothing without one."""
    import dataclasses
    from pathlib import Path
    import charging.dem_charger as dc
    from cases import load_case
    from charging.dem.particles import Particles
    from coupling.model import build_model
    from coupling.simulation import Simulation
    root = Path(__file__).resolve().parents[1]
    from charging.dem_surface import filled_below_m
    seen, filled = [], []

    def fake(pos, rad, nodes, r_max, n_bins, sector_deg=360.0, r_min_m=0.0):
        seen.append((sector_deg, r_min_m))
        return np.full(len(nodes), -5.0)

    monkeypatch.setattr(dc, "surface_at_nodes", fake)
    case = load_case(str(root / "cases" / "demo-dem.toml"))
    for sector_deg in (180.0, 360.0):
        model = build_model(dataclasses.replace(case, dem=dataclasses.replace(case.dem, sector_deg=sector_deg)))
        ch = model.charger
        monkeypatch.setattr(ch, "in_bed", lambda: Particles.empty())
        ch.support = np.zeros(0, bool)
        ch.surface(Simulation(model).state.burden)
        filled.append(ch.surface_filled_below_m)
    d_big = max(c.diameter_m for cl in ch.classes.values() for c in cl)
    assert seen[0][0] == 180.0 and seen[0][1] == pytest.approx(0.612 + 0.5 * d_big, abs=1e-3)
    assert seen[1] == (360.0, 0.0)
    assert filled[0] == pytest.approx(filled_below_m(5.4, case.dem.surface_bins, seen[0][1])) and filled[0] > 0.0
    assert filled[1] == 0.0


def _two_material_lattice(split_z):
    """Cubic lattice of 0.05 m spheres over r < 0.95 m, z in (0, 1): material 0 below split_z, 1 above."""
    a = 0.05
    g = np.arange(-1.0 + a / 2, 1.0, a)
    x, y, z = np.meshgrid(g, g, np.arange(a / 2, 1.0, a), indexing="ij")
    pos = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    pos = pos[np.hypot(pos[:, 0], pos[:, 1]) < 0.95]
    return pos, (pos[:, 2] > split_z).astype(int), a


def test_materials_bed_porosity_is_each_materials_own_and_the_mixing_rule_between():
    """dem.bed_porosity = "materials": a lattice (its own ε = 1 − π/6 = 0.476) of material 0
    (bed porosity 0.40) under material 1 (0.50): cells inside one material read its porosity,
    whatever the parcels' packing; a cell whose window holds both reads the grid's rule for
    those solid volumes, checked against a direct sum over the parcels in the window."""
    from coupling.particle_fields import blended_porosity
    pos, mat, a = _two_material_lattice(0.5)
    n = len(pos)
    r_edges = np.linspace(0.0, 1.0, 11)
    z_edges = np.linspace(0.0, 1.5, 16)
    args = (r_edges, z_edges, pos, np.full(n, a / 2), np.full(n, 0.01), np.full(n, 0.7), mat.astype(float),
            np.full(n, 3000.0), mat, 2, np.full(10, 1.0))
    out = bin_particles(*args, material_porosity=[0.40, 0.50])
    pm = out["porosity_materials"]
    hr, hz = out["window_cells"]
    assert (hr, hz) == (1, 1)
    np.testing.assert_allclose(out["porosity"][2:7, 2:8], 1 - math.pi / 6, atol=0.01)   # the parcels' own
    np.testing.assert_allclose(pm[2:7, 1:3], 0.40, rtol=1e-12)        # z < 0.3 m: windows inside material 0
    np.testing.assert_allclose(pm[2:7, 7:9], 0.50, rtol=1e-12)        # z in 0.7-0.9 m: inside material 1
    assert np.all(pm[:, 10:] == 1.0)                                   # free board
    # cell (4, 4), z in 0.4-0.5 m: its window (z 0.3-0.6 m) holds both
    i, j = 4, 4
    s = np.zeros(2)
    pts = np.asarray(pos)[:, None, :] + (a / 2) * ball_points()[None]
    rr = np.hypot(pts[..., 0], pts[..., 1])
    inside = (rr >= r_edges[i - hr]) & (rr < r_edges[i + hr + 1]) & (pts[..., 2] >= z_edges[j - hz]) & (pts[..., 2] < z_edges[j + hz + 1])
    vol = math.pi / 6 * a**3 / 32
    for k in (0, 1):
        s[k] = vol * inside[mat == k].sum()
    assert s[0] > 0 and s[1] > 0
    expect = 1.0 - s.sum() / (s[0] / 0.60 + s[1] / 0.50)
    assert pm[i, j] == pytest.approx(expect, rel=1e-12)
    assert blended_porosity(np.array([[[0.0]], [[0.0]]]), [0.4, 0.5], np.array([[True]]))[0, 0] == 1.0   # no solid: free board
    assert "porosity_materials" not in bin_particles(*args)


def test_merge_takes_the_materials_porosity_only_where_the_parcels_fill_the_cells():
    """merge_with_layers with bed_porosity = "materials": parcel cells get porosity_materials,
    near-void cells (found from the parcels' own porosity) stay 0.95, layer cells keep theirs."""
    from coupling.particle_fields import EPS_MAX, merge_with_layers
    z_edges = np.linspace(0.0, 1.0, 11)
    layer = {"burden_fraction": np.ones((1, 10)), "porosity": np.full((1, 10), 0.45),
             "sauter_diameter_m": np.full((1, 10), 0.02), "shape_factor": np.full((1, 10), 0.7),
             "ore_fraction": np.zeros((1, 10)), "particle_density_kg_m3": np.full((1, 10), 1000.0),
             "material": np.zeros((1, 10), np.int32)}
    dem = {k: v.copy() for k, v in layer.items()}
    dem["porosity"] = np.full((1, 10), 0.38)
    dem["porosity"][0, 9] = 0.97                     # a near-void cell at the top
    dem["porosity_materials"] = np.full((1, 10), 0.47)
    floor = np.array([0.3])                          # parcels from z = 0.3 m; one window (1 cell) above it
    out = merge_with_layers(layer, dem, z_edges, floor, 1, "materials")
    np.testing.assert_allclose(out["porosity"][0, :5], 0.45)      # below the floor + window: the layers
    np.testing.assert_allclose(out["porosity"][0, 5:9], 0.47)     # the parcels' cells: the materials' blend
    assert out["porosity"][0, 9] == EPS_MAX
    assert merge_with_layers(layer, dem, z_edges, floor, 1)["porosity"][0, 5:9].tolist() == [0.38] * 4
    with pytest.raises(ValueError, match="bed_porosity"):
        merge_with_layers(layer, dem, z_edges, floor, 1, "lattice")


def test_a_sectors_stock_line_reads_the_parcels_as_the_full_furnace_does():
    """A rough bed (tops spread normally, sd 0.05 m; 5,760 spheres over the 5.4 m throat, a
    few to tens per 30-degree cell, as coarse parcels at the surface): the stock line estimated
    from one half of it as a 180-degree sector agrees with the full furnace's estimate (mean
    over the bins outside r = 0.9 m within 0.005 m, the sampling noise), because the polar cells
    are 30 deg wide in both.  With 12 cells over the half (15 deg, the rule before 2026-12-24)
    each cell holds half the spheres and its maximum reads lower: the defect, 0.015 m here."""
    from charging.dem_surface import polar_surface, surface_sectors
    rng = np.random.default_rng(11)
    n, R = 20 * 24 * 12, 0.05
    r = np.sqrt(rng.uniform(0.0, 5.4**2, n))
    th = rng.uniform(0.0, 2.0 * math.pi, n)
    pos = np.column_stack([r * np.cos(th), r * np.sin(th), rng.normal(0.0, 0.05, n)])
    rad = np.full(n, R)
    assert surface_sectors(360.0) == 12 and surface_sectors(180.0) == 6 and surface_sectors(10.0) == 1
    _, full, _ = polar_surface(pos, rad, 5.4, 24, surface_sectors(360.0), 360.0)
    half = th < math.pi
    _, sector, _ = polar_surface(pos[half], rad[half], 5.4, 24, surface_sectors(180.0), 180.0)
    _, old, _ = polar_surface(pos[half], rad[half], 5.4, 24, 12, 180.0)
    outer = slice(4, None)
    assert abs(np.mean(sector[outer] - full[outer])) < 0.005
    assert np.mean(old[outer] - full[outer]) < -0.01
    # and the stock line the charger takes (surface_at_nodes) uses those cells
    from charging.dem_surface import surface_at_nodes
    nodes = np.linspace(1.0, 5.2, 15)
    z_full = surface_at_nodes(pos, rad, nodes, 5.4, 24, sector_deg=360.0)
    z_sector = surface_at_nodes(pos[half], rad[half], nodes, 5.4, 24, sector_deg=180.0)
    assert abs(np.mean(z_sector - z_full)) < 0.005


def test_each_dumps_cell_thickness_is_its_own_layer_of_spheres():
    """dump_cell_thickness on hand-made layers: a square lattice of spheres (r 0.05 m) per dump,
    dump 2's centres 0.1 m above dump 1's and dump 3's 0.25 m above dump 2's: each cell's
    thickness is that rise, in every cell of 12 that holds parcels; NaN in a bin left out."""
    from charging.dem_surface import dump_cell_thickness
    g = np.arange(-0.95, 1.0, 0.1)
    x, y = [a.ravel() for a in np.meshgrid(g, g)]
    inside = np.hypot(x, y) < 1.0
    x, y = x[inside], y[inside]
    layers = [(0, 0.0), (1, 0.1), (2, 0.2), (3, 0.45)]     # (dump, centre height): the bed, dumps 1-3
    pos = np.concatenate([np.column_stack([x, y, np.full(len(x), z)]) for _, z in layers])
    dump_id = np.concatenate([np.full(len(x), k) for k, _ in layers])
    rad = np.full(len(pos), 0.05)
    h = dump_cell_thickness(pos, rad, dump_id, [2, 3], 1.0, 4)
    assert h.shape == (2, 4, 12)
    full = np.isfinite(h[0])
    assert full.sum() >= 40 and np.array_equal(full, np.isfinite(h[1]))
    np.testing.assert_allclose(h[0][full], 0.1, atol=1e-12)
    np.testing.assert_allclose(h[1][full], 0.25, atol=1e-12)
    left = dump_cell_thickness(pos, rad, dump_id, [2, 3], 1.0, 4, r_min_m=0.3)
    assert np.isnan(left[:, 0]).all() and np.array_equal(np.isfinite(left[:, 1:]), np.isfinite(h[:, 1:]))
