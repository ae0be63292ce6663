"""model.flight_drag: the rising gas's drag on the burden's free flight (charging/flight_drag.py),
against Stokes' and Newton's terminal speeds, the closed-form fall under quadratic drag, and
the drag-free parabola it must reduce to."""

import math

import numpy as np
import pytest

from cases import CaseError, loads_case
from charging import flight_drag as fd
from charging.trajectory import chute_exit, landing_point
from coupling.model import build_model

from .conftest import DEMO, no_gas

G = 9.81
MU, RHO_G = 2.2e-5, 2.1     # the demo's top gas, about


def _drag(d_m=0.04, rho_p=1050.0, w=0.0, rho_g=RHO_G, mu=MU):
    return fd.FlightDrag(d_m, rho_p, rho_g, mu, w)


def test_the_drag_coefficient_is_stokes_at_low_and_newton_at_high_reynolds_numbers():
    assert fd.drag_coefficient(1e-6) == pytest.approx(24e6, rel=1e-4)
    assert fd.drag_coefficient(5e4) == 0.44
    assert fd.drag_coefficient(1000.0) == pytest.approx(0.44, rel=0.01)     # the two laws meet


def test_terminal_speeds_are_stokes_and_newton():
    """A 1 um grain (Re ~ 1e-5, where Schiller-Naumann's correction is 5e-5): Stokes' (rho_p - rho_g) g d^2 / (18 mu); a 40 mm coke lump
    (Re ~ 1e5): Newton's sqrt(4 g d (rho_p - rho_g) / (3 C_d rho_g)) with C_d = 0.44."""
    fine = _drag(d_m=1e-6, rho_p=3300.0)
    stokes = (3300.0 - RHO_G) * G * 1e-12 / (18 * MU)
    assert fd.terminal_speed_m_s(fine, G) == pytest.approx(stokes, rel=1e-4)
    lump = _drag()
    newton = math.sqrt(4 * G * 0.04 * (1050.0 - RHO_G) / (3 * 0.44 * RHO_G))
    assert fd.terminal_speed_m_s(lump, G) == pytest.approx(newton, rel=1e-10)


@pytest.mark.parametrize("w", [0.0, 0.85, 3.0])
def test_a_vertical_fall_is_the_closed_form_of_quadratic_drag(w):
    """Thrown down at 3 m/s (Re > 10^4 throughout, C_d = 0.44): with k = (3/4)(rho_g/rho_p) C_d/d,
    g' = g (1 - rho_g/rho_p), v_t = sqrt(g'/k) and u the speed down through the gas (u0 = 3 + w),
    u(t) = v_t tanh(a + g' t / v_t), a = atanh(u0 / v_t), and the fall through the gas is
    (v_t^2/g') ln(cosh(a + g' t/v_t) / cosh(a)); the gas, rising at w, carries the lump up w t."""
    drag = _drag(w=w)
    fl = fd.flight(1.0, 5.0, 0.0, 0.0, -3.0, drag, -10.0, 5.0, G)
    ratio = RHO_G / 1050.0
    k, gp = 0.75 * ratio * 0.44 / 0.04, G * (1 - ratio)
    vt = math.sqrt(gp / k)
    a = math.atanh((3.0 + w) / vt)
    for t in np.linspace(0.1, fl.t_end, 7):
        x, y, z, vx, vy, vz = fl.state(t)
        fall = vt**2 / gp * math.log(math.cosh(a + gp * t / vt) / math.cosh(a))
        assert z == pytest.approx(5.0 - fall + w * t, abs=1e-8)
        assert -vz == pytest.approx(vt * math.tanh(a + gp * t / vt) - w, abs=1e-8)
        assert (x, y, vx, vy) == (1.0, 0.0, 0.0, 0.0)


def test_the_horizontal_path_is_the_drag_free_line_travelled_more_slowly():
    fl = fd.flight(1.5, 2.0, 4.0, 2.0, -3.0, _drag(d_m=0.016, rho_p=3300.0, w=1.0), -10.0, 50.0, G)
    for t in np.linspace(0.05, fl.t_end, 9):
        x, y, _, vx, vy, _ = fl.state(t)
        assert y / (x - 1.5) == pytest.approx(0.5, rel=1e-9) and vy / vx == pytest.approx(0.5, rel=1e-9)
        assert x - 1.5 < 4.0 * t


def test_without_gas_the_landing_is_the_parabolas():
    """A gas of density 1e-9 kg/m3 and viscosity 1e-12 Pa s (the Stokes drag is the viscosity's):
    the landing on a V-shaped surface is the drag-free one."""
    ex = chute_exit(4.3, 40.0, 8.0, 0.4, 5.0, 5.0)
    r = np.linspace(0.0, 5.4, 201)
    z = -1.5 - 0.3 * np.abs(r - 2.5)
    free = landing_point(ex, r, z, 5.4)
    thin = landing_point(ex, r, z, 5.4, drag=_drag(rho_g=1e-9, mu=1e-12))
    for f in ("r_m", "z_m", "time_s", "speed_m_s", "v_r_m_s", "v_theta_m_s", "v_z_m_s"):
        assert getattr(thin, f) == pytest.approx(getattr(free, f), abs=1e-7)
    assert thin.hit_wall == free.hit_wall


def test_still_gas_shortens_the_flight_and_a_rising_gas_lengthens_it():
    """In still gas the drag slows the stream on every axis: it lands inward of the parabola.  A
    rising gas holds the fall back more than it slows the stream outward: the flight lasts longer
    and lands further out as the gas rises faster (16 mm sinter from the demo's 40 deg notch)."""
    ex = chute_exit(4.3, 40.0, 8.0, 0.4, 5.0, 5.0)
    r = np.linspace(0.0, 5.4, 201)
    z = np.full_like(r, -2.0)
    free = landing_point(ex, r, z, 5.4)
    lands = [landing_point(ex, r, z, 5.4, drag=_drag(d_m=0.016, rho_p=3300.0, w=w)) for w in (0.0, 1.0, 3.0, 6.0)]
    assert lands[0].r_m < free.r_m and lands[0].time_s > free.time_s
    assert all(a.r_m < b.r_m and a.time_s < b.time_s for a, b in zip(lands, lands[1:]))


def _case(extra: str, charging: str = "profile") -> str:
    text = no_gas(DEMO.read_text()).replace("coke_collapse = true", "coke_collapse = true\n" + extra)
    return text.replace('charging = "profile"', f'charging = "{charging}"')


def test_the_demo_with_drag_takes_the_gas_of_its_gas_table():
    """The gas velocity of the demo's 7,500 Nm3/min over its 5.4 m throat at 2.5 bar and 420 K:
    the normal flow times (420 / 273.15)(1.01325 / 2.5), over pi R^2."""
    m = build_model(loads_case(_case("flight_drag = true"), "d.toml"))
    expected = 7500.0 / 60.0 * (420.0 / 273.15) * (1.01325 / 2.5) / (math.pi * 5.4**2)
    assert m.charger.flight_gas.velocity_m_s == pytest.approx(expected, rel=1e-3)


def test_a_run_with_drag_records_its_gas(tmp_path):
    from .helpers import run_text
    on = run_text(tmp_path, "on", _case("flight_drag = true").replace("cycles = 10", "cycles = 1"))
    off = run_text(tmp_path, "off", _case("").replace("cycles = 10", "cycles = 1"))
    assert on["flight_gas"]["velocity_m_s"] == pytest.approx(0.850, abs=1e-3) and off["flight_gas"] is None
    assert on["flight_gas"]["density_kg_m3"] == pytest.approx(2.146, abs=1e-3)
    assert on["dumps"][1]["landing_r_m"] != off["dumps"][1]["landing_r_m"]


@pytest.mark.parametrize("extra, charging, key, words", [
    ("flight_gas_velocity_m_s = 1.0", "profile", "model.flight_gas_velocity_m_s", "has no effect"),
    ("flight_drag = true\nflight_gas_velocity_m_s = 30.0", "profile", "model.flight_gas_velocity_m_s",
     "the gas would carry it up"),
])
def test_drag_settings_that_cannot_work_are_refused(extra, charging, key, words):
    with pytest.raises(CaseError) as err:
        build_model(loads_case(_case(extra, charging), "d.toml"))
    assert err.value.key == key and words in str(err.value)


def test_still_gas_is_the_low_end():
    """flight_gas_velocity_m_s = 0 (the bottom of its range): the case builds, and the gas only
    resists the fall, so each material lands inward of its drag-free landing at notch 4."""
    from charging.program import dump_schedule
    case = loads_case(_case("flight_drag = true\nflight_gas_velocity_m_s = 0.0"), "d.toml")
    m = build_model(case)
    assert m.charger.flight_gas.velocity_m_s == 0.0
    burden, ch = m.new_burden(), case.chute
    for dump in case.program.dumps:
        mat = m.materials[m.index[dump.material]]
        _, rate = dump_schedule(dump.rings, ch.notch_angles_deg, ch.rpm, dump.mass_t * 1e3, ch.tilt_rate_deg_s,
                                case.model.tilt_step_deg)
        dragged = m.charger.landing(burden, mat, ch.notch_angles_deg[3], rate)
        m.charger.flight_gas, gas = None, m.charger.flight_gas
        free = m.charger.landing(burden, mat, ch.notch_angles_deg[3], rate)
        m.charger.flight_gas = gas
        assert dragged.r_m < free.r_m - 0.01 and dragged.time_s > free.time_s


def test_a_runs_later_dumps_reuse_its_flights():
    """A flight does not depend on the surface it lands on, so a run integrates each once: the
    demo's first cycle integrates its flights, and 3 more cycles on other surfaces none (the
    cache's key once held the surface's lowest point, and every dump integrated them again)."""
    from coupling.simulation import Simulation
    case = loads_case(_case("flight_drag = true").replace("cycles = 10", "cycles = 1"), "d.toml")
    fd.flight.cache_clear()
    Simulation(build_model(case)).run()
    first = fd.flight.cache_info().misses
    more = loads_case(_case("flight_drag = true").replace("cycles = 10", "cycles = 4"), "d.toml")
    Simulation(build_model(more)).run()
    info = fd.flight.cache_info()
    assert first > 10 and info.misses == first and info.hits > 3 * first


@pytest.mark.parametrize("drag", [False, True])
def test_the_programs_stream_paths_end_where_its_rings_land(tmp_path, drag):
    """trajectories.png's paths: each notch's centre line from the chute tip (offset by half the
    stream) to the landing the profile model charges that ring at, with and without drag."""
    from charging.program import dump_schedule
    from .helpers import run_text
    text = _case("flight_drag = true" if drag else "").replace("cycles = 10", "cycles = 1")
    m = build_model(loads_case(text, "d.toml"))
    burden = m.new_burden()
    paths = m.charger.stream_paths(burden)
    ch = m.case.chute
    assert [p["notch"] for p in paths] == [r.notch for d in m.case.program.dumps for r in d.rings]
    for p in paths:
        dump = m.case.program.dumps[p["dump"] - 1]
        mat = m.materials[m.index[dump.material]]
        _, rate = dump_schedule(dump.rings, ch.notch_angles_deg, ch.rpm, dump.mass_t * 1e3, ch.tilt_rate_deg_s,
                                m.case.model.tilt_step_deg)
        land = m.charger.landing(burden, mat, p["tilt_deg"], rate)
        assert p["landing_r_m"] == land.r_m
        assert p["r_m"][-1] == pytest.approx(land.r_m, abs=1e-9) and p["z_m"][-1] == pytest.approx(land.z_m, abs=1e-9)
        assert p["r_m"][0] == pytest.approx(p["chute_r_m"][1], abs=0.2) and p["z_m"][0] > p["z_m"][-1]
    out = run_text(tmp_path, "t", text)
    assert (tmp_path / "t" / "trajectories.png").stat().st_size > 10_000 and out["complete"]


def test_haider_levenspiel_at_sphericity_one_is_the_drag_curve_of_a_sphere():
    """Two fits of the standard drag curve: Haider-Levenspiel's general correlation at phi = 1
    against Schiller-Naumann (with Newton's 0.44) within 12 % from Re = 0.01 to 10^5; its
    coefficients at phi = 1 within 5 % of the same authors' fit for spheres alone (A 0.1806,
    B 0.6459, C 0.4251, D 6880.95, as the `fluids` library quotes them)."""
    for re in (1e-2, 0.1, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5):
        assert fd.drag_coefficient(re, 1.0) == pytest.approx(fd.drag_coefficient(re), rel=0.12)
    for got, fit in zip(fd.haider_levenspiel_coefficients(1.0), (0.1806, 0.6459, 0.4251, 6880.95)):
        assert got == pytest.approx(fit, rel=0.05)


def test_a_lump_drags_more_than_a_sphere_and_falls_slower():
    """Lower sphericity, more drag at a burden's Reynolds numbers (10^3-10^5), a lower terminal
    speed, and a landing further inward in still gas."""
    for re in (1e3, 1e4, 1e5):
        cds = [fd.drag_coefficient(re, phi) for phi in (1.0, 0.85, 0.72, 0.65)]
        assert all(a < b for a, b in zip(cds, cds[1:]))
    sphere, lump = _drag(), fd.FlightDrag(0.04, 1050.0, RHO_G, MU, 0.0, 0.65)
    assert fd.terminal_speed_m_s(lump) < 0.5 * fd.terminal_speed_m_s(sphere)
    ex = chute_exit(4.3, 40.0, 8.0, 0.4, 5.0, 5.0)
    r = np.linspace(0.0, 5.4, 201)
    z = np.full_like(r, -2.0)
    free = landing_point(ex, r, z, 5.4).r_m
    assert landing_point(ex, r, z, 5.4, drag=lump).r_m < landing_point(ex, r, z, 5.4, drag=sphere).r_m < free
