"""The DEM in the whole cycle: parcel mass, the fast path's outputs, resume, wall-time stop, refusals."""

import json

import numpy as np
import pytest

from cases import CaseError, loads_case
from coupling.model import build_model

from .conftest import ROOT, edit_case
from .helpers import bfsim, figures

QUICK = (ROOT / "cases" / "demo-dem-quick.toml").read_text()
# one cycle on a deeper throat with a thin freeze depth: the support's lower part is deep
# enough to leave the engine for the bank (charging.dem_bed), so the tests below cover the bank
ONE_CYCLE = edit_case(edit_case(edit_case(QUICK, "cycles = 2", "cycles = 1"), "throat_height_m = 1.6",
                                "throat_height_m = 2.4"),
                      "[dem]\n", "[dem]\nfreeze_depth_m = 0.12\ninitial_bed_depth_m = 1.2\n"
                      "checkpoint_every_min = 0.02\n")   # in-dump checkpoints every 1.2 s of wall time


@pytest.fixture(scope="module")
def one_cycle(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("dem")
    case = tmp / "quick.toml"
    case.write_text(ONE_CYCLE)
    out = tmp / "out"
    res = bfsim(["run", str(case), "--out", str(out), "--quiet"])
    assert res.returncode == 0, res.stderr
    return case, out, json.loads((out / "summary.json").read_text())


def every_chunk(case, tmp_path):
    """The one-cycle case with an in-dump checkpoint after every chunk (the figures do not
    depend on the checkpoints' spacing), for the tests that stop a run at its N-th one."""
    out = tmp_path / "every_chunk.toml"
    out.write_text(edit_case(case.read_text(), "checkpoint_every_min = 0.02", "checkpoint_every_min = 1e-6"))
    return out


def test_parcel_mass_is_conserved_and_layers_are_made(one_cycle):
    _, _, s = one_cycle
    c = s["conservation"]
    assert c["parcel_mass_rel_error"] <= 1e-9
    assert c["parcel_mass_in_bed_kg"] + c["parcel_mass_removed_kg"] == pytest.approx(c["parcel_mass_supplied_kg"],
                                                                                       rel=1e-12)
    # every dump after the first put exactly its mass into parcels (no sector: the whole mass);
    # the first one's supply also holds the support bed
    supplied = [d["dem"]["parcel_mass_supplied_kg"] for d in s["dumps"]]
    for k in range(1, len(supplied)):
        assert supplied[k] - supplied[k - 1] == pytest.approx(s["dumps"][k]["mass_kg"], rel=1e-12)
    assert all(d["dem"]["parcels_banked"] > 0 for d in s["dumps"]), "the bank must be exercised"
    for d in s["dumps"]:
        assert d["layer_volume_m3"] > 0.0, "a dump must raise the surface somewhere"
        assert d["dem"]["parcels_inserted"] > 0
    assert s["charging_model"] == "dem"


def test_lo_lc_and_o_c_are_given_where_the_coke_is_half_a_parcel_thick(one_cycle):
    """dem.lo_lc_min_coke_parcels (default 0.5) coke parcel diameters: 0.5 x 4 x 37.5 mm on this case."""
    _, _, s = one_cycle
    floor = 0.075
    assert s["lo_lc_min_coke_m"] == pytest.approx(floor)
    (c,) = s["cycles"]
    assert any(x >= floor for x in c["coke_thickness_m"]) and any(1e-3 <= x < floor for x in c["coke_thickness_m"])
    for coke, ore, lo in zip(c["coke_thickness_m"], c["ore_thickness_m"], c["lo_lc"]):
        assert lo == (None if coke < floor else pytest.approx(ore / coke, rel=1e-12))
    assert [x is None for x in c["o_c"]] == [x is None for x in c["lo_lc"]]
    # each Lo/Lc has its standard error from the polar cells (records.lo_lc_se), and no other station
    assert [x is None for x in c["lo_lc_se"]] == [x is None for x in c["lo_lc"]]
    se = [x for x in c["lo_lc_se"] if x is not None]
    assert se and all(np.isfinite(se)) and min(se) >= 0.0 and max(se) > 0.0


def test_dem_writes_the_fast_path_fields(one_cycle, tmp_path):
    _, out, s = one_cycle
    prof = tmp_path / "profile.toml"
    prof.write_text(edit_case(ONE_CYCLE, 'charging = "dem"', 'charging = "profile"'))
    res = bfsim(["run", str(prof), "--out", str(tmp_path / "p"), "--quiet"])
    assert res.returncode == 0, res.stderr
    p = json.loads((tmp_path / "p" / "summary.json").read_text())
    assert set(p["cycles"][0]) <= set(s["cycles"][0])
    assert set(s["cycles"][0]) - set(p["cycles"][0]) == {"lo_lc_se"}    # only the DEM has polar cells
    assert set(p["dumps"][0]) <= set(s["dumps"][0])
    assert set(p) == set(s)
    # the full furnace measures its stock line everywhere, as the profile path does
    assert all(d["surface"]["filled_below_m"] == 0.0 for d in s["dumps"] + p["dumps"])
    assert not any("pole fill" in w for d in s["dumps"] + p["dumps"] for w in d["warnings"])   # no sector caveat
    for f in ("cells.pvd", "stocklines.pvd", "particles.pvd", "run.h5"):
        assert (out / f).exists(), f
    import h5py
    for run, summ in ((out, s), (tmp_path / "p", p)):
        with h5py.File(run / "run.h5") as f:
            ds = [f["dumps"][k]["surface_filled_below_m"] for k in sorted(f["dumps"])]
            assert [d[()] for d in ds] == [d["surface"]["filled_below_m"] for d in summ["dumps"]]
            assert all(d.attrs["units"] == "m" for d in ds)
    import pyvista as pv
    mesh = pv.read(sorted((out / "vtk").glob("particles_*.vtp"))[-1])
    assert mesh.n_points == s["conservation"]["parcels"]
    assert {"radius_m", "velocity_m_s", "material", "dump_id"} <= set(mesh.point_data)
    cells = pv.read(sorted((out / "vtk").glob("cells_*.vtu"))[-1])
    eps = np.asarray(cells.cell_data["porosity"])
    assert np.all((eps > 0.0) & (eps <= 1.0))


def test_killed_dem_run_resumes_to_the_same_figures(one_cycle, tmp_path):
    case, ref, s = one_cycle
    out = tmp_path / "out"
    killed = bfsim(["run", str(case), "--out", str(out), "--quiet"], {"BFSIM_KILL_AT": "after_checkpoint:1"})
    assert killed.returncode == -9, killed.stderr
    resumed = bfsim(["run", str(case), "--out", str(out), "--quiet", "--resume"])
    assert resumed.returncode == 0, resumed.stderr
    assert figures(json.loads((out / "summary.json").read_text())) == figures(s)


def test_a_run_killed_inside_a_dump_resumes_from_its_in_dump_checkpoint(one_cycle, tmp_path):
    """Killed at the second in-dump checkpoint of dump 2: --resume continues inside dump 2
    (not from its start) and ends with the uninterrupted run's figures, bit for bit.  The run
    checkpoints after every chunk, so the kill comes however fast the machine (at 1.2 s of wall
    time apart, a fast machine could finish dump 2 before its second checkpoint)."""
    case0, ref, s = one_cycle
    case = every_chunk(case0, tmp_path)
    out = tmp_path / "out"
    killed = bfsim(["run", str(case), "--out", str(out), "--quiet"], {"BFSIM_KILL_AT": "after_mid_checkpoint_2:2"})
    assert killed.returncode == -9, killed.stderr
    assert (out / "checkpoints" / "dem_mid_charger.h5").exists()
    resumed = bfsim(["run", str(case), "--out", str(out), "--quiet", "--resume"])
    assert resumed.returncode == 0, resumed.stderr
    assert "inside dump 2" in resumed.stderr
    assert figures(json.loads((out / "summary.json").read_text())) == figures(s)
    assert not (out / "checkpoints" / "dem_mid_charger.h5").exists()   # stale once the dump is saved


def test_max_wall_min_stops_at_a_checkpoint_and_resumes(one_cycle, tmp_path):
    """The limit is reached inside dump 1: it writes its in-dump checkpoint and stops (exit 4),
    the summary says where, the parcel mass still balances; --resume ends as the whole run, also
    when it resumes on two threads (the prange kernels, charging/dem/threads.py: the same bits)."""
    from charging.dem import threads as dem_threads
    case, ref, s = one_cycle
    out = tmp_path / "out"
    stop = bfsim(["run", str(case), "--out", str(out), "--quiet", "--max-wall-min", "1e-6"])
    assert stop.returncode == 4, stop.stderr
    assert "--resume" in stop.stderr and "inside dump 1 of 2" in stop.stderr
    part = json.loads((out / "summary.json").read_text())
    assert part["complete"] is False and len(part["dumps"]) == 0 and part["interrupted_dump"] == 1
    assert part["conservation"]["parcel_mass_rel_error"] <= 1e-9 and part["threads"] == 1
    n = min(2, dem_threads.available())
    resumed = bfsim(["run", str(case), "--out", str(out), "--quiet", "--resume", "--threads", str(n)])
    assert resumed.returncode == 0, resumed.stderr
    done = json.loads((out / "summary.json").read_text())
    assert figures(done) == figures(s) and done["threads"] == n


def test_sigterm_inside_a_dump_stops_at_its_next_chunk_and_resumes(one_cycle, tmp_path):
    """A SIGTERM just after dump 1's first in-dump checkpoint: the dump writes another at its next
    chunk and stops (exit 4), naming the signal; --resume ends as the whole run.  (Checkpoints
    after every chunk: the first comes however fast the machine.)"""
    case0, ref, s = one_cycle
    case = every_chunk(case0, tmp_path)
    out = tmp_path / "out"
    stop = bfsim(["run", str(case), "--out", str(out), "--quiet"], {"BFSIM_KILL_AT": "after_mid_checkpoint_1:1:TERM"})
    assert stop.returncode == 4, stop.stderr
    assert "stopped on SIGTERM inside dump 1 of 2" in stop.stderr and "Traceback" not in stop.stderr
    part = json.loads((out / "summary.json").read_text())
    assert part["complete"] is False and part["interrupted_dump"] == 1
    resumed = bfsim(["run", str(case), "--out", str(out), "--quiet", "--resume"])
    assert resumed.returncode == 0, resumed.stderr
    assert figures(json.loads((out / "summary.json").read_text())) == figures(s)


def test_descending_parcels_follow_the_layers():
    """A parcel on the surface moves with the burden's surface node at its relative radius."""
    case = loads_case(ONE_CYCLE)
    model = build_model(case)
    from coupling.simulation import Simulation
    sim = Simulation(model)
    burden = sim.state.burden
    ch = model.charger
    ch._start(burden)
    assert len(ch.bank) > 0            # the bank descends too
    th = model.throat
    p0 = ch.all_particles()
    order = np.argsort(p0.pid)
    x0, m0, r0, pid0 = p0.position_m[order], p0.mass_kg[order], p0.radius_m[order], p0.pid[order]
    xi0 = np.hypot(x0[:, 0], x0[:, 1]) / th.wall_radius(x0[:, 2])
    t = 3600.0
    # the exact field (descent.kinematic): ζ drops by u(ξR)·t, ξ is kept
    expect_zeta = th.zeta(x0[:, 2]) - model.law.speed(xi0 * th.radius_m) * t
    leaves = th.z_of_zeta(np.maximum(expect_zeta, th.zeta(th.domain_bottom_m))) - r0 <= th.domain_bottom_m
    assert 0 < leaves.sum() < len(leaves)         # an hour takes the lower part of this bed out
    removed = ch.descend(model.law, t)
    assert removed == pytest.approx(m0[leaves].sum(), rel=1e-12)
    assert ch.mass_removed_kg == removed
    p1 = ch.all_particles()
    assert np.array_equal(np.sort(p1.pid), pid0[~leaves])
    x1 = p1.by_pid("position_m")
    np.testing.assert_allclose(th.zeta(x1[:, 2]), expect_zeta[~leaves], atol=1e-9)
    xi1 = np.hypot(x1[:, 0], x1[:, 1]) / th.wall_radius(x1[:, 2])
    np.testing.assert_allclose(xi1, xi0[~leaves], atol=1e-12)
    assert ch.conservation()["parcel_mass_rel_error"] <= 1e-12
    # and the burden's own surface nodes move by the same law (descent.descend)
    from descent import descend
    s0 = burden.surface().copy()
    descend(burden, model.law, t)
    np.testing.assert_allclose(th.zeta(burden.surface()),
                               th.zeta(s0) - model.law.speed(burden.xi * th.radius_m) * t, atol=1e-9)


def test_banked_parcels_are_out_of_reach_of_moving_ones():
    """After a dump, a gap wider than the largest parcel separates every banked parcel from
    every moving one (so frozen parcels lie between: a moving one cannot reach the bank),
    and the engine and the bank hold disjoint pids."""
    from coupling.simulation import Simulation
    model = build_model(loads_case(ONE_CYCLE))
    sim = Simulation(model)
    sim.step()
    ch = model.charger
    p, b = ch.engine.particles, ch.bank
    assert len(b) > 0 and not np.isin(b.pid, p.pid).any() and np.all(b.frozen == 1)
    moving = p.subset(p.frozen == 0)
    assert len(moving) > 0
    d_big = max(c.diameter_m for cl in ch.classes.values() for c in cl)
    gap = np.linalg.norm(b.position_m[:, None, :] - moving.position_m[None, :, :], axis=2)
    gap -= b.radius_m[:, None] + moving.radius_m[None, :]
    assert gap.min() > d_big


def test_a_dem_case_too_large_is_refused_before_work():
    text = edit_case(QUICK, "[dem]\n", "[dem]\nmax_particles = 100\n")
    with pytest.raises(CaseError, match="dem.max_particles") as e:
        build_model(loads_case(text, "big.toml"))
    assert "coarse_grain" in str(e.value)


@pytest.mark.parametrize("spacing, max_ribs, words", [
    (0.1, None, "must be at least the largest parcel's diameter (0.18 m)"),
    (0.2, 2, "puts 3 ribs on the chute, more than 2"),
])
def test_a_walls_chute_with_ribs_too_close_is_refused_at_build(spacing, max_ribs, words, monkeypatch):
    """Ribs closer than a parcel make rock boxes that hold none, and each rib is a wall; the
    count's limit (200) is lowered here to 2, as the quick case's 0.8 m chute cannot carry
    200 ribs a parcel apart."""
    import charging.dem_charger as dc
    if max_ribs is not None:
        monkeypatch.setattr(dc, "MAX_RIBS", max_ribs)
    text = edit_case(QUICK, "[dem]\n", f'[dem]\nchute = "walls"\nchute_side_height_m = 0.2\nrib_height_m = 0.08\n'
                     f"rib_spacing_m = {spacing}\nspout_radius_m = 0.2\n")
    text = edit_case(text, 'liner = "straight"', 'liner = "rockbox"')
    with pytest.raises(CaseError, match="dem.rib_spacing_m") as e:
        build_model(loads_case(text, "ribs.toml"))
    assert words in str(e.value)


def test_unsupported_dem_options_are_refused_clearly(tmp_path):
    case = tmp_path / "c.toml"
    case.write_text(edit_case(QUICK, "[dem]\n", "[dem]\nchute = \"nozzle\"\n"))
    res = bfsim(["run", str(case), "--out", str(tmp_path / "o"), "--quiet"])
    assert res.returncode == 2 and "dem.chute" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "o").exists()


def test_dem_chute_walls_with_rock_boxes(tmp_path):
    """dem.chute = "walls": the stream slides down the rock-box U-chute; the boxes keep
    burden (held parcels are counted in the mass but not in the bed's surface)."""
    text = edit_case(ONE_CYCLE, "[dem]\n", '[dem]\nchute = "walls"\nchute_side_height_m = 0.2\nrib_height_m = 0.08\n'
                     'rib_spacing_m = 0.25\nspout_radius_m = 0.2\n')
    text = edit_case(text, 'liner = "straight"', 'liner = "rockbox"')
    text = edit_case(text, "mass_t = 0.8", "mass_t = 0.4")
    case = tmp_path / "walls.toml"
    case.write_text(text)
    res = bfsim(["run", str(case), "--out", str(tmp_path / "o"), "--quiet"])
    assert res.returncode == 0, res.stderr
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["conservation"]["parcel_mass_rel_error"] <= 1e-9
    assert all(d["layer_volume_m3"] > 0.0 for d in s["dumps"])
    import pyvista as pv
    mesh = pv.read(sorted((tmp_path / "o" / "vtk").glob("particles_*.vtp"))[-1])
    top = loads_case(text).furnace.throat_top_m
    held = np.asarray(mesh.points)[:, 2] - np.asarray(mesh.point_data["radius_m"]) >= top
    assert held.sum() > 0, "the rock boxes hold burden"


def _started_charger():
    from coupling.simulation import Simulation
    model = build_model(loads_case(QUICK))
    sim = Simulation(model)
    ch = model.charger
    ch._start(sim.state.burden)
    return model, sim, ch


def test_a_batch_is_not_released_into_the_previous_one():
    """Trajectory mode: a batch whose slots overlap parcels already at the chute tip is held
    (nothing placed, False); once the place is clear it goes in."""
    from types import SimpleNamespace
    model, sim, ch = _started_charger()
    case = model.case
    top = float(ch.engine.particles.position_m[:, 2].max())
    ex = SimpleNamespace(tip_r_m=0.4, tip_z_m=top + 0.5, v_radial_m_s=2.0, v_tangential_m_s=0.6,
                         v_vertical_m_s=-1.0)      # a chute tip above the bed (the exit of charging.trajectory)
    mi = ch.index[case.program.dumps[0].material]
    classes = ch.classes[mi]
    dens = np.array([600.0] * len(classes))
    cls_idx = np.zeros(4, np.int64)
    spacing = 1.1 * max(c.diameter_m for c in classes)
    n0 = len(ch.engine.particles)
    assert ch._release(ex, cls_idx, classes, dens, mi, 1, spacing) is True
    assert len(ch.engine.particles) == n0 + 4
    assert ch._release(ex, cls_idx, classes, dens, mi, 1, spacing) is False     # the same place: held
    assert len(ch.engine.particles) == n0 + 4
    new = ch.engine.particles.pid >= ch.engine.next_pid - 4
    ch.engine.particles.position_m[new, 2] += 10.0 * spacing                    # the batch has moved on
    assert ch._release(ex, cls_idx, classes, dens, mi, 1, spacing) is True


def test_occupied_agrees_with_a_naive_overlap_check():
    _model, _sim, ch = _started_charger()
    p = ch.engine.particles
    rng = np.random.default_rng(5)
    lo, hi = p.position_m.min(axis=0), p.position_m.max(axis=0)
    hi = hi + np.array([0.0, 0.0, 0.3])          # up to 0.3 m above the bed: free places too
    seen = set()
    for _ in range(60):
        pos = lo + (hi - lo) * rng.random((3, 3))
        rad = rng.uniform(0.005, 0.05, 3)
        naive = any(np.linalg.norm(pos[i] - p.position_m[j]) < rad[i] + p.radius_m[j]
                    for i in range(3) for j in range(len(p)))
        assert ch._occupied(pos, rad) == naive
        seen.add(naive)
    assert seen == {True, False}                  # both answers were checked


def test_a_stream_that_cannot_be_released_stops_with_a_clear_error(monkeypatch):
    """A release zone that never clears (here forced) stops the dump after MAX_HOLD_S, no hang."""
    model, sim, ch = _started_charger()
    monkeypatch.setattr(type(ch), "_occupied", lambda self, pos, rad: True)
    monkeypatch.setattr(type(ch), "MAX_HOLD_S", 0.05)
    with pytest.raises(RuntimeError, match="could not be released"):
        sim.step()


@pytest.mark.parametrize("edits", [{"dem.youngs_modulus_pa": 1e4},                      # the Hertz contact time binds
                                   {"dem.contact": "linear", "dem.normal_stiffness_n_m": 2e4}])   # the spring binds
def test_the_time_step_allows_for_the_lightest_parcel_of_every_dump(edits):
    """Where the step is set by a contact time (soft Hertz, linear spring), it is the limit
    itself; a dump's exact-mass parcels are lighter than their class, so the step must be
    taken for them: every dump's parcels pass the engine's own check (check_timestep)."""
    from charging.dem.timestep import advise, check_timestep
    from charging.dem_setup import dump_counts
    from coupling.sweep import apply
    from coupling.tomlwrite import dumps
    import tomllib
    raw = tomllib.loads(QUICK)
    for k, v in edits.items():
        apply(raw, k, "set", v)
    model = build_model(loads_case(dumps(raw)))
    from coupling.simulation import Simulation
    sim = Simulation(model)
    ch = model.charger
    ch._start(sim.state.burden)
    eng = ch.engine
    share = model.case.dem.sector_deg / 360.0
    lightest = {}
    for dp in model.case.program.dumps:
        mi = ch.index[dp.material]
        classes = ch.classes[mi]
        _n, dens = dump_counts(classes, dp.mass_t * 1e3 * share)
        r = np.array([0.5 * c.diameter_m for c in classes])
        m = np.array([rho * np.pi / 6.0 * c.diameter_m**3 for rho, c in zip(dens, classes)])
        mats = np.array([c.dem_material for c in classes], np.int32)
        adv = advise(eng.registry, mats, r, m, eng.wall_material, eng.max_impact_speed_m_s)
        check_timestep(eng.dt_s, adv)               # raises UnsafeTimestepError if the step is too long
        lightest[mi] = np.minimum(lightest.get(mi, m), m)
    # and the step is not needlessly short: it is the limit for the lightest parcels (to 1e-9)
    r = np.concatenate([[0.5 * c.diameter_m for c in ch.classes[mi]] for mi in lightest])
    m = np.concatenate([lightest[mi] for mi in lightest])
    mats = np.concatenate([[c.dem_material for c in ch.classes[mi]] for mi in lightest]).astype(np.int32)
    adv = advise(eng.registry, mats, r, m, eng.wall_material, eng.max_impact_speed_m_s)
    assert eng.dt_s == pytest.approx(adv.recommended_s * model.case.dem.time_step_fraction, rel=1e-9)


def test_the_gas_solved_again_on_the_final_state_is_the_runs(one_cycle):
    """docs/regas.py rebuilds the model from the last checkpoint, restores the parcels and
    solves the gas again: the figures are the run's own, to the last digit (the procedure
    docs/tradeoff.md uses to correct the mio rungs' gas figures)."""
    import importlib.util
    _, out, s = one_cycle
    spec = importlib.util.spec_from_file_location("regas", ROOT / "docs" / "regas.py")
    regas = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(regas)
    r = regas.regas(out)
    assert r["summary"]["pressure_drop_pa"] is not None and r["summary"]["pressure_drop_pa"] > 0.0
    assert r["now"] == r["summary"]


def test_strays_counts_the_parcels_of_the_last_checkpoint(one_cycle):
    """docs/strays.py restores the last checkpoint and counts what lies at the domain bottom:
    all the run's parcels are seen (the summary's count), and none fell through the support."""
    import importlib.util
    _, out, s = one_cycle
    spec = importlib.util.spec_from_file_location("strays", ROOT / "docs" / "strays.py")
    strays = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(strays)
    r = strays.strays(out)
    assert r["parcels"] == s["dumps"][-1]["dem"]["parcels"] > 0
    assert r["at_bottom"] == 0 and r["strays"] == []


def test_each_dump_reports_its_largest_overlap(one_cycle):
    """dumps[k].dem.max_overlap_ratio: the dump's largest contact overlap / smaller radius,
    above 0 (parcels touched) and at most the overlap guard (the run did not stop); the
    resume tests above check that an in-dump checkpoint carries it bit for bit."""
    case, _, s = one_cycle
    from cases import loads_case
    guard = loads_case(case.read_text()).dem.overlap_guard
    for d in s["dumps"]:
        assert 0.0 < d["dem"]["max_overlap_ratio"] <= guard


def test_resurface_refuses_a_run_whose_burden_descended(one_cycle):
    """docs/resurface.py takes the surface before a dump as the previous dump's: a run with
    descent between dumps is refused, not answered wrongly (tests/test_mio_cases.py checks
    that it reproduces a batch run)."""
    import importlib.util
    _, out, _s = one_cycle
    spec = importlib.util.spec_from_file_location("resurface", ROOT / "docs" / "resurface.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    with pytest.raises(ValueError, match="descended"):
        mod.resurface(out)


def test_twisting_in_the_cycle_is_off_unless_asked_and_mixes_the_materials():
    """dem.twisting = "constant_torque" puts the twisting couple on the burden pairs and the
    steel, with μ_tw the mean of the two materials' twisting_friction (the material's own
    against steel), never on the frictionless pole; by default no pair twists."""
    from charging.dem.registry import P_MUT, TWIST_CONSTANT, TWIST_NONE
    from charging.dem_setup import build_registry
    plain = build_registry(loads_case(QUICK, "quick.toml"))
    assert (plain.codes[..., 4] == TWIST_NONE).all() and (plain.params[..., P_MUT] == 0.0).all()
    text = edit_case(QUICK, "[dem]\n", '[dem]\ntwisting = "constant_torque"\n')
    text = edit_case(text, "[materials.coke]\n", "[materials.coke]\ntwisting_friction = 0.3\n")
    text = edit_case(text, "[materials.sinter]\n", "[materials.sinter]\ntwisting_friction = 0.1\n")
    reg = build_registry(loads_case(text, "quick.toml"))
    coke, sinter, steel, pole = (reg.index(n) for n in ("coke", "sinter", "steel", "pole"))
    assert reg.codes[coke, sinter, 4] == reg.codes[coke, steel, 4] == TWIST_CONSTANT
    assert reg.params[coke, sinter, P_MUT] == pytest.approx(0.2)
    assert reg.params[coke, coke, P_MUT] == pytest.approx(0.3)
    assert reg.params[sinter, steel, P_MUT] == pytest.approx(0.1)
    assert reg.codes[coke, pole, 4] == TWIST_NONE and reg.params[coke, pole, P_MUT] == 0.0


def test_the_full_furnace_demo_is_demo_dem_with_only_the_sector_changed():
    """cases/demo-dem-360.toml (docs/validation.md, "Is the centre the sector's pole?") differs from
    cases/demo-dem.toml in its name, description and dem.sector_deg only (both guard at 0.75 R); it
    has no pole to fill."""
    import tomllib
    from cases import load_case
    half = tomllib.loads((ROOT / "cases" / "demo-dem.toml").read_text())
    full = tomllib.loads((ROOT / "cases" / "demo-dem-360.toml").read_text())
    assert (half["dem"].pop("sector_deg"), full["dem"].pop("sector_deg")) == (180, 360)
    for raw in (half, full):
        raw["case"].pop("name"), raw["case"].pop("description")
    assert half == full
    case = load_case(str(ROOT / "cases" / "demo-dem-360.toml"))
    assert build_model(case).charger.surface_filled_below_m == 0.0


def test_a_run_stopped_by_the_overlap_guard_resumes_with_a_raised_guard(one_cycle, tmp_path):
    """The guard only stops a run: stopped at 0.15 R inside dump 2 (dump 1's largest overlap is 0.13 R,
    dump 2's 0.18 R), the run continues with --resume from a case whose guard is raised back to 0.5
    (and whose description differs) and ends with the figures of the run made at 0.5 throughout.
    A lowered guard is refused before any work, naming the key and both values."""
    case, ref, s = one_cycle
    worst = [d["dem"]["max_overlap_ratio"] for d in s["dumps"]]
    assert worst[0] < 0.15 < worst[1]
    text = case.read_text()
    low, lower, raised = (tmp_path / f"{n}.toml" for n in ("low", "lower", "raised"))
    low.write_text(edit_case(text, "overlap_guard = 0.5 ", "overlap_guard = 0.15 "))
    lower.write_text(edit_case(text, "overlap_guard = 0.5 ", "overlap_guard = 0.12 "))
    raised.write_text(edit_case(text, 'description = "', 'description = "resumed: '))
    out = tmp_path / "out"
    stop = bfsim(["run", str(low), "--out", str(out), "--quiet"])
    assert stop.returncode == 3, stop.stderr
    assert "exceeds the guard 0.15" in stop.stderr and "raise dem.overlap_guard (now 0.15" in stop.stderr
    assert "Traceback" not in stop.stderr
    refused = bfsim(["run", str(lower), "--out", str(out), "--quiet", "--resume"])
    assert refused.returncode == 2 and "dem.overlap_guard = 0.15" in refused.stderr and "0.12" in refused.stderr
    assert "Traceback" not in refused.stderr
    resumed = bfsim(["run", str(raised), "--out", str(out), "--quiet", "--resume"])
    assert resumed.returncode == 0, resumed.stderr
    assert figures(json.loads((out / "summary.json").read_text())) == figures(s)


def test_bed_porosity_materials_gives_the_gas_the_cases_porosity_in_the_parcels_cells(one_cycle):
    """dem.bed_porosity = "materials" on the final state of the one-cycle run: the burden cells
    filled from parcels read porosities between the materials' own (coke 0.476, sinter 0.439), where
    the parcels' own packing reads outside that range; the layer cells do not change; the
    pressure drop changes, to what docs/dem_packing.py makes of the run's stored cells."""
    from dataclasses import replace
    from coupling.restore import restored_run
    from coupling.simulation import Simulation
    _, out, _ = one_cycle
    model, state = restored_run(out)
    assert model.case.dem.bed_porosity == "parcels"
    sim = Simulation(model, state=state)
    fig0, cells0, _ = sim.gas()
    eps_k = sorted(m.porosity for m in model.materials if m.kind != "mixed")
    model.case = replace(model.case, dem=replace(model.case.dem, bed_porosity="materials"))
    fig1, cells1, _ = sim.gas()
    assert np.array_equal(cells1["from_particles"], cells0["from_particles"])
    parcels = (cells1["from_particles"] == 1) & (cells1["burden_fraction"] > 0)   # not the free board above
    assert parcels.sum() >= 5
    p1, p0 = cells1["porosity"][parcels], cells0["porosity"][parcels]
    assert np.all(p1 >= eps_k[0] - 1e-12) and np.all(p1 <= eps_k[-1] + 1e-12)
    assert np.mean((p0 < eps_k[0]) | (p0 > eps_k[-1])) > 0.5
    np.testing.assert_array_equal(cells1["porosity"][~parcels], cells0["porosity"][~parcels])
    assert abs(fig1["pressure_drop_pa"] / fig0["pressure_drop_pa"] - 1.0) > 0.01
    # docs/dem_packing.py computes the same from the run's stored cells, by the cells' ore fraction
    import importlib.util
    spec = importlib.util.spec_from_file_location("dem_packing", ROOT / "docs" / "dem_packing.py")
    packing = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(packing)
    last = packing.packing_runs(out)[-1]["solves"]
    assert last["stored"]["pressure_drop_pa"] == pytest.approx(fig0["pressure_drop_pa"], rel=1e-9)
    assert last["case porosity"]["pressure_drop_pa"] == pytest.approx(fig1["pressure_drop_pa"], rel=1e-9)
    assert last["case porosity"]["centre_flow_index"] == pytest.approx(fig1["centre_flow_index"], rel=1e-9)


def test_a_run_from_a_dem_runs_bed_starts_on_its_layers(one_cycle, tmp_path):
    """initial_burden.from_run naming a DEM run: the new run (here on the profile path) starts
    from the layer stack the DEM run left, whose surface is the DEM run's last stock line, not
    from its parcels; its mass balance holds from there."""
    from coupling import from_run, records
    from .helpers import run_text
    case, out, summary = one_cycle
    text = ONE_CYCLE.replace('charging = "dem"', 'charging = "profile"') + \
        f'\n[initial_burden]\nfrom_run = "{out}"\n'
    model = build_model(loads_case(text, str(tmp_path / "p.toml")))
    burden, rec = from_run.source_bed(model)
    assert rec["charging_model"] == "dem" and rec["checkpoint"] == "dump_00002.h5" and rec["cycles"] == 1
    radii = np.asarray(summary["radii_m"])
    assert records.surface_at(burden, burden.surface(), radii).tolist() == summary["dumps"][-1]["surface"]["z_m"]
    run = run_text(tmp_path, "p", text)
    assert run["from_run"] == rec and run["conservation"]["mass_rel_error"] < 1e-12
