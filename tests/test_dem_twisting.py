"""A sphere spinning about the normal of a plane stops as the twisting couple predicts.

Twisting ``constant_torque`` (charging/dem/contact_twisting.py): a couple of size
M = μ_tw·R̄·F_n against the spin about the contact normal, R̄ = R on a wall.  A sphere at
rest on a horizontal plane, spinning at ω₀ about the vertical, carries F_n = m·g, so

    I·dω/dt = −μ_tw·R·m·g   ⇒   dω/dt = −(5/2)·μ_tw·g/R,   at rest at t* = ω₀·R/((5/2)·μ_tw·g)

(I = (2/5)·m·R²), and it must then stay at rest.  A sphere rolling on the plane spins
about an axis in the tangent plane, so twisting must not change its deceleration.
"""

import math

import numpy as np
import pytest

from charging.dem import ContactRegistry, Engine, Material, PairModel, Particles, Plane
from charging.dem.registry import effective_youngs

R, RHO, G = 0.005, 2500.0, 9.81
MAT = Material("bead", 1.0e7, 0.25, RHO)
MASS = RHO * 4.0 / 3.0 * math.pi * R**3
DELTA0 = (MASS * G / (4.0 / 3.0 * effective_youngs(MAT, MAT) * math.sqrt(R))) ** (2.0 / 3.0)


def _engine(mu_tw, twisting="constant_torque", spin=20.0, v0=0.0, rolling="none", mu_r=0.0):
    model = PairModel(restitution=0.5, friction=0.5, rolling=rolling, rolling_friction=mu_r,
                      twisting=twisting, twisting_friction=mu_tw)
    p = Particles.create([[0, 0, R - DELTA0]], R, RHO, velocity_m_s=[[v0, 0, 0]],
                         omega_rad_s=[[0, v0 / R, spin]])
    eng = Engine(p, ContactRegistry([MAT], default=model), walls=[Plane((0, 0, 0), (0, 0, 1), material="bead")])
    eng.gravity_m_s2 = (0.0, 0.0, -G)
    return eng


def _series(eng, seconds, samples=30, column=2, quantity="omega_rad_s"):
    n = max(1, int(seconds / eng.dt_s / samples))
    t, y = [], []
    for _ in range(samples):
        eng.run(n)
        t.append(eng.time_s)
        y.append(getattr(eng.particles, quantity)[0, column])
    return np.array(t), np.array(y)


@pytest.mark.parametrize("mu_tw", [0.05, 0.3])
def test_spin_about_the_normal_decays_at_the_predicted_rate(mu_tw):
    alpha = 2.5 * mu_tw * G / R
    spin = 20.0
    eng = _engine(mu_tw, spin=spin)
    t, w = _series(eng, 0.6 * spin / alpha)
    assert w[-1] > 0.3 * spin
    slope = np.polyfit(t[5:], w[5:], 1)[0]
    assert slope == pytest.approx(-alpha, rel=0.02)


def test_comes_to_rest_at_the_predicted_time_and_stays():
    mu_tw, spin = 0.3, 20.0
    t_stop = spin * R / (2.5 * mu_tw * G)
    eng = _engine(mu_tw, spin=spin)
    eng.run(int(0.9 * t_stop / eng.dt_s))
    assert eng.particles.omega_rad_s[0, 2] == pytest.approx(0.1 * spin, abs=0.03 * spin)
    eng.run(int(0.2 * t_stop / eng.dt_s))
    assert abs(eng.particles.omega_rad_s[0, 2]) < 1e-3 * spin
    eng.run(int(t_stop / eng.dt_s))
    assert abs(eng.particles.omega_rad_s[0, 2]) < 1e-3 * spin
    assert np.all(np.isfinite(eng.particles.omega_rad_s))


def test_no_twisting_keeps_spinning():
    eng = _engine(0.3, twisting="none")
    t, w = _series(eng, 0.05)
    assert np.abs(w - 20.0).max() < 1e-6


def test_twisting_leaves_a_rolling_sphere_alone():
    """Rolling on the plane is spin in the tangent plane: the twisting couple is zero."""
    v0, mu_r = 0.2, 0.05
    decel = []
    for twisting in ("none", "constant_torque"):
        eng = _engine(0.3, twisting=twisting, spin=0.0, v0=v0, rolling="constant_torque", mu_r=mu_r)
        t, v = _series(eng, 0.3, quantity="velocity_m_s", column=0)
        decel.append(np.polyfit(t[5:], v[5:], 1)[0])
    assert decel[0] == pytest.approx(-5.0 / 7.0 * mu_r * G, rel=0.02)
    assert decel[1] == pytest.approx(decel[0], rel=1e-9)


@pytest.mark.parametrize("mu_tw", [10.0, 1e-6])
def test_extreme_twisting_friction_neither_reverses_nor_blows_up(mu_tw):
    """μ_tw at the lab schema's upper end stops the spin within a few steps without reversing it
    (the I_red·|ω_n|/Δt limit); a vanishing μ_tw leaves it spinning at the predicted rate."""
    spin = 20.0
    eng = _engine(mu_tw, spin=spin)
    t, w = _series(eng, 0.01, samples=50)
    assert np.all(np.isfinite(w)) and np.all(w >= 0.0) and np.all(np.diff(w) <= 1e-12)
    if mu_tw > 1.0:
        assert w[-1] < 1e-3 * spin
    else:
        assert w[-1] == pytest.approx(spin - 2.5 * mu_tw * G / R * t[-1], abs=1e-6)
