"""DEM output: .vtp/.pvd particle frames, HDF5 state and restart (docs/dem-output.md).

* The frames open with pyvista and hold the particles' arrays in pid order; the .pvd
  lists the simulated times and names its pieces relative to itself (the folder moves).
* Writes are atomic: a write that fails leaves neither a partial file nor a temporary one,
  and the previous .pvd / state file stays as it was.
* Restart: N steps, save, restore into a fresh engine, M steps  ==  N + M steps without
  interruption, bit for bit (every particle array, the list and its history, walls, time).
"""

import os
import shutil

import h5py
import numpy as np
import pytest
import pyvista as pv

from charging.dem import ContactRegistry, Cylinder, Engine, Material, PairModel, Particles, Plane
from charging.dem import output, state
from charging.dem.output import ParticleWriter, read_pvd, write_vtp
from charging.dem.particles import ARRAYS
from charging.dem.state import StateFormatError, load_rng, read_header, restore_engine, save_state

NO_JIT = os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0")
jit_only = pytest.mark.skipif(NO_JIT, reason="long run; the kernels run as Python under NUMBA_DISABLE_JIT")

BEAD = Material("bead", 1.0e7, 0.25, 2500.0)
ORE = Material("ore", 2.0e7, 0.3, 3500.0)
STEEL = Material("steel", 2.0e11, 0.3, 7800.0)


def _registry():
    model = PairModel(rolling="sds", restitution=0.5, friction=0.5, rolling_friction=0.1,
                      k_roll_n_m=1000.0, gamma_roll_n_s_m=0.5)
    return ContactRegistry([BEAD, ORE, STEEL], default=model)


def _walls():
    return [Plane((0, 0, 0), (0, 0, 1), material="steel"), Cylinder(0.06, material="steel")]


def _scene():
    """~290 spheres of two materials falling into a cylinder: contacts, walls, rebuilds."""
    rng = np.random.default_rng(1)
    g = np.stack(np.meshgrid(np.arange(6), np.arange(6), np.arange(8), indexing="ij"), -1).reshape(-1, 3) * 0.0125
    pos = g - [0.03125, 0.03125, -0.006] + rng.uniform(-1e-3, 1e-3, g.shape)
    n = len(pos)
    p = Particles.create(pos, rng.uniform(0.004, 0.005, n), 2500.0, material=rng.integers(0, 2, n),
                         velocity_m_s=rng.normal(0, 0.2, (n, 3)), dump_id=rng.integers(1, 4, n),
                         frozen=np.arange(n) < 3)
    return Engine(p, _registry(), _walls(), max_impact_speed_m_s=3.0)


# ---- .vtp / .pvd ------------------------------------------------------------------------------
def test_vtp_holds_the_particle_arrays(tmp_path):
    eng = _scene()
    eng.run(200)
    path = write_vtp(tmp_path / "f.vtp", eng.particles, eng.time_s, eng.steps_done)
    mesh = pv.read(path)
    p = eng.particles
    assert mesh.n_points == len(p) and mesh.n_verts == len(p)
    assert np.array_equal(mesh.points, p.by_pid("position_m"))
    for name, (attr, dtype) in output.POINT_ARRAYS.items():
        got = mesh.point_data[name]
        assert got.dtype == dtype, name
        assert np.array_equal(got, p.by_pid(attr).astype(dtype)), name
    assert mesh.point_data["velocity_m_s"].shape == (len(p), 3)
    assert np.array_equal(mesh.point_data["pid"], np.arange(len(p)))
    assert mesh.point_data["frozen"].sum() == 3 and set(mesh.point_data["material"]) == {0, 1}
    assert mesh.field_data["time_s"][0] == eng.time_s and mesh.field_data["step"][0] == 200


def test_empty_frame(tmp_path):
    mesh = pv.read(write_vtp(tmp_path / "e.vtp", Particles.empty()))
    assert mesh.n_points == 0 and "radius_m" in mesh.point_data


def test_pvd_times_every_steps_and_moved_folder(tmp_path):
    eng = _scene()
    w = ParticleWriter(tmp_path / "out", every_steps=40)
    w.run(eng, 130)
    assert eng.steps_done == 130
    entries = read_pvd(w.pvd_path)
    assert [t for t, _ in entries] == [k * 40 * eng.dt_s for k in range(4)]
    assert all(not f.startswith("/") and f.startswith("particles_frames/") for _, f in entries)
    moved = tmp_path / "elsewhere"
    shutil.move(tmp_path / "out", moved)
    reader = pv.get_reader(str(moved / "particles.pvd"))
    assert np.allclose(reader.time_values, [k * 40 * eng.dt_s for k in range(4)], rtol=1e-15, atol=0)
    reader.set_active_time_value(reader.time_values[2])
    block = reader.read()
    mesh = block[0] if isinstance(block, pv.MultiBlock) else block
    assert int(mesh.field_data["step"][0]) == 80 and mesh.n_points == len(eng.particles)


def test_every_seconds_lands_on_the_first_step_past_each_instant(tmp_path):
    eng = _scene()
    w = ParticleWriter(tmp_path, name="bed", every_s=2.5 * eng.dt_s)
    w.run(eng, 11)
    steps = [int(pv.read(tmp_path / f).field_data["step"][0]) for _, f in read_pvd(tmp_path / "bed.pvd")]
    assert steps == [0, 3, 5, 8, 10]


def test_writer_in_a_scene_loop_and_refusals(tmp_path):
    eng = _scene()
    w = ParticleWriter(tmp_path, every_steps=25)
    written = []
    for _ in range(10):
        eng.run(10)
        if w.maybe_write(eng):
            written.append(eng.steps_done)
    assert written == [30, 50, 80, 100]   # the first step at or past each multiple of 25
    with pytest.raises(ValueError, match="every_steps = 0"):
        ParticleWriter(tmp_path, every_steps=0)
    with pytest.raises(ValueError, match="every_s = -1"):
        ParticleWriter(tmp_path, every_s=-1.0)


def test_failed_frame_leaves_no_partial_file(tmp_path, monkeypatch):
    eng = _scene()
    w = ParticleWriter(tmp_path, every_steps=10)
    w.run(eng, 10)                       # frames at steps 0 and 10
    before = (tmp_path / "particles.pvd").read_text()
    real_save = pv.PolyData.save

    def broken_save(self, filename, *a, **k):
        with open(filename, "wb") as fh:
            fh.write(b"<VTKFile partial")   # half a file, then the disk fills up
        raise OSError("disk full")

    monkeypatch.setattr(pv.PolyData, "save", broken_save)
    eng.run(10)
    with pytest.raises(OSError, match="disk full"):
        w.write(eng)
    monkeypatch.setattr(pv.PolyData, "save", real_save)
    frames = tmp_path / "particles_frames"
    assert sorted(f.name for f in frames.iterdir()) == ["particles_000000.vtp", "particles_000001.vtp"]
    assert not [f for f in tmp_path.rglob(".*")]                 # no temporary file left
    assert (tmp_path / "particles.pvd").read_text() == before     # the series is unchanged
    w.write(eng)                                                  # and goes on afterwards
    assert len(read_pvd(tmp_path / "particles.pvd")) == 3


def test_failed_state_write_keeps_the_old_file(tmp_path, monkeypatch):
    eng = _scene()
    path = save_state(tmp_path / "s.h5", eng)
    eng.run(50)
    calls = {"n": 0}
    real_put = state._put

    def put_then_fail(g, name, data, unit):
        calls["n"] += 1
        if calls["n"] == 10:
            raise OSError("killed")
        real_put(g, name, data, unit)

    monkeypatch.setattr(state, "_put", put_then_fail)
    with pytest.raises(OSError, match="killed"):
        save_state(path, eng)
    assert read_header(path)["steps_done"] == 0
    assert sorted(f.name for f in tmp_path.iterdir()) == ["s.h5"]


# ---- HDF5 state and restart -------------------------------------------------------------------
def _assert_same_engine(a: Engine, b: Engine) -> None:
    for name in ARRAYS:
        x, y = getattr(a.particles, name), getattr(b.particles, name)
        assert x.dtype == y.dtype and np.array_equal(x, y), name   # bit for bit, slot for slot
    for name in ("start", "partner", "hist", "touch"):
        assert np.array_equal(getattr(a.nlist, name), getattr(b.nlist, name)), name
    for name in ("wall_hist", "wall_touch", "wall_geom", "worst"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert (a.steps_done, a.time_s, a.dt_s, a.next_pid, a.rebuilds) == \
        (b.steps_done, b.time_s, b.dt_s, b.next_pid, b.rebuilds)


@jit_only
def test_restart_is_bit_identical(tmp_path):
    n_steps, m_steps = 1200, 1300
    ref = _scene()
    ref.run(n_steps + m_steps)
    eng = _scene()
    eng.run(n_steps)
    rng = np.random.default_rng(42)
    rng.random(3)
    save_state(tmp_path / "s.h5", eng, rng=rng)
    back = restore_engine(tmp_path / "s.h5", _registry(), _walls())
    _assert_same_engine(eng, back)
    assert eng.contacts() > 0 and back.rebuilds > 1 and back.wall_touch.any()
    assert load_rng(tmp_path / "s.h5").random() == rng.random()
    back.run(m_steps)
    _assert_same_engine(ref, back)
    assert back.nlist.hist.any()


@jit_only
def test_restart_after_insertion_removal_and_a_moved_wall(tmp_path):
    def prepare():
        eng = _scene()
        eng.run(300)
        eng.remove(eng.particles.position_m[:, 2] > 0.08)
        eng.add_particles(Particles.create([[0, 0, 0.11], [0.012, 0, 0.11]], 0.0045, 2500.0))
        eng.set_wall(1, Cylinder(0.06, material="steel", omega_rad_s=2.0))
        eng.run(300)
        return eng

    ref = prepare()
    ref.run(400)
    eng = prepare()
    save_state(tmp_path / "s.h5", eng)
    back = restore_engine(tmp_path / "s.h5", _registry(), _walls())   # geometry (Ω) from the file
    assert back.wall_geom[1, 12] == 2.0 and back.next_pid == eng.next_pid
    back.run(400)
    _assert_same_engine(ref, back)


def test_state_file_layout_and_units(tmp_path):
    eng = _scene()
    eng.run(100)
    save_state(tmp_path / "s.h5", eng)
    with h5py.File(tmp_path / "s.h5") as f:
        assert f.attrs["format"] == "bfsim-dem-state" and f.attrs["format_version"] == 1
        assert f["particles/position_m"].attrs["units"] == "m"
        assert f["particles/velocity_m_s"].attrs["units"] == "m/s"
        assert f["neighbours/hist"].attrs["units"] == "m"
        assert all("units" in f[g][k].attrs for g in ("particles", "neighbours", "walls") for k in f[g])
        own, par = f["neighbours/owner_pid"][()], f["neighbours/partner_pid"][()]
        assert np.all(own < par)   # owner = lower pid
    h = read_header(tmp_path / "s.h5")
    assert h["steps_done"] == 100 and h["dt_s"] == eng.dt_s and load_rng(tmp_path / "s.h5") is None


def test_restore_refuses_what_does_not_fit(tmp_path):
    eng = _scene()
    save_state(tmp_path / "s.h5", eng)
    other = ContactRegistry([BEAD, ORE, STEEL], default=PairModel(restitution=0.3))
    with pytest.raises(StateFormatError, match="differ from the saved ones"):
        restore_engine(tmp_path / "s.h5", other, _walls())
    with pytest.raises(StateFormatError, match="2 walls, 1 given"):
        restore_engine(tmp_path / "s.h5", _registry(), _walls()[:1])
    with pytest.raises(StateFormatError, match="wall 1"):
        restore_engine(tmp_path / "s.h5", _registry(), [_walls()[0], Cylinder(0.06, material="bead")])
    with h5py.File(tmp_path / "x.h5", "w") as f:
        f.attrs["format"] = "something else"
    with pytest.raises(StateFormatError, match="not a DEM state"):
        restore_engine(tmp_path / "x.h5", _registry(), _walls())


def test_empty_engine_restores_with_a_template(tmp_path):
    tmpl = Particles.create([[0, 0, 0]], 0.004, 2500.0)
    eng = Engine(Particles.empty(), _registry(), _walls(), template=tmpl)
    eng.run(10)
    save_state(tmp_path / "s.h5", eng)
    with pytest.raises(StateFormatError, match="template"):
        restore_engine(tmp_path / "s.h5", _registry(), _walls())
    back = restore_engine(tmp_path / "s.h5", _registry(), _walls(), template=tmpl)
    assert back.dt_s == eng.dt_s and back.steps_done == 10 and len(back.particles) == 0
    back.add_particles(Particles.create([[0, 0, 0.05]], 0.004, 2500.0))
    back.run(5)
    assert np.isfinite(back.particles.position_m).all()


@jit_only
def test_restarted_writer_continues_the_series(tmp_path):
    eng = _scene()
    w = ParticleWriter(tmp_path, every_steps=50)
    w.run(eng, 100)                     # frames 0, 50, 100
    save_state(tmp_path / "s.h5", eng)
    w.run(eng, 60)                      # frame 150: lost with the crash below
    back = restore_engine(tmp_path / "s.h5", _registry(), _walls())
    w2 = ParticleWriter(tmp_path, every_steps=50, resume=True)
    w2.run(back, 100)                   # frames 100 (rewritten), 150, 200
    times = [t for t, _ in read_pvd(tmp_path / "particles.pvd")]
    assert times == [k * 50 * eng.dt_s for k in range(5)]


@jit_only
def test_restore_into_the_prange_kernels(tmp_path):
    """parallel=True on restore: the reverse index is rebuilt; same bits as the serial run."""
    ref = _scene()
    ref.run(1000)
    eng = _scene()
    eng.run(400)
    save_state(tmp_path / "s.h5", eng)
    back = restore_engine(tmp_path / "s.h5", _registry(), _walls(), parallel=True)
    assert back.parallel and len(back.nlist.rentry) == len(back.nlist.partner)
    back.run(600)
    for name in ("position_m", "velocity_m_s", "omega_rad_s", "force_n", "torque_n_m"):
        assert np.array_equal(ref.particles.by_pid(name), back.particles.by_pid(name)), name


def test_a_state_saved_before_the_twisting_part_restores_while_twisting_is_off(tmp_path):
    """States written before the registry had its fifth part (codes[..., :4], params[..., :9])
    restore into a registry whose twisting is off, and are refused by one that twists."""
    eng = _scene()
    eng.run(50)
    save_state(tmp_path / "s.h5", eng)
    with h5py.File(tmp_path / "s.h5", "r+") as f:
        for key, n in (("codes", 4), ("params", 9)):
            old = f["registry"][key][()][..., :n]
            del f["registry"][key]
            f["registry"][key] = old
    back = restore_engine(tmp_path / "s.h5", _registry(), _walls())
    assert back.steps_done == 50
    model = PairModel(rolling="sds", twisting="constant_torque", restitution=0.5, friction=0.5,
                      rolling_friction=0.1, k_roll_n_m=1000.0, gamma_roll_n_s_m=0.5, twisting_friction=0.3)
    twisting = ContactRegistry([BEAD, ORE, STEEL], default=model)
    with pytest.raises(StateFormatError, match="differ from the saved ones"):
        restore_engine(tmp_path / "s.h5", twisting, _walls())
