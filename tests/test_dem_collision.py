"""Head-on collisions against closed forms: restitution and the Hertz contact duration.

* Restitution: the Tsuji/EDEM dashpot (seeds/README item 2) on a Hertz spring, and the
  linear dashpot on a Hooke spring, return the set e independently of the impact speed
  (Tsuji et al. 1992; Antypov & Elliott 2011 for the Hertz case).
* Duration of an elastic Hertz impact: t = 2.87·(m*²/(R*·E*²·v))^(1/5) (Johnson 1985, §11.4),
  v the relative approach speed.

The error of the discrete collision depends on where the contact starts within a step
(the dashpot switches on with a jump of its derivative, Hertz, or of its value, Hooke), so
each case runs several start phases and the worst one must pass.  Time steps: Hertz at
T_Rayleigh/20 (at /10 the worst phase of e = 0.1 is 3.3 % off, see docs/dem.md); Hooke
with seed 004's k_n for Δt₀ = 1e-4 s run at Δt₀/32 (the jump of the linear dashpot at
contact onset makes its error first order in Δt: e = 0.1 needs ~280 steps per contact).
"""

import math

import numpy as np
import pytest

from charging.dem import ContactRegistry, Engine, Material, PairModel, Particles, Plane
from charging.dem.registry import effective_youngs
from charging.dem.timestep import hertz_contact_time_s, kn_for_timestep, rayleigh_time_s

R = 0.005
RHO = 2500.0
MAT = Material("bead", 1.0e7, 0.25, RHO)


TR = rayleigh_time_s(R, RHO, MAT.youngs_modulus_pa, MAT.poisson_ratio)
MASS = RHO * 4 / 3 * math.pi * R**3


def _pair(model, v_rel, dt=None, radii=(R, R), gap=1e-5):
    x0 = -radii[0] - gap
    x1 = radii[1] + gap
    p = Particles.create([[x0, 0, 0], [x1, 0, 0]], np.array(radii), RHO,
                         velocity_m_s=[[0.5 * v_rel, 0, 0], [-0.5 * v_rel, 0, 0]])
    return Engine(p, ContactRegistry([MAT], default=model), gravity_m_s2=(0, 0, 0), dt_s=dt)


def _collide(eng, max_steps=4000):
    """Run until the pair has separated; (relative speed after, contact time from the overlap history)."""
    p = eng.particles
    overlaps = []
    for _ in range(max_steps):
        eng.run(1)
        x = p.by_pid("position_m")
        r = p.by_pid("radius_m")
        overlaps.append(r[0] + r[1] - (x[1, 0] - x[0, 0]))
        if len(overlaps) > 3 and overlaps[-1] < 0 and max(overlaps) > 0 and overlaps[-2] < 0:
            break
    v = p.by_pid("velocity_m_s")
    ov = np.array(overlaps)
    k = np.nonzero(ov > 0)[0]
    # linear interpolation of the overlap's zero crossings at both ends of the contact
    a, b = k[0], k[-1]
    t_in = a - ov[a] / (ov[a] - ov[a - 1])
    t_out = b + ov[b] / (ov[b] - ov[b + 1])
    return v[1, 0] - v[0, 0], (t_out - t_in) * eng.dt_s


def _worst_phase(model, v_rel, dt, phases=4):
    worst = 0.0
    for k in range(phases):
        eng = _pair(model, v_rel, dt=dt, gap=1e-6 + v_rel * dt * k / phases)
        v_after, _ = _collide(eng, 20000)
        worst = max(worst, abs(v_after / v_rel / model.restitution - 1.0))
    return worst


@pytest.mark.parametrize("e", [0.1, 0.5, 0.9])
@pytest.mark.parametrize("v_rel", [0.2, 0.8])
def test_hertz_tsuji_restitution(e, v_rel):
    model = PairModel(normal="hertz", damping="tsuji", tangential="none", restitution=e)
    assert _worst_phase(model, v_rel, TR / 20) < 0.02


@pytest.mark.parametrize("e", [0.1, 0.5, 0.9])
def test_hooke_linear_restitution(e):
    dt0 = 1e-4
    model = PairModel(normal="hooke", damping="linear", tangential="none", restitution=e,
                      kn_n_m=kn_for_timestep(MASS, dt0))
    assert _worst_phase(model, 1.0, dt0 / 32, phases=3) < 0.02


@pytest.mark.parametrize("v_rel", [0.1, 0.5, 1.0])
def test_hertz_contact_duration(v_rel):
    eng = _pair(PairModel(normal="hertz", damping="none", tangential="none", restitution=1.0), v_rel)
    v_after, t_contact = _collide(eng)
    expected = hertz_contact_time_s(MASS / 2, R / 2, effective_youngs(MAT, MAT), v_rel)
    assert t_contact == pytest.approx(expected, rel=0.03)
    assert v_after == pytest.approx(v_rel, rel=1e-3)  # elastic


def test_unequal_spheres_conserve_momentum():
    eng = _pair(PairModel(restitution=0.5, friction=0.3), 1.0, radii=(R, 2 * R))
    _collide(eng)
    p = eng.particles
    mom = (p.mass_kg[:, None] * p.velocity_m_s).sum(axis=0)
    m = p.by_pid("mass_kg")
    assert mom[0] == pytest.approx(0.5 * (m[0] - m[1]), abs=1e-15)


@pytest.mark.parametrize("e", [0.1, 0.5, 0.9])
def test_wall_restitution(e):
    """Sphere dropped on a plane of its own material: rebound speed e·v (m* = m, R* = R)."""
    v = 1.0
    p = Particles.create([[0, 0, R + 1e-5]], R, RHO, velocity_m_s=[[0, 0, -v]])
    eng = Engine(p, ContactRegistry([MAT], default=PairModel(tangential="none", restitution=e)),
                 walls=[Plane((0, 0, 0), (0, 0, 1), material="bead")], gravity_m_s2=(0, 0, 0), dt_s=TR / 20)
    touched = False
    for _ in range(3000):
        eng.run(1)
        z = p.position_m[0, 2]
        touched |= z < R
        if touched and z > R + 1e-6:
            break
    assert p.velocity_m_s[0, 2] == pytest.approx(e * v, rel=0.02)


def test_peak_overlap_is_the_largest_overlap_of_the_run():
    """Engine.peak_overlap, the overlap guard's figure that the cycle reports per dump
    (`max_overlap_ratio`), is the largest overlap / smaller radius of any step: the
    positions' own maximum, and for an elastic Hooke impact the closed form
    δ_max = v·sqrt(m*/k_n)."""
    dt0 = 1e-4
    k_n = kn_for_timestep(MASS, dt0)
    v_rel = 1.0
    eng = _pair(PairModel(normal="hooke", damping="none", tangential="none", restitution=1.0, kn_n_m=k_n), v_rel,
                dt=dt0 / 64)
    p = eng.particles
    seen = 0.0
    for _ in range(4000):
        eng.run(1)
        x = p.by_pid("position_m")
        seen = max(seen, (2 * R - (x[1, 0] - x[0, 0])) / R)
        if seen > 0 and x[1, 0] - x[0, 0] > 2 * R + 1e-5:
            break
    assert eng.peak_overlap[0] == pytest.approx(seen, rel=1e-12)
    assert eng.peak_overlap[0] * R == pytest.approx(v_rel * math.sqrt(0.5 * MASS / k_n), rel=1e-3)
