"""The rotating, tilting U-chute (Plate walls), the spout stream insertion, and the
chute-exit speed of a DEM stream against the profile model's ODE (docs/dem-chute.md)."""

import math
import os
from types import SimpleNamespace

import numpy as np
import pytest

from charging.dem import ContactRegistry, Engine, Material, PairModel, Particles, Plate
from charging.dem import reference as ref
from charging.dem.chute import ChuteDriver, TiltProgram, UChute, chute_frame
from charging.dem.chute_scenes import exit_speed_comparison
from charging.dem.insertion import (SizeClasses, StreamInsertion, place_kernel, place_ref,
                                    spout_exit_speed_m_s)
from charging.dem.walls import WALL_PLATE, geometry_tuple, pack_walls, wall_geometry

NO_JIT = os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0")
jit_only = pytest.mark.skipif(NO_JIT, reason="stream scenes of 10⁴–10⁵ steps; the kernels run as Python under "
                                             "NUMBA_DISABLE_JIT")
RNG = np.random.default_rng(20261215)
BEAD = Material("bead", 5.0e7, 0.25, 2500.0)
STEEL = Material("steel", 5.0e7, 0.25, 7800.0)
MODEL = PairModel("hertz", "tsuji", "mindlin", "none", restitution=0.3, friction=0.5)


def _registry():
    return ContactRegistry([BEAD, STEEL], pairs={("bead", "bead"): MODEL, ("bead", "steel"): MODEL,
                                                 ("steel", "steel"): MODEL})


# ---- the plate wall kernel --------------------------------------------------------------
@pytest.mark.parametrize("two_sided", [True, False])
def test_plate_kernel_matches_reference(two_sided):
    """Random plates, points around their faces, edges and corners: δ, n, v, Ω as the twin."""
    hits = 0
    for _ in range(6):
        u = RNG.normal(size=3)
        w = RNG.normal(size=3)
        plate = Plate(tuple(RNG.normal(size=3)), tuple(u), tuple(w), *RNG.uniform(0.02, 0.1, 2), two_sided=two_sided,
                      velocity_m_s=tuple(RNG.normal(size=3)), omega_rad_s=tuple(RNG.normal(size=3)),
                      origin_m=tuple(RNG.normal(size=3)))
        kind, _m, geom = pack_walls([plate], lambda name: 0)
        assert kind[0] == WALL_PLATE
        g = geom[0]
        x = g[0:3] + RNG.uniform(-0.14, 0.14, size=(200, 3))
        radius = RNG.uniform(0.005, 0.05, 200)
        d_ref, n_ref, v_ref, om_ref = ref.wall_ref(kind[0], g, x, radius)
        gt = geometry_tuple(g)
        for i in range(len(x)):
            got = wall_geometry(kind[0], gt, *x[i], radius[i])
            assert (got[0] > 0.0) == (d_ref[i] > 0.0)
            if d_ref[i] <= 0.0:
                continue
            hits += 1
            assert got[0] == pytest.approx(d_ref[i], rel=1e-11, abs=1e-14)
            np.testing.assert_allclose(got[1:4], n_ref[i], atol=1e-11)
            np.testing.assert_allclose(got[4:7], v_ref[i], atol=1e-11)
            np.testing.assert_allclose(got[7:10], om_ref[i], atol=0.0)
    assert hits > 50


def test_plate_one_sided_and_edges():
    """A unit-normal plate z = 0, |x|, |y| ≤ 0.1: face, edge and corner distances; one side."""
    plate = Plate((0, 0, 0), (1, 0, 0), (0, 1, 0), 0.1, 0.1)
    gt = geometry_tuple(plate.pack()[1])
    r = 0.01
    face = wall_geometry(WALL_PLATE, gt, 0.05, 0.0, 0.008, r)
    assert face[0] == pytest.approx(0.002) and face[1:4] == pytest.approx((0, 0, -1))
    below = wall_geometry(WALL_PLATE, gt, 0.05, 0.0, -0.008, r)      # two-sided: the other face
    assert below[0] == pytest.approx(0.002) and below[1:4] == pytest.approx((0, 0, 1))
    edge = wall_geometry(WALL_PLATE, gt, 0.106, 0.0, 0.006, r)       # off the edge x = 0.1
    assert edge[0] == pytest.approx(r - math.hypot(0.006, 0.006))
    corner = wall_geometry(WALL_PLATE, gt, 0.105, 0.105, 0.005, r)
    assert corner[0] == pytest.approx(r - math.sqrt(3) * 0.005)
    assert wall_geometry(WALL_PLATE, gt, 0.2, 0.0, 0.0, r)[0] < 0.0
    one = geometry_tuple(Plate((0, 0, 0), (1, 0, 0), (0, 1, 0), 0.1, 0.1, two_sided=False).pack()[1])
    assert wall_geometry(WALL_PLATE, one, 0.05, 0.0, 0.008, r)[0] == pytest.approx(0.002)
    assert wall_geometry(WALL_PLATE, one, 0.05, 0.0, -0.008, r)[0] <= 0.0
    with pytest.raises(ValueError, match="parallel"):
        Plate((0, 0, 0), (1, 0, 0), (2, 0, 0), 0.1, 0.1).pack()


# ---- chute geometry and motion ---------------------------------------------------------
def test_rib_layout_of_the_liners():
    straight = UChute(3.0, 0.8, 0.3, 5.0)
    assert straight.n_plates == 3 and len(straight.rib_positions_m()) == 0
    rock = UChute(3.0, 0.8, 0.3, 5.0, liner="rockbox", rib_height_m=0.1, rib_spacing_m=0.4)
    np.testing.assert_allclose(rock.rib_positions_m(), 0.4 * np.arange(1, 8))   # 0.4 .. 2.8 < 3.0
    hyb = UChute(3.0, 0.8, 0.3, 5.0, liner="hybrid", rib_height_m=0.1, rib_spacing_m=0.4)
    s = hyb.rib_positions_m()
    assert s.max() <= 2.0 + 1e-9 and len(s) == 5                               # upper 2/3 only
    np.testing.assert_allclose(s, 0.4 * np.arange(1, 6))
    # the rib plates stand on the bottom, across the full width, rib height high, ⟂ to e_s
    g = hyb.geometry(40.0, 30.0)
    es, en, et = chute_frame(40.0, 30.0)
    for k, sk in enumerate(s):
        row = g[3 + k]
        loc = hyb.to_chute_frame(row[None, 0:3], 40.0, 30.0)[0]
        np.testing.assert_allclose(loc, [sk, 0.0, 0.05], atol=1e-12)
        assert abs(np.cross(row[3:6], row[6:9]) @ es) == pytest.approx(1.0)
        assert row[18] == pytest.approx(0.4) and row[19] == pytest.approx(0.05)
    # the bottom contains the chute axis line; the sides stand at ±W/2
    bottom = hyb.to_chute_frame(g[None, 0, 0:3], 40.0, 30.0)[0]
    np.testing.assert_allclose(bottom, [1.5, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(abs(np.cross(g[0, 3:6], g[0, 6:9]) @ en), 1.0)
    for k, side in ((1, -0.4), (2, 0.4)):
        np.testing.assert_allclose(hyb.to_chute_frame(g[None, k, 0:3], 40.0, 30.0)[0], [1.5, side, 0.15], atol=1e-12)
    with pytest.raises(ValueError, match="liner"):
        UChute(3.0, 0.8, 0.3, 5.0, liner="ledge")


def test_chute_frame_matches_the_trajectory_convention():
    """Tip at (L sin α, 0, z_p − L cos α) for φ = 0 (trajectory.ChuteExit.tip_r_m, tip_z_m)."""
    ch = UChute(4.0, 0.8, 0.3, 10.0)
    tip = ch.point_m(4.0, 35.0, 0.0)
    np.testing.assert_allclose(tip, [4.0 * math.sin(math.radians(35)), 0.0, 10.0 - 4.0 * math.cos(math.radians(35))])
    es, en, et = chute_frame(35.0, 0.0)
    np.testing.assert_allclose(np.cross(es, en), -et, atol=1e-15)   # tilt axis: ω_tilt = −α̇·e_t
    # rotation at rpm > 0 moves the tip towards +y: trajectory's v_tangential = Ω L sin α > 0
    om = ch.omega_rad_s(35.0, 0.0, 10.0, 0.0)
    v_tip = np.cross(om, tip - ch.pivot_m())
    assert v_tip[1] == pytest.approx(2 * math.pi * 10 / 60 * 4.0 * math.sin(math.radians(35)))


@pytest.mark.parametrize("rpm, rate", [(8.0, 0.0), (0.0, 1.5), (12.0, -3.0)])
def test_walls_move_with_rpm_and_tilt(rpm, rate):
    """The plates' material velocity = the finite-difference motion of their material points."""
    ch = UChute(2.0, 0.6, 0.25, 6.0, liner="rockbox", rib_height_m=0.08, rib_spacing_m=0.5)
    prog = TiltProgram((30.0, 30.0 + 10.0 * np.sign(rate or 1.0)), (0.5 if rate == 0 else 0.0, 1.0),
                       tilt_rate_deg_s=abs(rate) or 1.5)
    eng = SimpleNamespace(walls=ch.plates(30.0), wall_kind=np.full(ch.n_plates, WALL_PLATE, np.int32),
                          time_s=0.0, skin_m=0.004, dt_s=1e-4, set_wall_geometry=lambda k, g: None)
    drv = ChuteDriver(eng, ch, prog, rpm)
    t, h = 0.3, 1e-6
    tilt, trate, az = drv.state(t)
    assert trate == pytest.approx(rate)
    assert az == pytest.approx(6.0 * rpm * t)
    local = [(1.7, 0.1, 0.0), (0.5, 0.0, 0.04), (1.0, -0.3, 0.2)]   # on the bottom, a rib, a side
    g = ch.geometry(tilt, az, rpm, trate)
    for s, a, up in local:
        x0 = ch.point_m(s, *drv.state(t - h)[::2], across_m=a, up_m=up)
        x1 = ch.point_m(s, *drv.state(t + h)[::2], across_m=a, up_m=up)
        v_fd = (x1 - x0) / (2 * h)
        q = ch.point_m(s, tilt, az, across_m=a, up_m=up)
        for row in g:        # the plate this point belongs to: distance 0
            d = wall_geometry(WALL_PLATE, geometry_tuple(row), *q, 1e-3)
            if d[0] == pytest.approx(1e-3, abs=1e-12):
                np.testing.assert_allclose(d[4:7], v_fd, atol=1e-6)
                break
        else:
            raise AssertionError(f"point {s, a, up} on no plate")


def test_tilt_program_follows_rate_and_rings():
    prog = TiltProgram((40.0, 37.0, 37.0, 45.0), (2.0, 1.0, 0.0, 3.0), tilt_rate_deg_s=1.5)
    assert prog.at(1.0) == (40.0, 0.0)
    assert prog.at(2.0 + 1.0) == (pytest.approx(38.5), pytest.approx(-1.5))
    assert prog.at(4.0 + 0.5) == (37.0, 0.0)
    assert prog.at(5.0 + 2.0) == (pytest.approx(40.0), pytest.approx(1.5))
    assert prog.at(100.0) == (45.0, 0.0)
    assert prog.duration_s() == pytest.approx(6.0 + 11.0 / 1.5)
    rings = [SimpleNamespace(notch=2, revolutions=2.0), SimpleNamespace(notch=1, revolutions=1.0)]
    fr = TiltProgram.from_rings(rings, (50.0, 48.0), rpm=12.0, tilt_rate_deg_s=1.5)
    assert fr.tilts_deg == (48.0, 50.0) and fr.hold_s == pytest.approx((10.0, 5.0))
    with pytest.raises(ValueError, match="outside 0..89"):
        TiltProgram((95.0,), (1.0,))


def test_driver_moves_the_engine_walls_between_chunks():
    ch = UChute(1.0, 0.3, 0.1, 2.0)
    tmpl = Particles.create([[0, 0, 0]], 0.01, 2500.0)
    eng = Engine(Particles.empty(), _registry(), walls=ch.plates(30.0), template=tmpl)
    drv = ChuteDriver(eng, ch, TiltProgram((30.0, 33.0), (0.0, 10.0), 1.5), rpm=10.0)
    n = drv.chunk_steps()
    assert 1 <= n <= 200
    drv.advance(0.1)
    t_mid = drv.walls_time_s   # the last chunk's mid time
    assert eng.time_s - n * eng.dt_s - 1e-12 <= t_mid < eng.time_s
    np.testing.assert_allclose(eng.wall_geom[:3], ch.geometry(*[drv.state(t_mid)[i] for i in (0, 2)], 10.0, 1.5),
                               atol=1e-12)
    assert drv.state(eng.time_s)[0] == pytest.approx(30.0 + 1.5 * eng.time_s)



def test_advance_always_makes_progress():
    """A remainder under half a step once rounded to zero steps: the delivery drain's
    ``while t < end: advance(end - t)`` then never ended (tata-d1 at Δt = 1.3e-4 hung)."""
    ch = UChute(1.0, 0.3, 0.1, 2.0)
    tmpl = Particles.create([[0, 0, 0]], 0.01, 2500.0)
    eng = Engine(Particles.empty(), _registry(), walls=ch.plates(30.0), template=tmpl)
    drv = ChuteDriver(eng, ch, TiltProgram((30.0,), (10.0,), 1.5), rpm=10.0)
    dt = eng.dt_s
    drv.advance(0.4 * dt)
    assert eng.steps_done == 1 and eng.time_s == pytest.approx(dt)
    drv.advance(2.4 * dt)                        # rounded to the nearest whole step
    assert eng.steps_done == 3
    drv.advance(0.0)
    drv.advance(-dt)
    assert eng.steps_done == 3
    end = 7.3 * dt                               # the drain's loop, off the step grid: it ends
    for _ in range(20):
        if eng.time_s >= end - 0.5 * dt:
            break
        drv.advance(end - eng.time_s)
    assert abs(eng.time_s - end) <= 0.5 * dt + 1e-15

# ---- insertion ----------------------------------------------------------------------------
def test_spout_exit_speed_is_seed000_eq1():
    assert spout_exit_speed_m_s(0.5, 3.0, 0.8) == pytest.approx(math.sqrt(0.25 + 2 * 9.81 * 3.0) * 0.8)
    with pytest.raises(ValueError):
        spout_exit_speed_m_s(0.5, 3.0, 0.0)


def test_place_kernel_matches_reference():
    ex = RNG.uniform(-0.05, 0.05, (40, 3)) + [0.0, 0.0, 0.05]
    ex_r = RNG.uniform(0.004, 0.008, 40)
    rad = RNG.uniform(0.003, 0.008, 120)
    u = RNG.random((120, 20, 3))
    centre = np.array([0.0, 0.0, 0.0])
    # a rib-like plate cuts through the insertion volume: no candidate may touch it
    wk, _m, wg = pack_walls([Plate((0.0, 0.0, 0.03), (1.0, 0.0, 0.0), (0.0, 0.3, 1.0), 0.05, 0.02)], lambda n: 0)
    pos, ok = place_kernel(ex, ex_r, rad, u, centre, 0.06, 0.1, 2 * 0.008, wk, wg)
    pos_r, ok_r = place_ref(ex, ex_r, rad, u, centre, 0.06, 0.1, wk, wg)
    np.testing.assert_array_equal(ok, ok_r)
    np.testing.assert_allclose(pos, pos_r, rtol=0, atol=1e-14)
    assert 0 < ok.sum() < 120     # some placed, some left for the backlog (dense)
    gt = geometry_tuple(wg[0])
    assert all(wall_geometry(wk[0], gt, *pos[i], rad[i])[0] <= 0.0 for i in np.nonzero(ok)[0])
    free, _ = place_kernel(ex, ex_r, rad, u, centre, 0.06, 0.1, 2 * 0.008, wk[:0], wg[:0])
    assert not np.array_equal(free, pos)   # the plate did take space


def _stream(seed=3, rate_t_s=0.002, sizes=None, radius=0.08, height=0.06):
    sizes = sizes or SizeClasses((0.012, 0.02), (0.5, 0.5))
    eng = Engine(Particles.empty(), _registry(), walls=[], template=StreamInsertion.template(sizes, 2500.0))
    ins = StreamInsertion(eng, (0.0, 0.0, 1.0), radius, height, rate_t_s, sizes, 2500.0, 1.2, seed=seed)
    return eng, ins


def test_insertion_mass_overlaps_and_determinism():
    eng, ins = _stream()
    m_max = ins.mass_k.max()
    reports = []
    for _ in range(30):
        eng.run(80)
        rep = ins.insert()
        reports.append(rep)
        # no overlaps at insertion, with the stream already there and among the new ones
        x, r = eng.particles.position_m, eng.particles.radius_m
        d = np.linalg.norm(x[:, None] - x[None], axis=-1) - (r[:, None] + r[None])
        np.fill_diagonal(d, 1.0)
        if len(x) > 1:
            assert d.min() >= -1e-12
        due = ins.mass_rate_kg_s * eng.time_s
        assert rep.mass_due_kg == pytest.approx(due)
        assert 0.0 <= due - (rep.mass_inserted_kg + rep.backlog_mass_kg) < m_max
        if rep.backlog == 0:
            assert abs(due - rep.mass_inserted_kg) < m_max
    assert sum(r.placed for r in reports) > 25
    assert reports[-1].mass_inserted_kg == pytest.approx(eng.particles.mass_kg.sum())
    # the inserted particles move with the spout velocity (1.2 m/s downwards) + gravity
    assert np.all(eng.particles.velocity_m_s[:, 2] < -1.1)
    # same seed, same stream; another seed, another
    eng2, ins2 = _stream()
    eng3, ins3 = _stream(seed=4)
    for _ in range(30):
        for e, i in ((eng2, ins2), (eng3, ins3)):
            e.run(80)
            i.insert()
    np.testing.assert_array_equal(eng2.particles.by_pid("position_m"), eng.particles.by_pid("position_m"))
    assert not np.array_equal(eng3.particles.by_pid("radius_m"), eng.particles.by_pid("radius_m"))


def test_insertion_backlog_when_the_spout_is_too_small():
    eng, ins = _stream(rate_t_s=0.2, radius=0.025, height=0.025)   # 200 kg/s through a 5 cm spout
    eng.run(200)
    rep = ins.insert()
    assert rep.backlog > 0 and rep.backlog_mass_kg > 0
    assert rep.mass_inserted_kg + rep.backlog_mass_kg == pytest.approx(rep.mass_due_kg, abs=ins.mass_k.max())
    first = rep.backlog
    eng.run(400)
    rep2 = ins.insert()          # the backlog is tried first; the due mass keeps growing
    assert rep2.placed > 0 and rep2.backlog >= first


def test_size_fractions_drift_with_the_discharged_mass():
    """Fines first: f(fine) 1 → 0 over 20 kg; measured per quarter of the mass within 3σ."""
    sizes = SizeClasses((0.01, 0.02), (1.0, 0.0), (0.0, 1.0), drift_mass_kg=20.0)
    eng, ins = _stream(sizes=sizes)
    cls = np.array(ins.draw(20.0))
    m = ins.mass_k[cls]
    cum = np.cumsum(m) - 0.5 * m
    for q in range(4):
        sel = (cum >= 5.0 * q) & (cum < 5.0 * (q + 1))
        fine_mass_share = m[sel & (cls == 0)].sum() / m[sel].sum()
        expect = 1.0 - (q + 0.5) / 4.0        # f_fine(M) averaged over the quarter
        n_coarse = max(1, int((cls[sel] == 1).sum()))
        assert abs(fine_mass_share - expect) < 0.06 + 3.0 / math.sqrt(n_coarse), (q, fine_mass_share)
    assert cls[0] == 0 and cls[-1] == 1
    np.testing.assert_allclose(sizes.fractions_at(5.0), [0.75, 0.25])
    np.testing.assert_allclose(sizes.fractions_at(50.0), [0.0, 1.0])


# ---- the verification: DEM chute-exit speed against the trajectory ODE -----------------------
@jit_only
@pytest.mark.parametrize("rotation", ["locked", "free"])
def test_exit_speed_agrees_with_the_trajectory_ode(rotation):
    """Straight chute at 45°, μ = 0.5, rpm 0: mean DEM s' at the tip within 10 % of the ODE
    (locked: sliding blocks vs chute_exit(μ); free: rolling spheres vs chute_exit(μ_eff =
    (2/7)·cot α)).  Numbers and the rotating case in docs/dem-chute.md."""
    c = exit_speed_comparison(45.0, rotation)
    assert c.n_exited >= 0.9 * c.n_inserted and c.n_exited >= 20
    assert abs(c.rel_diff) < 0.10, c
    # the residual is the landing impact's friction impulse, which the ODE does not model
    assert abs(c.dem_mean_m_s / c.ode_impact_m_s - 1.0) < 0.05, c


@jit_only
@pytest.mark.parametrize("tilt", [0.0, 60.0])
def test_extreme_tilts_run(tilt):
    """0° (vertical chute: free fall through the trough) and 60° (slow sliding) both run."""
    c = exit_speed_comparison(tilt, "locked", feed_s=0.2)
    assert c.n_exited >= 0.9 * c.n_inserted and c.n_exited >= 5
    assert np.isfinite(c.dem_mean_m_s) and c.dem_mean_m_s > 0.0
    if tilt == 0.0:   # nothing touches the bottom: free fall, v² = v0² + 2 g L
        assert c.rel_diff == pytest.approx(0.0, abs=0.01)     # 0.0033 measured (2026-12-24)


@jit_only
def test_rock_boxes_hold_the_burden_and_hybrid_ribs_stop_at_two_thirds():
    """Rock box: the stream lands in the ribbed part and the compartments keep it (seed 003:
    they fill first); hybrid, stream landing below its ribs (s0 = 0.8·L): the straight part lets it all go."""
    c = exit_speed_comparison(45.0, "free", liner="rockbox", run_s=1.2)
    p = c.engine.particles
    ch = UChute(1.5, 0.2, 0.1, 2.0, liner="rockbox")
    ribs = ch.rib_positions_m()
    s = ch.to_chute_frame(p.position_m, 45.0, 0.0)[:, 0]
    assert c.n_exited == 0 and len(p) == c.n_inserted
    assert np.all((s > 0.0) & (s < ribs[2]))                       # in the upper compartments
    assert np.linalg.norm(p.velocity_m_s, axis=1).max() < 0.3       # resting (rattling) in the boxes
    h = exit_speed_comparison(45.0, "free", liner="hybrid", start_m=1.2)
    assert h.n_exited == h.n_inserted


def test_tilt_beyond_89_degrees_is_refused():
    ch = UChute(1.0, 0.3, 0.1, 2.0)
    with pytest.raises(ValueError, match="outside 0..89"):
        ch.geometry(90.0)


def test_tilt_program_holds_agree_with_at():
    """TiltProgram.holds(): inside each window at() gives the held angle and no tilt rate; the
    last window ends at duration_s()."""
    from charging.dem.chute import TiltProgram
    prog = TiltProgram((44.5, 40.0, 31.0), (3.0, 0.0, 2.5), 1.5)
    w = prog.holds()
    assert [a for a, _, _ in w] == [44.5, 40.0, 31.0]
    assert w[1][1] == pytest.approx(3.0 + 4.5 / 1.5) and w[2][1] == pytest.approx(w[1][2] + 9.0 / 1.5)
    assert w[-1][2] == pytest.approx(prog.duration_s())
    for a, t0, t1 in w:
        if t1 > t0:
            assert prog.at(0.5 * (t0 + t1)) == (a, 0.0)
