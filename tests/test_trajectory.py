"""Tests of charging.trajectory against closed forms (not written by us) and known trends."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from charging.trajectory import ChuteExit, chute_exit, landing_point, stream_lines

G = 9.81
L, FEED, PIVOT = 4.3, 4.0, 20.0


def v0_along(tilt_deg, feed=FEED):
    return feed * math.cos(math.radians(tilt_deg))


def flat(z, wall=4.0):
    return np.array([0.0, wall]), np.array([z, z])


# --- chute: closed forms ------------------------------------------------------------------

@pytest.mark.parametrize("tilt", [0.0, 20.0, 45.0, 60.0, 89.0])
@pytest.mark.parametrize("s0", [0.0, 0.6])
def test_frictionless_static_energy_and_time(tilt, s0):
    a = math.radians(tilt)
    ex = chute_exit(L, tilt, 0.0, 0.0, FEED, PIVOT, start_m=s0)
    v0 = v0_along(tilt)
    v = math.sqrt(v0**2 + 2 * G * (L - s0) * math.cos(a))
    assert ex.speed_m_s == pytest.approx(v, rel=1e-6)
    assert ex.time_on_chute_s == pytest.approx((v - v0) / (G * math.cos(a)), rel=1e-6)
    assert ex.v_tangential_m_s == 0.0
    assert ex.tip_r_m == pytest.approx(L * math.sin(a), rel=1e-12)
    assert ex.tip_z_m == pytest.approx(PIVOT - L * math.cos(a), rel=1e-12)
    assert ex.v_vertical_m_s == pytest.approx(-v * math.cos(a), rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("tilt", [10.0, 30.0, 50.0, 60.0, 80.0])
@pytest.mark.parametrize("rpm", [5.0, 12.0, 20.0])
@pytest.mark.parametrize("s0", [0.0, 0.7])
def test_frictionless_rotating_jacobi_integral(tilt, rpm, s0):
    """Rotating frame, no friction: Coriolis does no work, so
    v^2 = v0^2 + 2 g (L - s0) cos a + w^2 sin^2 a (L^2 - s0^2)."""
    a, w = math.radians(tilt), 2 * math.pi * rpm / 60
    ex = chute_exit(L, tilt, rpm, 0.0, FEED, PIVOT, start_m=s0)
    v2 = v0_along(tilt)**2 + 2 * G * (L - s0) * math.cos(a) + (w * math.sin(a))**2 * (L**2 - s0**2)
    assert ex.speed_m_s == pytest.approx(math.sqrt(v2), rel=1e-6)
    assert ex.v_tangential_m_s == pytest.approx(w * L * math.sin(a), rel=1e-12)
    assert ex.v_radial_m_s == pytest.approx(ex.speed_m_s * math.sin(a), rel=1e-12)


@pytest.mark.parametrize("tilt", [20.0, 40.0, 55.0, 70.0])
@pytest.mark.parametrize("mu", [0.1, 0.4, 0.7])
def test_constant_friction_static(tilt, mu):
    """rpm 0: constant deceleration, v^2 = v0^2 + 2 g (cos a - mu sin a)(L - s0);
    where that is negative the burden must be reported as stopping."""
    a = math.radians(tilt)
    v2 = v0_along(tilt)**2 + 2 * G * (math.cos(a) - mu * math.sin(a)) * L
    if v2 > 0.0:
        ex = chute_exit(L, tilt, 0.0, mu, FEED, PIVOT)
        assert ex.speed_m_s == pytest.approx(math.sqrt(v2), rel=1e-6)
    else:
        with pytest.raises(ValueError, match="burden stops on the chute"):
            chute_exit(L, tilt, 0.0, mu, FEED, PIVOT)


def test_hybrid_liner_two_zones_static():
    tilt, mu_up, mu_lo, split, s0 = 45.0, 0.6, 0.2, 1.5, 0.3
    a = math.radians(tilt)
    v1sq = v0_along(tilt)**2 + 2 * G * (math.cos(a) - mu_up * math.sin(a)) * (split - s0)
    v2 = v1sq + 2 * G * (math.cos(a) - mu_lo * math.sin(a)) * (L - split)
    ex = chute_exit(L, tilt, 0.0, mu_lo, FEED, PIVOT, start_m=s0, friction_upper=mu_up,
                    friction_split_m=split)
    assert ex.speed_m_s == pytest.approx(math.sqrt(v2), rel=1e-6)
    # equal coefficients in both zones == one zone, also while rotating
    one = chute_exit(L, 35.0, 12.0, 0.3, FEED, PIVOT)
    two = chute_exit(L, 35.0, 12.0, 0.3, FEED, PIVOT, friction_upper=0.3, friction_split_m=2.0)
    assert two.speed_m_s == pytest.approx(one.speed_m_s, rel=1e-9)
    assert two.time_on_chute_s == pytest.approx(one.time_on_chute_s, rel=1e-9)


def linear_exit_time(b, k, c, s0, v0, length):
    """Time for s'' = b + k s - c s' (k > 0; closed-form exponentials) to reach length."""
    l1, l2 = (-c + math.sqrt(c * c + 4 * k)) / 2, (-c - math.sqrt(c * c + 4 * k)) / 2
    sp = -b / k
    A = (v0 - l2 * (s0 - sp)) / (l1 - l2)
    B = s0 - sp - A
    return brentq(lambda t: sp + A * math.exp(l1 * t) + B * math.exp(l2 * t) - length,
                  0.0, 10.0, xtol=1e-14)


@pytest.mark.parametrize("tilt", [30.0, 50.0])
@pytest.mark.parametrize("mu", [0.2, 0.6])
@pytest.mark.parametrize("rpm", [5.0, 10.0])
def test_rotating_friction_bracketed_by_linear_odes(tilt, mu, rpm):
    """max(N1, N2) <= |F_perp| <= N1 + N2 (N1 >= 0 on the chute here).  Dropping N1 or
    adding the two gives linear ODEs s'' = b + k s - c s' with closed-form solutions; by
    the comparison theorem for cooperative systems (dv/ds >= 0 part) their exit times
    bracket the true one.  The lower bound fails if Coriolis friction is left out."""
    a, w = math.radians(tilt), 2 * math.pi * rpm / 60
    sa, ca = math.sin(a), math.cos(a)
    assert L <= G / (w**2 * ca)  # N1 >= 0 all along the chute
    t = chute_exit(L, tilt, rpm, mu, FEED, PIVOT).time_on_chute_s
    c, v0 = 2 * mu * w * sa, v0_along(tilt)
    t_fast = linear_exit_time(G * ca, (w * sa)**2, c, 0.0, v0, L)
    t_slow = linear_exit_time(G * (ca - mu * sa), (w * sa)**2 + mu * w**2 * sa * ca, c,
                              0.0, v0, L)
    assert t_fast * (1 - 1e-9) < t < t_slow * (1 + 1e-9)


# --- chute: trends (Park et al., Fig. 12) -------------------------------------------------

RPMS = np.linspace(0.0, 20.0, 11)
MUS = np.linspace(0.0, 0.6, 7)


@pytest.mark.parametrize("tilt", [30.0, 40.0, 50.0])
def test_exit_speed_falls_with_friction(tilt):
    for rpm in (0.0, 10.0, 20.0):
        v = [chute_exit(L, tilt, rpm, mu, FEED, PIVOT).speed_m_s for mu in MUS]
        assert np.all(np.diff(v) < 0.0), (tilt, rpm, v)


@pytest.mark.parametrize("tilt", [30.0, 40.0, 50.0])
def test_exit_speed_grows_with_rpm(tilt):
    """The horizontal (inertial) exit speed grows with rpm over the whole range; the speed
    relative to the chute does so at low friction (at high friction and small tilt the
    Coriolis side-wall friction wins, which this model keeps)."""
    for mu in MUS:
        ex = [chute_exit(L, tilt, rpm, mu, FEED, PIVOT) for rpm in RPMS]
        vh = [math.hypot(e.v_radial_m_s, e.v_tangential_m_s) for e in ex]
        assert np.all(np.diff(vh) > 0.0), (tilt, mu, vh)
        if mu <= 0.1:
            v = [e.speed_m_s for e in ex]
            assert np.all(np.diff(v) > 0.0), (tilt, mu, v)


# --- chute: edge cases and errors ---------------------------------------------------------

@pytest.mark.parametrize("rpm", [0.0, 20.0])
def test_vertical_chute(rpm):
    ex = chute_exit(L, 0.0, rpm, 0.4, FEED, PIVOT)
    assert ex.speed_m_s == pytest.approx(math.sqrt(FEED**2 + 2 * G * L), rel=1e-6)
    assert ex.tip_r_m == 0.0 and ex.v_tangential_m_s == 0.0 and ex.v_radial_m_s == 0.0
    land = landing_point(ex, *flat(PIVOT - 10.0), 4.0)
    assert abs(land.r_m) < 1e-12 and not land.hit_wall
    assert land.z_m == pytest.approx(PIVOT - 10.0, abs=1e-9)


@pytest.mark.parametrize("rpm", [0.0, 20.0])
def test_tilt_60_lands_outward(rpm):
    ex = chute_exit(L, 60.0, rpm, 0.3, FEED, PIVOT)
    land = landing_point(ex, *flat(PIVOT - 8.0, wall=20.0), 20.0)
    vals = [getattr(land, k) for k in ("r_m", "z_m", "time_s", "speed_m_s", "v_z_m_s")]
    assert all(math.isfinite(x) for x in vals)
    assert land.r_m > ex.tip_r_m and land.time_s > 0.0 and land.v_z_m_s < 0.0


def test_stopping_burden_raises():
    with pytest.raises(ValueError, match="burden stops on the chute"):
        chute_exit(L, 80.0, 0.0, 0.9, FEED, PIVOT)
    with pytest.raises(ValueError, match="burden stops on the chute"):
        chute_exit(L, 80.0, 0.0, 0.9, 0.0, PIVOT)  # at rest from the start


@pytest.mark.parametrize("tilt", [-1.0, 89.5, 90.0, float("nan")])
def test_tilt_out_of_range(tilt):
    with pytest.raises(ValueError):
        chute_exit(L, tilt, 10.0, 0.3, FEED, PIVOT)


def test_results_are_cached():
    a = chute_exit(L, 33.0, 8.0, 0.25, FEED, PIVOT)
    assert chute_exit(L, np.float64(33.0), 8, 0.25, FEED, PIVOT) is a


@pytest.mark.parametrize("tilt", [5.0, 35.0, 70.0])
@pytest.mark.parametrize("mu", [0.0, 0.4])
@pytest.mark.parametrize("rpm", [0.0, 13.4, 20.0])
@pytest.mark.parametrize("feed", [0.0, 4.0])
def test_the_slide_agrees_with_scipys_dop853(tilt, mu, rpm, feed):
    """The fixed-step RK4 slide against scipy's DOP853 at rtol 1e-13 (an integrator we did not
    write), with rotation and friction, where no closed form exists: to 1e-10."""
    from scipy.integrate import solve_ivp
    a, w = math.radians(tilt), 2 * math.pi * rpm / 60
    sa, ca = math.sin(a), math.cos(a)

    def rhs(t, y):
        return y[1], G * ca + w**2 * y[0] * sa**2 - mu * math.hypot(G * sa - w**2 * y[0] * sa * ca, 2 * w * y[1] * sa)

    def out(t, y):
        return y[0] - L
    out.terminal, out.direction = True, 1.0
    ref = solve_ivp(rhs, (0.0, 100.0), (0.0, feed * ca), method="DOP853", rtol=1e-13, atol=1e-14, events=out)
    try:
        ex = chute_exit(L, tilt, rpm, mu, feed, PIVOT)
    except ValueError:
        assert ref.status != 1 or ref.y[1].min() <= 0.0      # it stops in the reference too
        return
    assert ex.speed_m_s == pytest.approx(ref.y_events[0][0][1], rel=1e-10)
    assert ex.time_on_chute_s == pytest.approx(ref.t_events[0][0], rel=1e-10)


@pytest.mark.parametrize("tilt,mu,rpm,feed", [(5.0, 0.0, 20.0, 0.0), (35.0, 0.4, 13.4, 4.0), (70.0, 0.6, 20.0, 4.0),
                                               (50.0, 0.2, 8.0, 0.0)])
def test_halving_the_slides_step_changes_the_exit_by_under_1e_11(tilt, mu, rpm, feed, monkeypatch):
    """The fixed RK4 step is converged: at half the step the exit speed and time move by under
    1e-11 relative (measured: at most 2.3e-12 over tilt 5-70 deg, mu 0-0.6, 0-20 rpm)."""
    from charging import trajectory
    a, w = math.radians(tilt), 2 * math.pi * rpm / 60
    args = (0.0, feed * math.cos(a), L, mu, a, w, G)
    v1, t1 = trajectory._slide(*args)
    monkeypatch.setattr(trajectory, "_SLIDE_STEP_S", trajectory._SLIDE_STEP_S / 2)
    v2, t2 = trajectory._slide(*args)
    assert v2 == pytest.approx(v1, rel=1e-11) and t2 == pytest.approx(t1, rel=1e-11)


def test_the_chute_exit_has_the_same_bits_whatever_blas_kernel():
    """OpenBLAS picks its kernels by processor; scipy's solve_ivp (the slide's integrator
    before) took its norms through them, and the exit's last bits changed with
    OPENBLAS_CORETYPE: a DEM run then became another draw on another machine."""
    import os
    import subprocess
    import sys
    code = ("from charging.trajectory import chute_exit\n"
            "for t, r, m in ((35.0, 8.0, 0.4), (48.0, 13.4, 0.3), (20.0, 0.0, 0.6)):\n"
            f"    e = chute_exit({L}, t, r, m, {FEED}, {PIVOT})\n"
            "    print(repr(e.speed_m_s), repr(e.time_on_chute_s))\n")
    out = set()
    for kernel in ("", "Nehalem", "Sandybridge"):
        env = dict(os.environ, OPENBLAS_CORETYPE=kernel)
        res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
        out.add(res.stdout)
    assert len(out) == 1, out


# --- free flight --------------------------------------------------------------------------

def flat_closed_form(ex, offset, drop):
    a = math.radians(ex.tilt_deg)
    x0, z0 = ex.tip_r_m + offset * math.cos(a), ex.tip_z_m + offset * math.sin(a)
    vz = ex.v_vertical_m_s
    t = (vz + math.sqrt(vz**2 + 2 * G * drop)) / G  # z0 + vz t - g t^2/2 = z0 - drop
    return x0, z0, t, math.hypot(x0 + ex.v_radial_m_s * t, ex.v_tangential_m_s * t)


@pytest.mark.parametrize("tilt,rpm,offset", [(40.0, 10.0, 0.0), (40.0, 10.0, 0.3),
                                             (25.0, 0.0, 0.2), (55.0, 18.0, 0.0)])
def test_flat_surface_landing(tilt, rpm, offset):
    ex = chute_exit(L, tilt, rpm, 0.3, FEED, PIVOT)
    drop = 6.0
    x0, z0, t, r = flat_closed_form(ex, offset, drop)
    land = landing_point(ex, *flat(z0 - drop, wall=30.0), 30.0, offset_perp_m=offset)
    assert not land.hit_wall
    assert land.time_s == pytest.approx(t, rel=1e-9)
    assert land.r_m == pytest.approx(r, rel=1e-9)
    assert land.z_m == pytest.approx(z0 - drop, abs=1e-9)
    vh2 = ex.v_radial_m_s**2 + ex.v_tangential_m_s**2
    assert land.speed_m_s**2 == pytest.approx(vh2 + ex.v_vertical_m_s**2 + 2 * G * drop, rel=1e-9)
    # gravity is vertical: horizontal speed and angular momentum about the axis are kept
    assert land.v_r_m_s**2 + land.v_theta_m_s**2 == pytest.approx(vh2, rel=1e-9)
    assert land.r_m * land.v_theta_m_s == pytest.approx(x0 * ex.v_tangential_m_s, rel=1e-9, abs=1e-12)
    if rpm > 0:
        radial_only = math.hypot(x0 + ex.v_radial_m_s * t, 0.0)
        assert land.r_m > radial_only  # tangential velocity moves the landing outward


def test_first_crossing_on_a_thin_ridge():
    ex = chute_exit(L, 40.0, 10.0, 0.3, FEED, PIVOT)
    x0, z0, t, r_flat = flat_closed_form(ex, 0.0, 6.0)
    # a thin ridge half way that pokes 1 cm above the trajectory: the stream must land on it
    t_mid = 0.5 * t
    r_mid = math.hypot(x0 + ex.v_radial_m_s * t_mid, ex.v_tangential_m_s * t_mid)
    z_mid = z0 + ex.v_vertical_m_s * t_mid - 0.5 * G * t_mid**2 + 0.01
    sr = np.array([0.0, r_mid - 0.02, r_mid, r_mid + 0.02, 30.0])
    sz = np.array([z0 - 6, z0 - 6, z_mid, z0 - 6, z0 - 6])
    land = landing_point(ex, sr, sz, 30.0)
    assert not land.hit_wall and abs(land.r_m - r_mid) < 0.02
    assert land.z_m == pytest.approx(np.interp(land.r_m, sr, sz), abs=1e-9)


def test_wall_hit():
    ex = chute_exit(L, 50.0, 15.0, 0.3, FEED, PIVOT)
    x0, z0, _, r_flat = flat_closed_form(ex, 0.0, 8.0)
    wall = 0.5 * (ex.tip_r_m + r_flat)
    sr, sz = np.array([0.0, wall]), np.array([z0 - 8.5, z0 - 7.5])
    land = landing_point(ex, sr, sz, wall)
    vr, vt = ex.v_radial_m_s, ex.v_tangential_m_s
    a, b, c = vr**2 + vt**2, 2 * x0 * vr, x0**2 - wall**2
    t_wall = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    assert land.hit_wall and land.r_m == wall and land.z_m == pytest.approx(z0 - 7.5, abs=1e-12)
    assert land.time_s == pytest.approx(t_wall, rel=1e-12)


def test_buried_tip_raises():
    ex = chute_exit(L, 40.0, 10.0, 0.3, FEED, PIVOT)
    with pytest.raises(ValueError, match="chute tip is buried"):
        landing_point(ex, *flat(ex.tip_z_m + 0.5, wall=6.0), 6.0)


def test_no_nan_over_a_grid():
    sr = np.linspace(0.0, 5.0, 26)
    sz = 10.0 + 1.5 * np.sin(sr) + 0.4 * sr  # bumpy burden surface
    n_ok = 0
    for tilt in (0.0, 15.0, 30.0, 45.0, 60.0, 75.0):
        for rpm in (0.0, 8.0, 20.0):
            for mu in (0.0, 0.25, 0.5):
                try:
                    ex = chute_exit(L, tilt, rpm, mu, FEED, PIVOT)
                except ValueError as err:
                    assert "burden stops on the chute" in str(err)
                    continue
                assert all(math.isfinite(v) for v in vars(ex).values())
                for offset in (0.0, 0.25):
                    land = landing_point(ex, sr, sz, 5.0, offset_perp_m=offset)
                    assert all(math.isfinite(float(v)) for v in vars(land).values())
                    assert 0.0 <= land.r_m <= 5.0
                    n_ok += 1
    assert n_ok >= 80


# --- stream lines -------------------------------------------------------------------------

def test_stream_lines_match_single_lines():
    sr, sz = flat(PIVOT - 10.0, wall=8.0)
    kw = dict(length_m=L, tilt_deg=38.0, rpm=9.0, feed_speed_m_s=FEED, pivot_z_m=PIVOT)
    lines = stream_lines(friction_liner=0.2, friction_burden=0.5, stream_thickness_m=0.3,
                         surface_r_m=sr, surface_z_m=sz, wall_radius_m=8.0,
                         friction_split_m=1.8, **kw)
    assert set(lines) == {"lower", "centre", "upper"}
    args = (L, 38.0, 9.0)
    lower = chute_exit(*args, 0.2, FEED, PIVOT, friction_upper=0.5, friction_split_m=1.8)
    centre = chute_exit(*args, 0.35, FEED, PIVOT, friction_upper=0.5, friction_split_m=1.8)
    upper = chute_exit(*args, 0.5, FEED, PIVOT)
    assert lines["lower"] == landing_point(lower, sr, sz, 8.0)
    assert lines["centre"] == landing_point(centre, sr, sz, 8.0, offset_perp_m=0.15)
    assert lines["upper"] == landing_point(upper, sr, sz, 8.0, offset_perp_m=0.3)
    assert isinstance(lower, ChuteExit)
