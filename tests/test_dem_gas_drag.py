"""The rising gas's drag on DEM parcels in free flight (charging/dem/gas_drag.py), against the
fast path's drag (charging/flight_drag.py, a numpy reference), the closed-form fall under
quadratic drag, and the DOP853 flight of the same lump; a parcel in contact feels none.  (With
the JIT off: tests/test_kernels_nojit.py.)"""

import json
import math

import numpy as np
import pytest

from charging import flight_drag as fd
from charging.dem import ContactRegistry, Engine, Material, PairModel, Particles, Plane
from charging.dem.gas_drag import NCOL, drag_acceleration, drag_table
from charging.dem.state import restore_engine, save_state

from .conftest import ROOT

G = 9.81
MU, RHO_G = 2.2e-5, 2.1
COKE = Material("coke", 1.0e7, 0.25, 1050.0)
WALL = Material("wall", 1.0e7, 0.25, 7800.0)
MODEL = PairModel("hertz", "tsuji", "mindlin", "none", restitution=0.3, friction=0.5)


def _registry():
    return ContactRegistry([COKE, WALL], pairs={("coke", "coke"): MODEL, ("coke", "wall"): MODEL})


def _row(table, m=0):
    return tuple(float(x) for x in table[m])


@pytest.mark.parametrize("phi", [None, 0.72])
def test_the_kernel_is_the_fast_paths_drag(phi):
    """Random velocities from rest to 30 m/s (Re from 0 to 10^5, across Schiller-Naumann's
    switch to Newton's 0.44 at Re = 1000), grain to lump: the kernel's acceleration plus g is
    charging.flight_drag.acceleration to 1e-12."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        d = 10 ** rng.uniform(-4, -1.3)
        rho_p = rng.uniform(900, 4000)
        w = rng.uniform(0, 3)
        v = rng.normal(size=3) * 10 ** rng.uniform(-3, 1.5)
        cg = rng.choice([1.0, 2.0, 3.5])
        table = drag_table(1, {0: (cg, phi)}, RHO_G, MU, w)
        radius = 0.5 * d * cg
        mass = rho_p * math.pi / 6.0 * (2 * radius) ** 3
        got = np.array(drag_acceleration(*v, radius, mass, _row(table), 0.0, 0.0, -G)) + [0, 0, -G]
        want = fd.acceleration(v, fd.FlightDrag(d, rho_p, RHO_G, MU, w, phi), G)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14 * np.abs(want).max())
    # at rest in still gas: buoyancy alone, and finite (the Stokes limit)
    table = drag_table(1, {0: (1.0, phi)}, RHO_G, MU, 0.0)
    a = drag_acceleration(0.0, 0.0, 0.0, 0.02, 1050.0 * math.pi / 6 * 0.04**3, _row(table), 0.0, 0.0, -G)
    assert a == pytest.approx((0.0, 0.0, G * RHO_G / 1050.0), rel=1e-12)


def _falling(w, cg=1.0, phi=None, v0=(0.0, 0.0, -3.0), parallel=False, walls=(), z0=20.0):
    d = 0.04
    parts = Particles.create([[0.5, 0.0, z0]], 0.5 * d * cg, 1050.0, velocity_m_s=v0)
    return Engine(parts, _registry(), walls=walls, dt_s=1e-4, parallel=parallel,
                  drag=drag_table(2, {0: (cg, phi)}, RHO_G, MU, w))


@pytest.mark.parametrize("w", [0.0, 3.0])
def test_a_parcels_fall_is_the_closed_form_of_quadratic_drag(w):
    """A 40 mm sphere thrown down at 3 m/s (Re > 10^4 throughout: C_d = 0.44), coarse-grained 2x:
    with k = (3/4)(rho_g/rho_p) C_d/d at the true d, the fall through the gas is
    (v_t^2/g') ln(cosh(a + g't/v_t)/cosh a), a = atanh(u0/v_t) (tests/test_flight_drag.py's
    reference).  Velocity Verlet at 1e-4 s: within 1e-7 m after 1.5 s."""
    eng = _falling(w, cg=2.0)
    ratio = RHO_G / 1050.0
    k, gp = 0.75 * ratio * 0.44 / 0.04, G * (1 - ratio)
    vt = math.sqrt(gp / k)
    a = math.atanh((3.0 + w) / vt)
    for _ in range(3):
        eng.run(5000)
        t = eng.time_s
        x, y, z = eng.particles.position_m[0]
        fall = vt**2 / gp * math.log(math.cosh(a + gp * t / vt) / math.cosh(a))
        assert z == pytest.approx(20.0 - fall + w * t, abs=1e-7)
        assert -eng.particles.velocity_m_s[0, 2] == pytest.approx(vt * math.tanh(a + gp * t / vt) - w, abs=1e-8)
        assert (x, y) == (0.5, 0.0)
    drag_free = 20.0 - 3.0 * t - 0.5 * G * t * t
    assert z - drag_free > 0.3          # the drag is no rounding: 0.3 m over 1.5 s


def test_a_flight_from_the_chute_tip_is_the_fast_paths_flight():
    """A lump of shape factor 0.72 (Haider-Levenspiel) leaving at 4 m/s out, 1.5 m/s across and
    2 m/s down into gas rising at 2 m/s, as one parcel of 3x its size: after 1.2 s it is where
    charging.flight_drag.flight (DOP853, rtol 1e-10) puts the lump, to 1e-7 m."""
    eng = _falling(2.0, cg=3.0, phi=0.72, v0=(4.0, 1.5, -2.0))
    fl = fd.flight(0.5, 20.0, 4.0, 1.5, -2.0, fd.FlightDrag(0.04, 1050.0, RHO_G, MU, 2.0, 0.72), -50.0, 100.0, G)
    eng.run(12000)
    want = fl.state(eng.time_s)
    np.testing.assert_allclose(eng.particles.position_m[0], want[:3], atol=1e-7)
    np.testing.assert_allclose(eng.particles.velocity_m_s[0], want[3:], atol=1e-7)
    free = fd.flight(0.5, 20.0, 4.0, 1.5, -2.0, fd.FlightDrag(0.04, 1050.0, RHO_G, MU, 0.0, 0.72), -50.0, 100.0, G)
    assert np.linalg.norm(want[:3] - free.state(eng.time_s)[:3]) > 0.1   # the gas moves it


def test_a_parcel_at_rest_on_the_floor_feels_no_drag():
    """A lump resting on a plane in gas rising at 3 m/s (drag would be 6 % of its weight): it
    settles as without drag, to the bit, because it is in contact."""
    floor = [Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), material="wall")]
    runs = []
    for table in (drag_table(2, {0: (1.0, None)}, RHO_G, MU, 3.0), None):
        parts = Particles.create([[0.0, 0.0, 0.0199]], 0.02, 1050.0)
        eng = Engine(parts, _registry(), walls=floor, dt_s=1e-5, drag=table)
        eng.run(20000)
        runs.append(eng.particles.position_m[0].copy())
    assert np.array_equal(*runs)
    assert runs[0][2] == pytest.approx(0.02, abs=1e-4)


def test_serial_and_parallel_and_a_restart_give_the_same_bits(tmp_path):
    """A cloud of parcels, some colliding, in rising gas: the prange kernels give the serial
    bits, and an engine restored from a state saved mid-way (the table saved with it) ends
    where the run made in one go ends."""
    rng = np.random.default_rng(5)
    grid = np.stack(np.meshgrid(*[np.arange(4) * 0.05] * 3, indexing="ij"), -1).reshape(-1, 3)
    pos = grid[:60] + rng.uniform(-0.004, 0.004, (60, 3)) + [0, 0, 0.3]
    vel = rng.normal(size=(60, 3))
    floor = [Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), material="wall")]
    ends = []
    for parallel in (False, True):
        eng = Engine(Particles.create(pos, 0.02, 1050.0, velocity_m_s=vel), _registry(), walls=floor, dt_s=1e-5,
                     parallel=parallel, drag=drag_table(2, {0: (1.0, 0.72)}, RHO_G, MU, 2.0))
        eng.run(4000)
        ends.append(eng.particles.by_pid("position_m"))
        if not parallel:
            save_state(tmp_path / "s.h5", eng)
            eng.run(3000)
            ends.append(eng.particles.by_pid("position_m"))
    assert np.array_equal(ends[0], ends[2])     # serial and parallel after 4000 steps
    back = restore_engine(tmp_path / "s.h5", _registry(), walls=floor)
    assert np.array_equal(back.drag, drag_table(2, {0: (1.0, 0.72)}, RHO_G, MU, 2.0))
    back.run(3000)
    assert np.array_equal(back.particles.by_pid("position_m"), ends[1])
    assert eng.peak_overlap[0] > 0.0            # the parcels collided: drag on and off


def test_bad_tables_are_refused():
    with pytest.raises(ValueError, match="shape"):
        Engine(Particles.create([[0, 0, 1.0]], 0.02, 1050.0), _registry(), dt_s=1e-5, drag=np.zeros((3, NCOL)))
    for bad in ({0: (0.5, None)}, {0: (1.0, 1.5)}):
        with pytest.raises(ValueError, match="drag_table"):
            drag_table(2, bad, RHO_G, MU, 1.0)
    with pytest.raises(ValueError, match="gas_velocity"):
        drag_table(2, {0: (1.0, None)}, RHO_G, MU, -1.0)


QUICK = (ROOT / "cases" / "demo-dem-quick.toml").read_text()


def _quick(extra: str) -> str:
    return QUICK.replace("cycles = 2", "cycles = 1").replace('charging = "dem"', 'charging = "dem"\n' + extra)


def test_a_dem_cycle_with_drag_conserves_mass_and_drags_each_material_at_its_size(tmp_path):
    """demo-dem-quick's cycle in gas rising at 4 m/s: parcel mass conserved, the gas recorded as
    on the fast path, and the engine's table that of each material's coarse-graining (coke 4x,
    sinter 6x) and shape factor; the walls' materials get none."""
    import h5py
    from charging.flight_drag import haider_levenspiel_coefficients
    from .helpers import run_text
    s = run_text(tmp_path, "on", _quick("flight_drag = true\nflight_gas_velocity_m_s = 4.0"))
    assert s["conservation"]["parcel_mass_rel_error"] <= 1e-9
    assert s["flight_gas"]["velocity_m_s"] == 4.0 and s["flight_gas"]["law"] == "haider_levenspiel"
    with h5py.File(tmp_path / "on" / "checkpoints" / "dem_00002.h5") as f:
        table = f["drag"][()]
        names = json.loads(f["registry"].attrs["material_names"])
    assert names == ["coke", "sinter", "steel", "pole"]
    assert table[0, 1] == pytest.approx(2 / 4) and table[1, 1] == pytest.approx(2 / 6)
    assert tuple(table[1, 3:7]) == pytest.approx(haider_levenspiel_coefficients(0.65))
    assert np.all(table[:2, 9] == 4.0) and np.all(table[2:] == 0.0)


def test_the_dem_refuses_a_gas_that_carries_its_finest_parcels_up():
    """Gas at 11.8 m/s (1.72 kg/m3): a 36 mm coke lump (the Sauter diameter, the fast path's) falls
    through it at 12.3 m/s, a 30 mm one (the DEM's finest class) only at 11.2 m/s: the profile path builds,
    the DEM path is refused before any work, naming the key and the class."""
    from cases import CaseError, loads_case
    from coupling.model import build_model
    extra = "flight_drag = true\nflight_gas_velocity_m_s = 11.8"
    build_model(loads_case(_quick(extra).replace('charging = "dem"', 'charging = "profile"'), "q.toml"))
    with pytest.raises(CaseError) as err:
        build_model(loads_case(_quick(extra), "q.toml"))
    assert err.value.key == "model.flight_gas_velocity_m_s" and "finest size, 30 mm" in str(err.value)
