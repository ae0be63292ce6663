"""Cost controls of the DEM engine, each against something exact (docs/dem-costs.md).

* softened modulus: Hertz contact duration ∝ E^(-2/5) (Johnson 1985 §11.4), Δt ∝ E^(-1/2);
* coarse-graining: parcel mass ℓ³·m, charge mass conserved to 1e-12, Δt ∝ ℓ, scaled parameters;
* freezing: frozen particles do not move, frozen–frozen pairs are not in the list, a moving
  particle bounces off a frozen bed, the depth/rest criteria and the wake-up;
* sampling plane: every removed particle recorded once, recorded + remaining = inserted
  mass to 1e-12, crossing points of a free fall; CoV and centroid against hand values;
* periodic sector: the seam kernel against its numpy twin; collisions and sliding contacts
  across the seam (with wraps and the history carried) equal the same particles in the full
  360° space to round-off (90° and 180°); angular momentum about the axis, vertical
  momentum and mass conserved across the seam; refusals;
* the scene keys: bad values refused.
"""

import math
import os

import numpy as np
import pytest

from charging.dem import ContactRegistry, Cylinder, Engine, Material, PairModel, Particles, Plane
from charging.dem.costs import CostControls, coarse_grain, soften
from charging.dem.freeze import Freezer, contact_counts, surface_height_m
from charging.dem.sampling import (SamplingPlane, area_evenness, centroid_offset_m, delivery_map, ring_cov,
                                   symmetry_figures)
from charging.dem.timestep import hertz_contact_time_s, rayleigh_time_s

NO_JIT = os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0")
jit_only = pytest.mark.skipif(NO_JIT, reason="long run; the kernels run as Python under NUMBA_DISABLE_JIT")

R = 0.005
RHO = 2500.0
BEAD = Material("bead", 1.0e7, 0.25, RHO)
MODEL = PairModel(normal="hertz", damping="tsuji", tangential="mindlin", rolling="sds", restitution=0.5,
                  friction=0.5, rolling_friction=0.1, k_roll_n_m=1000.0, gamma_roll_n_s_m=0.5)


def _registry(e_pa=1.0e7):
    return ContactRegistry([Material("bead", e_pa, 0.25, RHO)], default=MODEL)


# ---- softened modulus ---------------------------------------------------------------
def _contact_time(reg, v_rel=0.2):
    elastic = PairModel(normal="hertz", damping="none", tangential="none", restitution=1.0)
    reg = ContactRegistry(reg.materials, default=elastic)
    p = Particles.create([[-R - 1e-6, 0, 0], [R + 1e-6, 0, 0]], R, RHO,
                         velocity_m_s=[[0.5 * v_rel, 0, 0], [-0.5 * v_rel, 0, 0]])
    probe = Engine(p.subset(slice(None)), reg, gravity_m_s2=(0, 0, 0))
    eng = Engine(p, reg, gravity_m_s2=(0, 0, 0), dt_s=probe.dt_s / 4, overlap_guard=0.5)
    ov = []
    for _ in range(20000):
        eng.run(1)
        x = eng.particles.by_pid("position_m")
        ov.append(2 * R - (x[1, 0] - x[0, 0]))
        if len(ov) > 3 and ov[-1] < 0 and ov[-2] < 0 and max(ov) > 0:
            break
    ov = np.array(ov)
    k = np.nonzero(ov > 0)[0]
    a, b = k[0], k[-1]
    t_in = a - ov[a] / (ov[a] - ov[a - 1])
    t_out = b + ov[b] / (ov[b] - ov[b + 1])
    return (t_out - t_in) * eng.dt_s, ov.max()


@jit_only
def test_softening_scales_contact_time_and_overlap_as_e_to_minus_two_fifths():
    reg = _registry()
    mass = RHO * 4 / 3 * math.pi * R**3
    s = soften(reg, 1.0e6, [R], [0], [mass])
    assert s.registry.materials[0].youngs_modulus_pa == 1.0e6
    assert s.registry.materials[0].poisson_ratio == 0.25
    assert s.contact_time_ratio == pytest.approx(10 ** 0.4, rel=1e-12)
    t0, d0 = _contact_time(reg)
    t1, d1 = _contact_time(s.registry)
    assert t1 / t0 == pytest.approx(10 ** 0.4, rel=0.01)
    assert d1 / d0 == pytest.approx(s.overlap_ratio, rel=0.01)
    # and each against Hertz's closed form
    estar = 1.0e6 / (2 * (1 - 0.25**2))
    assert t1 == pytest.approx(hertz_contact_time_s(mass / 2, R / 2, estar, 0.2), rel=0.02)
    # the time step follows the Rayleigh time, ∝ E^(-1/2)
    assert s.advice.recommended_s == pytest.approx(0.1 * rayleigh_time_s(R, RHO, 1.0e6, 0.25), rel=1e-12)
    base = soften(reg, 1.0e7, [R], [0], [mass])
    assert s.advice.recommended_s / base.advice.recommended_s == pytest.approx(math.sqrt(10), rel=1e-12)


def test_softening_refuses_a_stiffer_value_and_keeps_walls():
    reg = ContactRegistry([BEAD, Material("steel", 2e11, 0.3)], default=MODEL)
    s = soften(reg, 5e6, [R], [0], [1.0], wall_materials=["steel"])
    assert s.registry.materials[1].youngs_modulus_pa == 2e11     # density 0: a wall material, kept
    with pytest.raises(ValueError, match="only softening"):
        soften(reg, 1e8, [R], [0], [1.0])


# ---- coarse-graining ----------------------------------------------------------------
SINTER_D_MM = np.array([6, 8, 10, 12, 14, 16, 18, 20.0])     # seed 002's sinter classes
SINTER_W = np.array([0.028, 0.087, 0.254, 0.190, 0.272, 0.113, 0.048, 0.008])


@pytest.mark.parametrize("ell", [1.0, 2.0, 3.5])
def test_coarse_graining_conserves_mass_exactly(ell):
    cg = coarse_grain(SINTER_D_MM * 1e-3, SINTER_W, ell)
    assert cg.number_factor == ell**3
    np.testing.assert_allclose(cg.parcel_diameter_m, ell * SINTER_D_MM * 1e-3, rtol=1e-15)
    m0 = 3300.0 * np.pi / 6 * (SINTER_D_MM * 1e-3) ** 3
    np.testing.assert_allclose(cg.parcel_mass_kg(3300.0), ell**3 * m0, rtol=1e-14)
    n0, npar = cg.counts(5500.0, 3300.0)
    assert np.sum(n0 * m0) == pytest.approx(5500.0, rel=1e-12)
    assert np.sum(npar * cg.parcel_mass_kg(3300.0)) == pytest.approx(5500.0, rel=1e-12)
    np.testing.assert_allclose(npar * cg.parcel_mass_kg(3300.0) / 5500.0, cg.mass_fraction, rtol=1e-12)
    # whole parcels plus the carried remainder: exact over a sequence of batches
    carry, total = None, 0.0
    for batch in (1000.0, 2500.0, 2000.0):
        n, carry = cg.integer_parcels(batch, 3300.0, carry)
        total += np.sum(n * cg.parcel_mass_kg(3300.0))
        assert np.all(carry > -1e-9) and np.all(carry < cg.parcel_mass_kg(3300.0) * (1 + 1e-9))
    assert total + carry.sum() == pytest.approx(5500.0, rel=1e-12)


def test_coarse_graining_scales_parameters_and_timestep():
    hooke = PairModel(normal="hooke", damping="linear", tangential="linear_history", rolling="sds",
                      twisting="constant_torque", twisting_friction=0.3,
                      kn_n_m=2000.0, k_roll_n_m=100.0, gamma_roll_n_s_m=0.2, restitution=0.5)
    reg = ContactRegistry([BEAD], default=hooke)
    cg = coarse_grain([0.01], [1.0], 2.0)
    r2 = cg.registry(reg)
    pm = r2.default
    assert pm.kn_n_m == 4000.0 and pm.k_roll_n_m == 200.0 and pm.gamma_roll_n_s_m == pytest.approx(0.8)
    assert (pm.restitution, pm.friction, pm.rolling_friction) == (0.5, 0.5, 0.0)
    assert (pm.twisting, pm.twisting_friction) == ("constant_torque", 0.3)   # μ_tw kept (the couple carries R)
    rh = cg.registry(_registry())
    assert rh.materials == _registry().materials       # Hertz, same material: E, ν, ρ kept
    assert rh.default.k_roll_n_m == 2000.0 and rh.default.gamma_roll_n_s_m == pytest.approx(2.0)
    # Δt ∝ ℓ (Rayleigh time ∝ R)
    small = Engine(Particles.create([[0, 0, 0]], 0.005, RHO), _registry(), gravity_m_s2=(0, 0, 0))
    big = Engine(Particles.create([[0, 0, 0]], 0.01, RHO), rh, gravity_m_s2=(0, 0, 0))
    assert big.dt_s / small.dt_s == pytest.approx(2.0, rel=1e-12)
    with pytest.raises(ValueError, match=">= 1"):
        coarse_grain([0.01], [1.0], 0.5)


# ---- freezing ------------------------------------------------------------------------
def _bed(n=150, seed=3):
    """A small settled bed in a cylinder of radius 0.03 m (bed top ≈ 0.05 m)."""
    rng = np.random.default_rng(seed)
    a = 0.0105
    k = np.arange(-2, 3)
    x, y, z = np.meshgrid(k * a, k * a, np.arange(1, 20) * a, indexing="ij")
    pts = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    pts = pts[np.hypot(pts[:, 0], pts[:, 1]) < 0.024]
    pts = pts[np.argsort(pts[:, 2], kind="stable")][:n] + rng.uniform(-1e-4, 1e-4, (n, 3))
    p = Particles.create(pts, R, RHO)
    eng = Engine(p, _registry(), [Plane((0, 0, 0), (0, 0, 1), material="bead"), Cylinder(0.03, material="bead")],
                 viscous_kg_s=0.05, overlap_guard=0.3, skin_m=0.002)
    eng.run(12000)
    eng.viscous_kg_s = 0.0
    eng.run(1000)
    return eng


@pytest.fixture(scope="module")
def bed():
    return _bed()


@jit_only
def test_frozen_particles_do_not_move_and_frozen_pairs_leave_the_list(bed):
    eng = Engine(bed.particles.subset(slice(None)), bed.registry, bed.walls, dt_s=bed.dt_s, skin_m=0.002,
                 overlap_guard=0.3)
    p = eng.particles
    top = float((p.position_m[:, 2] + p.radius_m).max())
    eng.freeze(p.position_m[:, 2] < top - 0.02)
    p = eng.particles
    fz = p.frozen.astype(bool)
    assert fz.sum() > 30 and (~fz).sum() > 10
    # no frozen–frozen entry in the list; frozen–moving pairs are there
    own = np.repeat(np.arange(len(p)), np.diff(eng.nlist.start))
    both = fz[own] & fz[eng.nlist.partner]
    assert not both.any()
    assert (fz[own] ^ fz[eng.nlist.partner]).any()
    before = dict(zip(p.pid[fz], p.position_m[fz].copy()))
    # drop a particle onto the bed, onto the frozen part through the moving layer
    eng.add_particles(Particles.create([[0.0, 0.0, top + 0.03]], R, RHO, velocity_m_s=[0, 0, -1.0]))
    eng.run(3000)
    p = eng.particles
    for pid, x in zip(p.pid, p.position_m):
        if pid in before:
            assert np.array_equal(x, before[pid])
    assert np.all(p.velocity_m_s[p.frozen == 1] == 0.0)


@jit_only
def test_a_particle_bounces_off_a_frozen_bed(bed):
    eng = Engine(bed.particles.subset(slice(None)), bed.registry, bed.walls, dt_s=bed.dt_s, skin_m=0.002,
                 overlap_guard=0.3)
    eng.freeze(np.ones(len(eng.particles), bool))
    p = eng.particles
    assert len(eng.nlist.partner) == 0            # a fully frozen bed has no pairs at all
    top = float((p.position_m[:, 2] + p.radius_m).max())
    pid = eng.add_particles(Particles.create([[0.0, 0.0, top + 0.02]], R, RHO, velocity_m_s=[0, 0, -0.5]))[0]
    vz = []
    for _ in range(300):
        eng.run(10)
        vz.append(eng.particles.velocity_m_s[eng.particles.pid == pid][0, 2])
    assert min(vz) < -0.5 and max(vz) > 0.05       # it came down and bounced
    for _ in range(10):                            # it rolls on the frozen bed, never into it
        eng.run(500)
        p = eng.particles
        me = p.pid == pid
        x = p.position_m[me][0]
        gap = np.linalg.norm(p.position_m[~me] - x, axis=1) - 2 * R
        assert gap.min() > -0.05 * R and x[2] > 0.06


def test_frozen_particles_skip_their_wall_contacts_and_restart_them_when_thawed(bed):
    """A frozen particle's wall contacts are not evaluated (no force, no history kept);
    once thawed the bed is where it was and its wall contacts are back."""
    eng = Engine(bed.particles.subset(slice(None)), bed.registry, bed.walls, dt_s=bed.dt_s, skin_m=0.002,
                 overlap_guard=0.3)
    nw = len(eng.walls)

    def touching():     # the pids of the particles touching a wall
        return set(eng.particles.pid[eng.wall_touch.reshape(-1, nw).any(axis=1)].tolist())
    before = touching()
    assert len(before) > 10
    eng.freeze(np.ones(len(eng.particles), bool))
    eng.run(10)
    assert not eng.wall_touch.any() and not eng.wall_hist.any()
    assert not eng.particles.force_n.any()
    x0 = eng.particles.by_pid("position_m")
    eng.unfreeze(np.ones(len(eng.particles), bool))
    eng.run(200)
    assert touching() == before            # the same particles touch the walls again (the bed is at rest)
    assert np.abs(eng.particles.by_pid("position_m") - x0).max() < 0.05 * R   # it stays at rest


def test_surface_height_map_against_hand_values():
    pos = np.array([[0.001, 0.001, 0.01], [0.001, 0.002, 0.03], [0.031, 0.001, 0.02], [0.071, 0.001, 0.05]])
    rad = np.full(4, 0.005)
    zs, top, _ = surface_height_m(pos, rad, 0.02, origin_m=(0.0, 0.0))
    # columns 0, 1, 3 along x; local surface = max over the 3×3 neighbourhood
    assert top[0, 0] == pytest.approx(0.035) and top[1, 0] == pytest.approx(0.025)
    assert top[3, 0] == pytest.approx(0.055) and top[2, 0] == -np.inf
    np.testing.assert_allclose(zs, [0.035, 0.035, 0.035, 0.055])
    zs2, _, _ = surface_height_m(pos, rad, 0.02, use=np.array([True, False, True, True]), origin_m=(0.0, 0.0))
    np.testing.assert_allclose(zs2, [0.025, 0.025, 0.025, 0.055])


@jit_only
def test_freezer_freezes_only_deep_particles_at_rest_and_wakes_them(bed):
    eng = Engine(bed.particles.subset(slice(None)), bed.registry, bed.walls, dt_s=bed.dt_s, skin_m=0.002,
                 overlap_guard=0.3)
    fr = Freezer(speed_m_s=0.01, rest_s=0.02, depth_m=0.02)
    p = eng.particles
    assert np.all(contact_counts(eng) > 0)        # a settled bed: everyone touches something
    p.velocity_m_s[:] = 0.0
    p.omega_rad_s[:] = 0.0
    fast = np.argsort(p.position_m[:, 2])[:5]      # five deep particles that are not at rest
    p.omega_rad_s[fast, 0] = 3.0                   # R·|ω| = 0.015 m/s > 0.01
    fast_pid = p.pid[fast].copy()
    assert fr.update(eng, 0.01) == (0, 0)          # at rest for 0.01 s only
    n_f, _ = fr.update(eng, 0.01)
    p = eng.particles
    zs, _, _ = surface_height_m(p.position_m, p.radius_m, 4 * R)
    deep = zs - p.position_m[:, 2] >= 0.02
    want = deep & ~np.isin(p.pid, fast_pid)
    assert n_f == want.sum() == deep.sum() - 5 > 0
    assert np.array_equal(p.frozen.astype(bool), want)
    # a fast particle touching a frozen one wakes it; an explicit unfreeze works too
    k = int(np.nonzero(p.frozen)[0][0])
    j = int(np.nonzero(p.frozen == 0)[0][0])
    p.velocity_m_s[j] = (0.0, 0.0, 0.0)
    own = np.repeat(np.arange(len(p)), np.diff(eng.nlist.start))
    touching = eng.nlist.touch.astype(bool)
    pairs = [(a, b) for a, b in zip(own[touching], eng.nlist.partner[touching]) if p.frozen[a] != p.frozen[b]]
    a, b = pairs[0]
    mover = a if p.frozen[b] else b
    victim = b if p.frozen[b] else a
    victim_pid = p.pid[victim]
    p.velocity_m_s[mover] = (0.0, 0.0, -0.5)
    assert fr._hit(eng)[victim]
    _, n_w = fr.update(eng, 0.0)
    assert n_w >= 1 and eng.particles.frozen[eng.particles.pid == victim_pid][0] == 0
    assert eng.unfreeze(np.ones(len(eng.particles), bool)) > 0
    assert not eng.particles.frozen.any()
    del k, j


# ---- sampling plane ------------------------------------------------------------------
@jit_only
def test_sampling_plane_records_each_removed_particle_once_and_conserves_mass():
    rng = np.random.default_rng(7)
    reg = ContactRegistry([BEAD], default=MODEL)
    n = 60                                          # on a grid 0.1 m apart: they never meet
    gx, gy = np.meshgrid(np.arange(8) * 0.1 - 0.35, np.arange(8) * 0.1 - 0.35)
    pos = np.column_stack([gx.ravel()[:n], gy.ravel()[:n], 0.1 + 0.05 * rng.permutation(n) / n])
    vel = np.column_stack([rng.uniform(-0.1, 0.1, n), rng.uniform(-0.1, 0.1, n), np.zeros(n)])
    rad = rng.uniform(0.003, 0.006, n)
    p = Particles.create(pos[:30], rad[:30], RHO, velocity_m_s=vel[:30])
    eng = Engine(p, reg, gravity_m_s2=(0, 0, -9.81), template=Particles.create(pos, rad, RHO))
    plane = SamplingPlane(0.0)
    inserted = float(p.mass_kg.sum())
    plane.run(eng, 1000, check_every=50)
    eng.add_particles(Particles.create(pos[30:], rad[30:], RHO, velocity_m_s=vel[30:]))
    inserted += float(eng.particles.mass_kg[eng.particles.pid >= 30].sum())
    plane.run(eng, 9000, check_every=50)
    rec = plane.records()
    assert len(rec["pid"]) == len(np.unique(rec["pid"])) == n    # all fell through, each once
    assert len(eng.particles) == 0
    remaining = float(eng.particles.mass_kg.sum())
    assert abs(plane.delivered_mass_kg() + remaining - inserted) <= 1e-12 * inserted
    # crossing points of a free fall: x = x0 + v·t_c with t_c = sqrt(2·h/g) from release
    order = np.argsort(rec["pid"])
    pid = rec["pid"][order]
    t_release = np.where(pid < 30, 0.0, 1000 * eng.dt_s)
    t_c = np.sqrt(2 * pos[pid, 2] / 9.81)
    np.testing.assert_allclose(rec["time_s"][order], t_release + t_c, atol=2 * eng.dt_s)
    np.testing.assert_allclose(rec["x_m"][order], pos[pid, 0] + vel[pid, 0] * t_c, atol=1e-5)
    np.testing.assert_allclose(rec["y_m"][order], pos[pid, 1] + vel[pid, 1] * t_c, atol=1e-5)
    np.testing.assert_allclose(rec["mass_kg"][order], RHO * 4 / 3 * np.pi * rad[pid] ** 3, rtol=1e-14)


def test_particles_that_never_were_above_the_plane_are_not_recorded():
    p = Particles.create([[0, 0, -0.1], [0.05, 0, 0.01]], R, RHO)
    eng = Engine(p, _registry(), gravity_m_s2=(0, 0, -9.81))
    plane = SamplingPlane(0.0)
    plane.run(eng, 2000, check_every=100)
    assert list(plane.records()["pid"]) == [1]
    assert list(eng.particles.pid) == [0]


def _area_cov_naive(dmap, edges):
    """Area-weighted CoV of mass per area over every ring × sector cell, cell by cell."""
    s_n = dmap.shape[1]
    cell_area = np.repeat((np.pi * (edges[1:] ** 2 - edges[:-1] ** 2) / s_n)[:, None], s_n, axis=1)
    rho = dmap / cell_area
    mean = dmap.sum() / cell_area.sum()
    return math.sqrt(float(np.sum(cell_area * (rho - mean) ** 2) / cell_area.sum())) / mean


def test_area_evenness_against_the_cell_by_cell_sum_and_closed_forms():
    edges = np.array([0.0, 0.5, 1.3, 2.0, 4.1])
    s_n = 12
    rng = np.random.default_rng(7)
    dmap = rng.gamma(2.0, 1.0, (4, s_n)) * np.array([0.1, 3.0, 0.0, 8.0])[:, None]   # ring 2 empty
    e = area_evenness(dmap, edges)
    assert e["area_cov"] == pytest.approx(_area_cov_naive(dmap, edges), rel=1e-12)
    assert e["area_cov"] ** 2 == pytest.approx(e["radial"] ** 2 + e["circumferential"] ** 2, rel=1e-12)
    # the same mass per unit area everywhere: perfectly even
    area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    flat = area_evenness(np.repeat((area / s_n)[:, None], s_n, axis=1), edges)
    assert flat["area_cov"] == pytest.approx(0.0, abs=1e-12)
    # one ring, evenly: no circumferential part, radial part sqrt((1 − f)/f), f its area share
    one = np.zeros((4, s_n))
    one[1] = 1.0
    f = area[1] / area.sum()
    e1 = area_evenness(one, edges)
    assert e1["circumferential"] == pytest.approx(0.0, abs=1e-12)
    assert e1["radial"] == pytest.approx(math.sqrt((1 - f) / f), rel=1e-12)
    # all the mass in one cell of area a: CoV_area = sqrt(A/a − 1)
    cell = np.zeros((4, s_n))
    cell[3, 5] = 2.0
    assert area_evenness(cell, edges)["area_cov"] == pytest.approx(math.sqrt(area.sum() / (area[3] / s_n) - 1), rel=1e-12)
    # given ring CoVs replace the map's own in the circumferential part only
    zero = area_evenness(dmap, edges, ring_cov_k=np.zeros(4))
    assert zero["circumferential"] == 0.0 and zero["radial"] == pytest.approx(e["radial"], rel=1e-15)
    assert all(math.isnan(v) for v in area_evenness(np.zeros((4, s_n)), edges).values())


def test_symmetry_figures_against_hand_values():
    s_n = 8
    edges = np.array([0.0, 1.0, 2.0, 3.0])
    # a uniform ring: one unit of mass at the centre of each sector of ring 1
    th = (np.arange(s_n) + 0.5) * 2 * np.pi / s_n
    x, y = 1.5 * np.cos(th), 1.5 * np.sin(th)
    m = np.ones(s_n)
    f = symmetry_figures(x, y, m, edges, s_n)
    assert f["ring_cov"][1] == pytest.approx(0.0, abs=1e-14)
    assert np.isnan(f["ring_cov"][0]) and np.isnan(f["ring_cov"][2])
    assert f["mean_cov"] == pytest.approx(0.0, abs=1e-14)
    assert f["centroid_offset_m"] == pytest.approx(0.0, abs=1e-14)
    np.testing.assert_array_equal(f["map_kg"][1], np.ones(s_n))
    # all of ring 2's mass in one sector: CoV = sqrt(S − 1); centroid at the points' radius
    x2, y2 = 2.5 * np.cos(th[3]) * np.ones(5), 2.5 * np.sin(th[3]) * np.ones(5)
    cov = ring_cov(delivery_map(x2, y2, np.full(5, 0.2), edges, s_n))
    assert cov[2] == pytest.approx(math.sqrt(s_n - 1), rel=1e-12)
    assert centroid_offset_m(x2, y2, np.full(5, 0.2)) == pytest.approx(2.5, rel=1e-12)
    # mass spread uniformly over one sector of angle 2π/S at radius r: offset r·sin(π/S)/(π/S)
    ang = (3 + (np.arange(20000) + 0.5) / 20000) * 2 * np.pi / s_n
    off = centroid_offset_m(2.5 * np.cos(ang), 2.5 * np.sin(ang), np.ones(20000))
    assert off == pytest.approx(2.5 * math.sin(math.pi / s_n) / (math.pi / s_n), rel=1e-8)
    # both rings together: mean of 0 and sqrt(7); mass outside the edges is left out
    both = symmetry_figures(np.r_[x, x2, 9.0], np.r_[y, y2, 0.0], np.r_[m, np.full(5, 0.2), 1.0], edges, s_n)
    assert both["mean_cov"] == pytest.approx(0.5 * math.sqrt(s_n - 1), rel=1e-12)
    assert both["map_kg"].sum() == pytest.approx(9.0)


# ---- scene keys ---------------------------------------------------------------------
def test_cost_control_keys_are_checked():
    c = CostControls.from_table(dict(softened_youngs_modulus_pa=1e7, coarse_graining_factor=2.0,
                                     freeze_speed_m_s=0.01, freeze_rest_s=0.05, freeze_depth_m=0.1,
                                     sampling_plane_z_m=1.2))
    assert c.freezing and c.coarse_graining_factor == 2.0
    with pytest.raises(ValueError, match="unknown cost-control keys"):
        CostControls.from_table(dict(coarse_grain=2))
    with pytest.raises(ValueError, match="coarse_graining_factor = 0.5 must be >= 1"):
        CostControls.from_table(dict(coarse_graining_factor=0.5))
    with pytest.raises(ValueError, match="freezing needs all"):
        CostControls.from_table(dict(freeze_speed_m_s=0.01))
    with pytest.raises(ValueError, match="360/sector_deg an integer"):
        CostControls.from_table(dict(sector_deg=100.0))
    with pytest.raises(ValueError, match="at most 180"):
        CostControls.from_table(dict(sector_deg=240.0))
    assert CostControls.from_table(dict(sector_deg=360.0)).sector() is None
    assert CostControls.from_table(dict(sector_deg=90.0)).sector().n_sectors == 4


# ---- periodic sector ------------------------------------------------------------------
from charging.dem.sector import Sector, seam_forces, seam_forces_ref  # noqa: E402


def _rot(theta_deg, m=1):
    t = math.radians(theta_deg) * m
    return np.array([[math.cos(t), -math.sin(t), 0], [math.sin(t), math.cos(t), 0], [0, 0, 1.0]])


def test_seam_kernel_against_numpy_twin():
    rng = np.random.default_rng(5)
    th = 90.0
    # particles on both sides of side 0 (a loose lattice, jittered); those below it are put at
    # their +Θ images inside the sector, so every contact between the two rows is a seam pair
    gx, gz = np.meshgrid(0.05 + 0.0105 * np.arange(4), 0.0105 * np.arange(2))
    row = np.column_stack([gx.ravel(), np.full(gx.size, 0.0049), gz.ravel()])
    pos = np.concatenate([row, row * [1, -1, 1]]) + rng.uniform(-7e-4, 7e-4, (2 * len(row), 3))
    n = len(pos)
    pos[n // 2:] = (_rot(th) @ pos[n // 2:].T).T
    rad = rng.uniform(0.0048, 0.0052, n)
    p = Particles.create(pos, rad, RHO, velocity_m_s=rng.normal(0, 0.2, (n, 3)),
                         omega_rad_s=rng.normal(0, 5, (n, 3)))
    eng = Engine(p, _registry(), gravity_m_s2=(0, 0, 0), sector=Sector(th), overlap_guard=0.9)
    sl = eng.seam
    assert len(sl.i) > 3 and sl.touch.sum() > 1
    q = eng.particles
    q.velocity_pred_m_s[:] = q.velocity_m_s
    q.omega_pred_rad_s[:] = q.omega_rad_s
    sl.hist[:] = np.random.default_rng(6).normal(0, 1e-5, sl.hist.shape) * sl.touch[:, None]
    hist0 = sl.hist.copy()
    q.force_n[:] = 0.0
    q.torque_n_m[:] = 0.0
    v0, w0 = q.velocity_m_s.copy(), q.omega_rad_s.copy()
    dt = eng.dt_s
    seam_forces(eng._pt(), sl.as_tuple(), eng._md(), dt, eng.sector.cos, eng.sector.sin, np.zeros(len(q)))
    f_ref, t_ref, h_ref = seam_forces_ref(q.position_m, v0, w0, q.radius_m, q.mass_kg, q.inertia_kg_m2,
                                          q.material, q.rolling_coef, sl.i, sl.j, hist0, eng.registry.codes,
                                          eng.registry.params, dt, math.radians(th))
    assert np.abs(f_ref).max() > 0
    np.testing.assert_allclose(q.force_n, f_ref, rtol=1e-9, atol=1e-12 * np.abs(f_ref).max())
    np.testing.assert_allclose(q.torque_n_m, t_ref, rtol=1e-9, atol=1e-12 * np.abs(t_ref).max())
    np.testing.assert_allclose(sl.hist, h_ref, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(q.velocity_m_s - v0, 0.5 * dt * f_ref / q.mass_kg[:, None], rtol=1e-7, atol=1e-15)
    np.testing.assert_allclose(q.omega_rad_s - w0, 0.5 * dt * t_ref / q.inertia_kg_m2[:, None], rtol=1e-7,
                               atol=1e-12)


def _map_error(full, sec, theta_deg):
    """Largest difference between the full-space run and the sector run mapped by R^m."""
    pf, ps = full.particles.by_pid("position_m"), sec.particles.by_pid("position_m")
    vf, vs = full.particles.by_pid("velocity_m_s"), sec.particles.by_pid("velocity_m_s")
    wf, ws = full.particles.by_pid("omega_rad_s"), sec.particles.by_pid("omega_rad_s")
    e = 0.0
    for k in range(len(pf)):
        rm = min((_rot(theta_deg, m) for m in range(int(round(360 / theta_deg)))),
                 key=lambda r: np.linalg.norm(r @ ps[k] - pf[k]))
        e = max(e, np.abs(rm @ ps[k] - pf[k]).max() / R, np.abs(rm @ vs[k] - vf[k]).max(),
                np.abs(rm @ ws[k] - wf[k]).max() * R)
    return e


@pytest.mark.parametrize("theta_deg", [90.0, 180.0])
def test_contacts_across_the_seam_equal_the_full_space(theta_deg):
    """A row sliding and rolling across side 0 on a floor (a particle wraps while in contact:
    ordinary pair -> seam pair -> ordinary pair, history carried), and an oblique collision."""
    x = np.array([[0.05, 0.001, R * 0.999], [0.0501, 0.001 + 2 * R * 0.999, R * 0.999],
                  [0.05, 0.001 + R, R * 0.999 + 2 * R * 0.87]])
    v = np.array([[0.1, -0.15, 0], [0.12, -0.1, 0], [0.11, -0.12, 0.0]])
    walls = [Plane((0, 0, 0), (0, 0, 1), material="bead")]
    full = Engine(Particles.create(x, R, RHO, velocity_m_s=v), _registry(), walls)
    sec = Engine(Particles.create(x, R, RHO, velocity_m_s=v), _registry(), walls, sector=Sector(theta_deg),
                 dt_s=full.dt_s)
    seam_touched = 0
    for _ in range(30):
        full.run(100)
        sec.run(100)
        seam_touched += int(sec.seam.touch.sum())
        assert _map_error(full, sec, theta_deg) < 1e-10
    assert sec.sector.wraps >= 2 and seam_touched > 0
    # i near side Θ against the image of j: oblique, spinning
    xi, xj_img = _rot(theta_deg) @ [0.05, 0.004, 0.0], _rot(theta_deg) @ [0.05, -0.0066, 0.002]
    vi, vj_img = _rot(theta_deg) @ [0.05, -0.3, 0.02], _rot(theta_deg) @ [-0.1, 0.4, 0.0]
    wi, wj_img = np.array([1.0, 2.0, 3.0]), np.array([-2.0, 0.5, 1.0])
    full = Engine(Particles.create([xi, xj_img], R, RHO, velocity_m_s=[vi, vj_img], omega_rad_s=[wi, wj_img]),
                  _registry(), gravity_m_s2=(0, 0, 0))
    back = _rot(theta_deg, -1)
    sec = Engine(Particles.create([xi, back @ xj_img], R, RHO, velocity_m_s=[vi, back @ vj_img],
                                  omega_rad_s=[wi, back @ wj_img]), _registry(), gravity_m_s2=(0, 0, 0),
                 sector=Sector(theta_deg), dt_s=full.dt_s)
    v_before = full.particles.by_pid("velocity_m_s").copy()
    full.run(400)
    sec.run(400)
    assert np.abs(full.particles.by_pid("velocity_m_s") - v_before).max() > 0.1     # they did collide
    assert _map_error(full, sec, theta_deg) < 1e-10


@jit_only
def test_sector_conserves_angular_and_vertical_momentum_and_mass():
    """An elastic, frictionless gas in a 90° sector between frictionless cylinders, no gravity:
    L_z = sum m·(x·v_y − y·v_x) + I·ω_z and P_z are invariants of the rotational periodicity."""
    rng = np.random.default_rng(9)
    a = 0.0125
    g = np.stack(np.meshgrid(np.arange(12), np.arange(12), np.arange(3), indexing="ij"), -1).reshape(-1, 3) * a
    pts = g + np.array([0.0, 0.0, 0.01]) + rng.uniform(-1e-3, 1e-3, g.shape)
    r = np.hypot(pts[:, 0], pts[:, 1])
    pts = pts[(r > 0.03) & (r < 0.13) & (pts[:, 0] > 0.006) & (pts[:, 1] > 0.006)]   # no image overlaps
    n = len(pts)
    elastic = PairModel(normal="hertz", damping="none", tangential="none", rolling="none", restitution=1.0)
    reg = ContactRegistry([BEAD, Material("axis", 1e7, 0.25)], default=elastic)
    walls = [Cylinder(0.02, inside=False, material="axis"), Cylinder(0.15, material="axis")]
    eng = Engine(Particles.create(pts, R, RHO, velocity_m_s=rng.normal(0, 0.3, (n, 3))), reg, walls,
                 gravity_m_s2=(0, 0, 0), sector=Sector(90.0), overlap_guard=0.5)

    def inv():
        p = eng.particles
        lz = np.sum(p.mass_kg * (p.position_m[:, 0] * p.velocity_m_s[:, 1]
                                 - p.position_m[:, 1] * p.velocity_m_s[:, 0]))
        return lz + np.sum(p.inertia_kg_m2 * p.omega_rad_s[:, 2]), np.sum(p.mass_kg * p.velocity_m_s[:, 2])

    l0, pz0 = inv()
    e0 = eng.total_energy_j()
    m0 = eng.particles.mass_kg.sum()
    seam_contacts = 0
    for _ in range(20):
        eng.run(150)
        seam_contacts += int(eng.seam.touch.sum())
    l1, pz1 = inv()
    p = eng.particles
    assert eng.sector.wraps > 5 and seam_contacts > 0
    assert abs(l1 - l0) < 1e-10 * np.sum(p.mass_kg * np.linalg.norm(p.velocity_m_s, axis=1) * 0.13)
    assert abs(pz1 - pz0) < 1e-10 * np.sum(p.mass_kg * 0.3)
    assert len(p) == n and p.mass_kg.sum() == pytest.approx(m0, rel=1e-15)
    th = np.arctan2(p.position_m[:, 1], p.position_m[:, 0])
    assert th.min() > -0.01 and th.max() < math.pi / 2 + 0.01
    assert abs(eng.total_energy_j() - e0) < 1e-3 * e0


def test_sector_refusals():
    with pytest.raises(ValueError, match="must be in"):
        Sector(240.0)
    with pytest.raises(ValueError, match="must be an integer"):
        Sector(100.0)
    with pytest.raises(ValueError, match="not on the furnace axis"):
        Engine(Particles.create([[0.05, 0.01, 0.0]], R, RHO), _registry(),
               [Cylinder(0.1, axis_xy_m=(0.01, 0.0), material="bead")], sector=Sector(90.0))
    with pytest.raises(ValueError, match="not horizontal"):
        Engine(Particles.create([[0.05, 0.01, 0.0]], R, RHO), _registry(),
               [Plane((0, 0, 0), (1, 0, 0), material="bead")], sector=Sector(90.0))
    with pytest.raises(ValueError, match="inner cylinder"):
        Engine(Particles.create([[0.01, 0.005, 0.0]], R, RHO), _registry(), sector=Sector(90.0))
    assert Sector(90.0).r_min_m(0.012) == pytest.approx(0.012 / math.sin(math.pi / 4))


def test_cost_controls_prepare_the_scene_tools():
    c = CostControls.from_table(dict(softened_youngs_modulus_pa=1e6, coarse_graining_factor=2.0,
                                     freeze_speed_m_s=0.01, freeze_rest_s=0.05, freeze_depth_m=0.1,
                                     sampling_plane_z_m=1.2, sector_deg=90.0))
    t = c.prepare(_registry(), [2 * R], [0], [8 * RHO * 4 / 3 * math.pi * R**3])
    assert t["registry"].materials[0].youngs_modulus_pa == 1e6
    assert t["registry"].default.k_roll_n_m == 2000.0                 # ℓ·k_r
    assert t["advice"].recommended_s == pytest.approx(0.1 * rayleigh_time_s(2 * R, RHO, 1e6, 0.25), rel=1e-12)
    assert t["freezer"].depth_m == 0.1 and t["sampling_plane"].z_m == 1.2 and t["sector"].theta_deg == 90.0
    none = CostControls().prepare(_registry(), [R], [0], [1.0])
    assert none["freezer"] is None and none["sampling_plane"] is None and none["sector"] is None
    assert none["registry"].materials == _registry().materials
