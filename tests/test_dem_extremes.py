"""Stability of the DEM engine at the ends of every numeric input (docs/dem-output.md).

Each extreme either gives the right answer or is refused with an exception whose message
names the value and the allowed range (or the safe value); never NaN, never a hang.

* Young's modulus 1e6 and 1e10 Pa: head-on Hertz–Tsuji collisions return e; an unsafe Δt
  is refused naming the limit; a soft sphere hit too hard trips the overlap guard.
* Restitution 0.05 and 0.95: collisions return e (Hertz–Tsuji at T_R/20, docs/dem.md).
* Friction 0 and 1: an incline slides at g·sin θ (μ = 0), a block sticks below 45° and
  slides above it at g·(sin θ − cos θ) (μ = 1).
* Size ratio 4:1: a collision conserves momentum and returns e, the small sphere sets Δt;
  a bidisperse bed settles without NaN or overlap.
* 1 particle (free fall, exact) and 10⁵ particles (a few steps of a settle: finite, less
  than 1 kB per particle).
* Bad inputs refused: radius ≤ 0, restitution 0 or > 1, ν ≥ 0.5, μ < 0, NaN positions.
"""

import math
import os

import numpy as np
import pytest

from charging.dem import (ContactRegistry, Cylinder, Engine, Material, OverlapError, PairModel, Particles, Plane,
                          UnsafeTimestepError)
from charging.dem.timestep import rayleigh_time_s

NO_JIT = os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0")
jit_only = pytest.mark.skipif(NO_JIT, reason="long run; the kernels run as Python under NUMBA_DISABLE_JIT")

R, RHO, NU, G = 0.005, 2500.0, 0.25, 9.81


def _registry(E=1.0e7, **model):
    return ContactRegistry([Material("bead", E, NU, RHO)], default=PairModel(**model))


def _collide(eng, max_steps=40000):
    """Run a head-on pair until it separates; the relative velocity (x) afterwards."""
    p = eng.particles
    touched = False
    for _ in range(max_steps // 10):
        eng.run(10)
        x, r = p.by_pid("position_m"), p.by_pid("radius_m")
        gap = x[1, 0] - x[0, 0] - r[0] - r[1]
        touched |= eng.contacts() > 0 or gap < 0.0
        if touched and gap > 0.0 and eng.contacts() == 0:
            v = p.by_pid("velocity_m_s")
            return v[1, 0] - v[0, 0]
    raise AssertionError("the pair did not separate")


def _pair_engine(reg, v_rel, dt, radii=(R, R), gap=1e-6):
    p = Particles.create([[-radii[0] - gap, 0, 0], [radii[1] + gap, 0, 0]], np.array(radii), RHO,
                         velocity_m_s=[[0.5 * v_rel, 0, 0], [-0.5 * v_rel, 0, 0]])
    return Engine(p, reg, gravity_m_s2=(0, 0, 0), dt_s=dt)


def _worst_restitution_error(E, e, v_rel, dt, phases=4):
    reg = _registry(E, tangential="none", restitution=e)
    worst = 0.0
    for k in range(phases):
        eng = _pair_engine(reg, v_rel, dt, gap=1e-6 + v_rel * dt * k / phases)
        v_after = _collide(eng)
        assert np.all(np.isfinite(eng.particles.velocity_m_s))
        worst = max(worst, abs(v_after / v_rel / e - 1.0))
    return worst


# ---- Young's modulus ------------------------------------------------------------------------
@pytest.mark.parametrize("E", [1.0e6, 1.0e10])
def test_youngs_modulus_extremes_return_restitution(E):
    tr = rayleigh_time_s(R, RHO, E, NU)
    # measured worst of 4 phases: 1e6: 1.2 % (T_R/10), 0.45 % (T_R/20); 1e10: 0.3 %, 0.02 %
    assert _worst_restitution_error(E, 0.5, 0.2, tr / 20) < 0.01
    assert _worst_restitution_error(E, 0.5, 0.2, tr / 10) < 0.02


@pytest.mark.parametrize("E", [1.0e6, 1.0e10])
def test_youngs_modulus_extremes_refuse_unsafe_step(E):
    reg = _registry(E)
    p = Particles.create([[0, 0, 0.1], [0.05, 0, 0.1]], R, RHO)
    limit = Engine(p, reg).advice.limit_s
    assert Engine(p, reg, dt_s=limit).dt_s == limit
    with pytest.raises(UnsafeTimestepError) as err:
        Engine(p, reg, dt_s=1.01 * limit)
    assert f"{limit:.4g}" in str(err.value) and f"{1.01 * limit:.4g}" in str(err.value)
    if E == 1.0e10:   # the E = 1e7 step of the peer scene is 30× too long for E = 1e10
        with pytest.raises(UnsafeTimestepError, match="unsafe"):
            Engine(p, reg, dt_s=0.1 * rayleigh_time_s(R, RHO, 1.0e7, NU))


def test_soft_spheres_hit_too_hard_trip_the_overlap_guard():
    """E = 1e6 Pa at 3 m/s: Hertz δ_max ≈ 0.35·R > guard 0.1: refused, naming the particle."""
    eng = _pair_engine(_registry(1.0e6, tangential="none"), 3.0, None)
    with pytest.raises(OverlapError, match=r"guard 0.1 .*pid \d"):
        _collide(eng)


# ---- restitution ------------------------------------------------------------------------------
@pytest.mark.parametrize("e", [0.05, 0.95])
def test_restitution_extremes(e):
    # measured worst of 6 phases at T_R/20, v = 0.2/0.5/1 m/s: e = 0.05: 0.96/0.92/1.26 %,
    # e = 0.95: 0.04/0.04/0.05 % (at T_R/10, e = 0.05 is 2.5 % off: use Δt <= T_R/20 for
    # e <= 0.2, as docs/dem.md says for e = 0.1)
    tr = rayleigh_time_s(R, RHO, 1.0e7, NU)
    assert _worst_restitution_error(1.0e7, e, 0.5, tr / 20) < (0.02 if e < 0.5 else 0.002)


# ---- friction ---------------------------------------------------------------------------------
def _incline(theta_deg, mu, lock_rotation, seconds=0.15, samples=30):
    th = math.radians(theta_deg)
    normal = np.array([math.sin(th), 0.0, math.cos(th)])
    downhill = np.array([math.cos(th), 0.0, -math.sin(th)])
    p = Particles.create([normal * (R - 8.0e-6)], R, RHO)
    if lock_rotation:
        p.inertia_kg_m2[:] = np.inf
    eng = Engine(p, _registry(restitution=0.5, friction=mu), walls=[Plane((0, 0, 0), tuple(normal), material="bead")])
    n = int(seconds / eng.dt_s / samples)
    t, s, v = [], [], []
    for _ in range(samples):
        eng.run(n)
        t.append(eng.time_s)
        s.append(eng.particles.position_m[0] @ downhill)
        v.append(eng.particles.velocity_m_s[0] @ downhill)
    assert np.all(np.isfinite(eng.particles.position_m))
    return np.array(t), np.array(s), np.array(v)


@pytest.mark.parametrize("lock_rotation", [True, False])
def test_frictionless_incline_slides_at_g_sin(lock_rotation):
    t, s, v = _incline(30.0, 0.0, lock_rotation)
    a = np.polyfit(t[5:], v[5:], 1)[0]
    assert a == pytest.approx(G * math.sin(math.radians(30.0)), rel=0.005)


@pytest.mark.parametrize("theta", [30.0, 44.0])
def test_friction_one_sticks_below_45_degrees(theta):
    t, s, v = _incline(theta, 1.0, lock_rotation=True, seconds=0.3)
    # at 44° (tan θ = 0.966) the block slips 20 µm while it lands (the normal force rings
    # and the Coulomb cap dips with it; 0.16 µm at 30°), then it does not move at all
    assert abs(s[-1] - s[0]) < 5e-5
    assert abs(s[-1] - s[len(s) // 2]) < 1e-8
    assert abs(v[-1]) < 1e-6


def test_friction_one_slides_above_45_degrees():
    th = math.radians(55.0)
    t, s, v = _incline(55.0, 1.0, lock_rotation=True)
    a = np.polyfit(t[10:], v[10:], 1)[0]
    assert a == pytest.approx(G * (math.sin(th) - math.cos(th)), rel=0.02)


# ---- size ratio 4:1 ---------------------------------------------------------------------------
def test_size_ratio_four_collision():
    radii = (4 * R / 2, R / 2)      # 10 mm and 2.5 mm
    reg = _registry(tangential="mindlin", friction=0.5, restitution=0.5)
    dt = _pair_engine(reg, 0.5, None, radii=radii).dt_s
    # Δt is set by the small sphere's Rayleigh time; the collision runs at T_R/20
    assert dt == pytest.approx(0.1 * rayleigh_time_s(radii[1], RHO, 1.0e7, NU), rel=1e-12)
    eng = _pair_engine(reg, 0.5, dt / 2, radii=radii)
    p = eng.particles
    m = p.by_pid("mass_kg")
    mom0 = (p.mass_kg[:, None] * p.velocity_m_s).sum(axis=0)
    v_after = _collide(eng)
    mom = (p.mass_kg[:, None] * p.velocity_m_s).sum(axis=0)
    assert np.all(np.isfinite(p.velocity_m_s)) and np.all(np.isfinite(p.omega_rad_s))
    assert np.allclose(mom, mom0, rtol=0, atol=1e-13 * 0.5 * m.sum())
    assert v_after / 0.5 == pytest.approx(0.5, rel=0.02)


@jit_only
def test_bidisperse_four_to_one_settles():
    rng = np.random.default_rng(7)
    big, small = 0.008, 0.002
    gb = np.stack(np.meshgrid(*(np.arange(4),) * 2, np.arange(3), indexing="ij"), -1).reshape(-1, 3)
    pos_b = (gb - [1.5, 1.5, -0.5]) * 0.0175 + [0, 0, 0.002]
    gs = np.stack(np.meshgrid(*(np.arange(12),) * 2, np.arange(4), indexing="ij"), -1).reshape(-1, 3)
    pos_s = (gs - [5.5, 5.5, -0.5]) * 0.0055 + [0, 0, 0.06]
    pos = np.concatenate([pos_b, pos_s]) + rng.uniform(-2e-4, 2e-4, (len(pos_b) + len(pos_s), 3))
    rad = np.concatenate([np.full(len(pos_b), big), np.full(len(pos_s), small)])
    p = Particles.create(pos, rad, RHO)
    reg = _registry(restitution=0.3, friction=0.5)
    eng = Engine(p, reg, walls=[Plane((0, 0, 0), (0, 0, 1), material="bead"), Cylinder(0.05, material="bead")],
                 max_impact_speed_m_s=2.0)
    assert eng.dt_s == pytest.approx(0.1 * rayleigh_time_s(small, RHO, 1.0e7, NU), rel=1e-12)
    z0 = eng.potential_energy_j()
    eng.run(int(0.12 / eng.dt_s))    # 0.12 s: the small spheres have fallen onto the big ones
    q = eng.particles
    for name in ("position_m", "velocity_m_s", "omega_rad_s", "force_n"):
        assert np.all(np.isfinite(getattr(q, name))), name
    assert eng.potential_energy_j() < z0
    assert np.all(q.position_m[:, 2] > 0.0)
    assert np.all(np.hypot(q.position_m[:, 0], q.position_m[:, 1]) < 0.05)
    assert eng.contacts() > 0 and eng.worst.max() < 0.1


# ---- particle count ---------------------------------------------------------------------------
def test_one_particle_falls_exactly():
    v0 = np.array([0.3, -0.1, 0.5])
    p = Particles.create([[0.0, 0.0, 1.0]], R, RHO, velocity_m_s=v0)
    eng = Engine(p, _registry())
    eng.run(1000)
    t = eng.time_s
    expect = np.array([0.0, 0.0, 1.0]) + v0 * t + 0.5 * np.array([0, 0, -G]) * t * t
    assert np.allclose(eng.particles.position_m[0], expect, rtol=0, atol=1e-12)
    assert np.allclose(eng.particles.velocity_m_s[0], v0 + np.array([0, 0, -G]) * t, rtol=0, atol=1e-12)


@jit_only
def test_hundred_thousand_particles_settle_a_few_steps():
    n = 100_000
    k = np.arange(47)
    g = np.stack(np.meshgrid(k, k, np.arange(46), indexing="ij"), -1).reshape(-1, 3)[:n]
    rng = np.random.default_rng(3)
    pos = (g - [23, 23, -0.5]) * 0.0102 + rng.uniform(-1e-4, 1e-4, (n, 3))   # the peer's lattice
    p = Particles.create(pos, R, RHO, velocity_m_s=rng.normal(0.0, 0.1, (n, 3)))
    eng = Engine(p, _registry(rolling="sds", rolling_friction=0.1, k_roll_n_m=1000.0, gamma_roll_n_s_m=0.5),
                 walls=[Plane((0, 0, 0), (0, 0, 1), material="bead"), Cylinder(0.4, material="bead")])
    eng.run(60)    # measured: ~70,000 contacts, a rebuild, 607 B/particle, ~3 s in all
    q = eng.particles
    assert len(q) == n and np.array_equal(np.sort(q.pid), np.arange(n))
    for name in ("position_m", "velocity_m_s", "omega_rad_s", "force_n", "torque_n_m"):
        assert np.all(np.isfinite(getattr(q, name))), name
    assert eng.nbytes() / n < 1000.0
    assert eng.contacts() > 10_000 and eng.worst.max() < 0.1
    assert q.velocity_m_s[:, 2].mean() < 0.0   # falling


# ---- bad inputs -------------------------------------------------------------------------------
@pytest.mark.parametrize("radius", [0.0, -0.001, float("nan"), float("inf")])
def test_bad_radius_refused(radius):
    with pytest.raises(ValueError, match=r"radius_m = .*(nan|inf|0\.0|-0\.001).*\(0, inf\)"):
        Particles.create([[0, 0, 0], [0.1, 0, 0]], [R, radius], RHO)


@pytest.mark.parametrize("e", [0.0, -0.5, 1.0001, float("nan")])
def test_bad_restitution_refused(e):
    with pytest.raises(ValueError, match=r"restitution = .* must be in \(0, 1\]"):
        _registry(restitution=e)


@pytest.mark.parametrize("nu", [0.5, 0.6, -1.0, float("nan")])
def test_bad_poisson_refused(nu):
    with pytest.raises(ValueError, match=r"poisson_ratio = .* must be in \(-1, 0.5\)"):
        ContactRegistry([Material("bead", 1e7, nu, RHO)], default=PairModel())


@pytest.mark.parametrize("field", ["friction", "rolling_friction", "twisting_friction"])
@pytest.mark.parametrize("mu", [-0.1, float("nan")])
def test_bad_friction_refused(field, mu):
    with pytest.raises(ValueError, match=rf"{field} = .* must be finite and >= 0"):
        _registry(**{field: mu})


@pytest.mark.parametrize("E", [0.0, -1.0, float("inf"), float("nan")])
def test_bad_youngs_modulus_refused(E):
    with pytest.raises(ValueError, match=r"youngs_modulus_pa = .* \(0, inf\) Pa"):
        _registry(E)


@pytest.mark.parametrize("name", ["position_m", "velocity_m_s", "omega_rad_s"])
def test_nan_positions_and_velocities_refused(name):
    x = np.array([[0, 0, 0], [0.1, 0, 0]], float)
    bad = x.copy()
    bad[1, 2] = np.nan
    kw = {"position_m": x, "velocity_m_s": None, "omega_rad_s": None}
    kw[name] = bad
    with pytest.raises(ValueError, match=rf"{name} = .*nan.*\(particle 1\).*finite"):
        Particles.create(kw.pop("position_m"), R, RHO, **kw)


@pytest.mark.parametrize("rho", [0.0, -1.0, float("nan")])
def test_bad_density_refused(rho):
    with pytest.raises(ValueError, match=r"density_kg_m3 = .*\(0, inf\)"):
        Particles.create([[0, 0, 0]], R, rho)


@pytest.mark.parametrize("dt", [0.0, -1e-6, float("nan"), float("inf")])
def test_bad_timestep_refused(dt):
    p = Particles.create([[0, 0, 0.1]], R, RHO)
    with pytest.raises(UnsafeTimestepError, match="safe value|unsafe"):
        Engine(p, _registry(), dt_s=dt)
