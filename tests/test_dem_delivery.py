"""Seed 003's delivery scenes (cases/tata/, charging/dem/delivery.py, cases/delivery_schema.py).

* the 15 shipped scenes load, with the charging tables of seed 003 Tables 3–5;
* the tilt program of a charging table (holds by the mass discharged, finite tilt rate);
* a quick scene (tests/data/delivery-quick.toml, 0.3 t at one tilt, ~2 s) conserves mass
  (inserted = delivered + left, 1e-9) and gives the identical summary when rerun with its seed;
* the drain ends where it should, also when its end lies off the step grid (no hang);
* its mean delivery radius lies near the profile model's trajectory (chute-exit ODE, then the
  free-flight parabola) crossing the plane, within 10 %;
* `bfsim run` writes summary.json (key `delivery`), delivery.h5 (with units) and the PNG,
  atomically; malformed delivery files exit 2 naming the file and key, with no traceback.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from cases import CASES_DIR, CaseError
from cases.lab_schema import load_lab_case, loads_lab_case
from charging.dem.delivery import charge_program, delivery_summary, run_delivery, trajectory_radius_m
from coupling import cli

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "tests" / "data" / "delivery-quick.toml"
QUICK_TEXT = QUICK.read_text(encoding="utf-8")
TATA = sorted((CASES_DIR / "tata").glob("tata-*.toml"))


# ---- the shipped scenes and the tilt program -------------------------------------------------
def test_tata_cases_load():
    names = {p.stem for p in TATA}
    want = {f"tata-{d}-{c}" for d in ("d1", "d5", "d2", "d4") for c in ("straight", "hybrid", "rockbox")}
    want |= {f"tata-ledge-{k}" for k in (1, 2, 3)}
    assert names == want
    for p in TATA:
        c = load_lab_case(p)
        assert c.scene.kind == "delivery" and c.scene.name == p.stem
        assert c.chute.liner == ("hybrid" if "ledge" in p.stem else p.stem.split("-")[-1])
        assert c.chute.rpm == 8.0 and c.chute.tilt_rate_deg_s == 1.5 and c.delivery.throat_radius_m == 4.1
        assert abs(sum(c.charge.weight_percent) - 100.0) < 1e-9
        T = c.charge.mass_t / c.charge.rate_t_s
        assert any(math.isclose(T, t) for t in (80.0, 60.0, 94.0, 100.0))
        prog = charge_program(c.charge.angles_deg, c.charge.weight_percent, T, c.chute.tilt_rate_deg_s)
        assert math.isclose(prog.duration_s(), T, rel_tol=1e-9)      # holds + moves = the charge time


def test_charge_program_follows_the_mass():
    # D1: 28 % at 44.5°, then 9 % each with the moves taken from the angle moved to; 0 % angles passed
    p = charge_program((44.5, 41.9, 38.3, 27.4, 10.0), (28, 9, 9, 0, 54), 80.0, 1.5)
    assert p.tilts_deg == (44.5, 41.9, 38.3, 10.0)
    assert np.allclose(p.hold_s, (22.4, 7.2 - 2.6 / 1.5, 7.2 - 3.6 / 1.5, 43.2 - 28.3 / 1.5))
    assert math.isclose(p.duration_s(), 80.0, rel_tol=1e-12)
    # D5's 10° share (8 s) is shorter than the move to it (9.2 s): hold 0, the rest from the next hold
    p = charge_program((23.8, 10.0, 0.0), (80, 10, 10), 80.0, 1.5)
    assert p.hold_s[1] == 0.0 and math.isclose(p.hold_s[2], 8.0 - 10.0 / 1.5 - (13.8 / 1.5 - 8.0))
    assert math.isclose(p.duration_s(), 80.0, rel_tol=1e-12)
    tilt, rate = p.at(64.0 + 13.8 / 1.5 + 1.0)      # 1 s into the move from 10° to 0°
    assert math.isclose(tilt, 8.5) and rate == -1.5


# ---- the quick scene: conservation, determinism, the trajectory --------------------------------
@pytest.fixture(scope="module")
def quick_runs():
    case = load_lab_case(QUICK)
    runs = [run_delivery(case) for _ in range(2)]
    return case, runs, [delivery_summary(case, r) for r in runs]


def test_quick_delivery_conserves_mass(quick_runs):
    case, runs, sums = quick_runs
    r, s = runs[0], sums[0]
    m = s["mass"]
    assert m["delivered_kg"] > 0.5 * m["inserted_kg"]
    assert abs(m["inserted_kg"] - m["delivered_kg"] - m["left_kg"]) <= 1e-9 * m["inserted_kg"]
    assert m["balance_rel_error"] <= 1e-9
    assert abs(m["inserted_kg"] - m["charge_kg"]) < 4.0                    # within one parcel (< 3.97 kg)
    assert math.isclose(float(np.sum(r["records"]["mass_kg"])), m["delivered_kg"], rel_tol=1e-12)
    assert s["particles"]["inserted"] == s["particles"]["delivered"] + s["particles"]["left"]
    d = s["delivery"]
    assert len(d["ring_radii_m"]) == len(d["ring_cov"]) == case.delivery.rings
    assert math.isclose(sum(d["ring_mass_kg"]) + d["mass_outside_rings_kg"], m["delivered_kg"], rel_tol=1e-12)
    # the evenness over the disc: the ring masses alone give its radial part
    area = np.pi * np.diff(np.asarray(d["ring_edges_m"]) ** 2)
    rel = np.asarray(d["ring_mass_kg"]) / area / (sum(d["ring_mass_kg"]) / area.sum())
    assert math.isclose(d["area_cov_radial"], math.sqrt(float(np.sum(area / area.sum() * (rel - 1) ** 2))), rel_tol=1e-12)
    assert math.isclose(d["area_cov"] ** 2, d["area_cov_radial"] ** 2 + d["area_cov_circumferential"] ** 2, rel_tol=1e-12)


def test_quick_delivery_is_deterministic(quick_runs):
    _case, _runs, sums = quick_runs
    a, b = (dict(s) for s in sums)
    for s in (a, b):
        s.pop("wall_s"), s.pop("cpu_s")
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def test_delivery_radius_matches_the_trajectory(quick_runs):
    """Mean radius of the delivered mass at a fixed tilt against the profile model's centre
    stream line at the plane height.  Two references: the point mass sliding with the
    Table 1 sliding coefficient (μ = 0.8), and the fair one for rolling spheres with a
    constant rolling torque (docs/dem-chute.md): μ_eff = (2/7)·cot α + (5/7)·μ_r, the μ
    for which the ODE's g(cos α − μ sin α) equals (5/7)·g·(cos α − μ_r sin α)."""
    case, runs, sums = quick_runs
    tilt = case.charge.angles_deg[0]
    a = math.radians(tilt)
    mu_eff = 2.0 / 7.0 / math.tan(a) + 5.0 / 7.0 * case.contact.rolling_friction
    r_dem = sums[0]["delivery"]["mean_radius_m"]
    rec = runs[0]["records"]
    r = np.hypot(rec["x_m"], rec["y_m"])
    h, e = np.histogram(r, np.arange(0.0, 4.2, 0.1), weights=rec["mass_kg"])
    r_peak = 0.5 * (e[np.argmax(h)] + e[np.argmax(h) + 1])
    for mu in (mu_eff, case.contact.friction):
        r_traj = trajectory_radius_m(case, tilt, mu)
        assert abs(r_dem / r_traj - 1.0) < 0.10, (mu, r_dem, r_traj)
        assert abs(r_peak / r_traj - 1.0) < 0.10, (mu, r_peak, r_traj)



def test_drain_ends_off_the_step_grid():
    """The drain runs to t_stream + drain_s.  With Δt = 1.3e-4 s and drain_s = 0.25 s that end
    lies 0.08 of a step past the grid, and the loop once hung there (zero-step advances):
    tata-d1-rockbox at coarse-graining 2 spun for half an hour after its charge.  An alarm
    turns a hang into a failure."""
    import signal

    text = QUICK_TEXT.replace("drain_s = 4.0", "drain_s = 0.25")
    text = re.sub(r"(?m)^dt_s = 2\.0e-4", "dt_s = 1.3e-4", text)
    assert "drain_s = 0.25" in text and "dt_s = 1.3e-4" in text
    case = loads_lab_case(text, str(QUICK))

    def hang(*_):
        raise TimeoutError("the delivery drain did not end")

    old = signal.signal(signal.SIGALRM, hang)
    signal.alarm(60)
    try:
        run = run_delivery(case)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert run["simulated_s"] == pytest.approx(run["stream_end_s"] + 0.25, abs=0.5 * run["dt_s"] + 1e-12)
    assert run["delivered_kg"] + run["left_kg"] == pytest.approx(run["inserted_kg"], rel=1e-9)

# ---- the chute's motion per run chunk ---------------------------------------------------------------
def test_the_chute_step_does_not_follow_the_neighbour_skin():
    """The plates jump by up to the wall step at a chunk boundary.  That step used to be 0.1 ×
    the skin, so at run.skin_m = 1 m (its range's top) the plates jumped 0.1 m a chunk, and
    the quick scene stopped at the overlap guard at t = 0.92 s (tata-d1-hybrid at 2.6 s).  The
    step is now 0.04 × the largest radius whatever the skin: the scene runs to its end, the
    straight chute emptied (its drain ends when no parcel is left)."""
    case = loads_lab_case(QUICK_TEXT.replace("[run]", "[run]\nskin_m = 1.0", 1), str(QUICK))
    assert case.run.skin_m == 1.0
    run = run_delivery(case)
    assert run["simulated_s"] < run["stream_end_s"] + case.delivery.drain_s
    assert run["left_kg"] == 0.0 and run["inserted_kg"] > 0.95 * 1e3 * case.charge.mass_t
    assert run["delivered_kg"] == pytest.approx(run["inserted_kg"], rel=1e-9)


def test_the_chute_step_default_and_its_bound():
    """Default 0.04·R_max, the ChuteDriver's 0.1·skin at the engine's default skin (so the
    shipped scenes' chunks are unchanged), capped at 0.5·guard·r_min; a set key is used as it is."""
    from charging.dem.delivery import build, wall_step_m
    case = loads_lab_case(QUICK_TEXT, str(QUICK))
    eng = build(case)[0]
    r = 0.5 * np.asarray(case.material.diameters_m) * case.material.coarse_graining_factor
    assert wall_step_m(case, r) == 0.1 * eng.skin_m                     # the old default, to the bit
    assert wall_step_m(case, r) == pytest.approx(0.04 * 0.09375)
    wide = np.array([0.005, 0.1])                                        # R_max/r_min = 20
    assert wall_step_m(case, wide) == pytest.approx(0.5 * 0.3 * 0.005)   # the bound, below 0.04·R_max
    set_ = loads_lab_case(edit(QUICK_TEXT, "chute", r"^rpm = .*$", "rpm = 8.0\nmax_wall_step_m = 0.007"), str(QUICK))
    assert wall_step_m(set_, r) == 0.007


def test_a_parcel_bouncing_above_the_spout_stays_in_the_throat():
    """The throat wall used to end at the spout's top.  At contact.restitution = 1 a parcel
    bounced over it near the wall in tata-d1-hybrid (t = 19.5 s), landed outside, and read as
    6.5 radii of overlap with the wall: the run stopped at the guard, "too soft".  Here a
    parcel leaves the wall's neighbourhood 0.2 m above the spout's top, outward and up (19 radii
    of overlap with the old wall); it must bounce back and stay inside."""
    from charging.dem.delivery import build
    from charging.dem.particles import Particles
    case = loads_lab_case(QUICK_TEXT, str(QUICK))
    eng = build(case)[0]
    R, r = case.delivery.throat_radius_m, 0.04875
    top = case.chute.pivot_z_m + case.charge.spout_gap_m + case.charge.spout_height_m
    eng.add_particles(Particles.create([[R - 2 * r, 0.0, top + 0.2]], r, 1150.0, velocity_m_s=[[3.0, 0.0, 1.0]]))
    rho_max = 0.0
    for _ in range(10):                    # 1 s: out, up, back off the wall, down past the top
        eng.run(500)
        rho_max = max(rho_max, float(np.hypot(*eng.particles.position_m[0, :2])))
    assert rho_max < R and eng.particles.position_m[0, 2] < top
    assert eng.particles.velocity_m_s[0, 0] < 0.0            # rebounded off the wall


# ---- the command line ---------------------------------------------------------------------------
def test_cli_runs_a_delivery_scene(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["run", str(QUICK), "--out", str(out)]) == 0
    assert "delivery scene, seed 3001" in capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())
    assert s["scene"] == "delivery" and s["seed"] == 3001 and s["wall_s"] > 0
    for k in ("ring_radii_m", "ring_cov", "mean_cov", "centroid_offset_m", "area_cov", "area_cov_radial",
              "area_cov_circumferential"):
        assert k in s["delivery"]
    for k in ("inserted_kg", "delivered_kg", "left_kg"):
        assert k in s["mass"]
    assert s["particles"]["inserted"] > 50
    assert 0.0 < s["max_overlap_ratio"] <= 0.3          # the largest overlap / smaller radius, under the file's guard
    with h5py.File(out / "delivery.h5", "r") as f:
        assert int(f.attrs["seed"]) == 3001
        m = f["map/ring_sector_mass_kg"]
        assert m.shape == (10, 36) and m.attrs["units"] == "kg"
        assert math.isclose(float(np.sum(f["records/mass_kg"][()])), s["mass"]["delivered_kg"], rel_tol=1e-12)
        assert f["map/xy_mass_per_area_kg_m2"].attrs["units"] == "kg/m2"
    assert (out / "delivery_map.png").stat().st_size > 1000 and (out / "case.toml").exists()
    assert not list(tmp_path.glob(".out*"))                         # no temporary folder left


def fine_rock_box(text: str) -> str:
    """5 mm particles, not coarse-grained, in a rock box of 1 cm ribs: 350 ribs."""
    for table, pattern, value in (("chute", r"^rib_spacing_m = .*$", "rib_spacing_m = 0.01"),
                                  ("chute", r"^liner = .*$", 'liner = "rockbox"'),
                                  ("material", r"^diameters_m = .*$", "diameters_m = [0.005]"),
                                  ("material", r"^mass_fractions = .*$", "mass_fractions = [1.0]"),
                                  ("material", r"^coarse_graining_factor = .*$", "coarse_graining_factor = 1.0")):
        text = edit(text, table, pattern, value)
    return text


def edit(text: str, table: str, pattern: str, new: str) -> str:
    """Replace the first match of `pattern` inside [table] (its header line up to the next header)."""
    head = re.search(r"^\[" + re.escape(table) + r"\][ \t]*(#.*)?$", text, re.M)
    assert head, table
    nxt = re.compile(r"^\[", re.M).search(text, head.end())
    end = nxt.start() if nxt else len(text)
    sec, n = re.subn(pattern, new, text[head.end():end], count=1, flags=re.M)
    assert n == 1, (table, pattern)
    return text[:head.end()] + sec + text[end:]


BAD = [
    (lambda t: edit(t, "charge", r"^weight_percent = .*$", "weight_percent = [90]"), "charge.weight_percent",
     "sum to 100"),
    (lambda t: edit(t, "charge", r"^angles_deg = .*$", "angles_deg = [30.0, 38.3]").replace(
        "weight_percent = [100]", "weight_percent = [50, 50]"), "charge.angles_deg", "decrease"),
    (lambda t: edit(t, "charge", r"^angles_deg = .*$", "angles_deg = [95.0]"), "charge.angles_deg", "[0, 89]"),
    (lambda t: edit(t, "charge", r"^spout_gap_m = .*$", "spout_gap_m = 0.3"), "charge.spout_gap_m", "path"),
    (lambda t: edit(t, "charge", r"^spout_radius_m = .*$", "spout_radius_m = 0.6"), "charge.spout_radius_m",
     "trough"),
    (lambda t: edit(t, "delivery", r"^plane_z_m = .*$", "plane_z_m = 2.0"), "delivery.plane_z_m", "below"),
    (lambda t: edit(t, "delivery", r"^rings = .*$", "rings = 0"), "delivery.rings", "[1, 200]"),
    (lambda t: edit(t, "delivery", r"^sectors = .*$", "sectors = 36.5"), "delivery.sectors", "whole"),
    (lambda t: edit(t, "delivery", r"^sectors = .*$", "sectors = 36\nring_outer_m = 5.0"), "delivery.ring_outer_m",
     "throat_radius_m"),
    (lambda t: edit(t, "delivery", r"^rings = .*$", "ringz = 10"), "delivery.ringz", "did you mean"),
    (lambda t: edit(t, "delivery", r"^throat_radius_m = .*$", "throat_radius_m = 2.0"), "delivery.throat_radius_m",
     "reach"),
    (lambda t: edit(t, "chute", r"^liner = .*$", 'liner = "smooth"'), "chute.liner", "one of"),
    (lambda t: edit(edit(t, "chute", r"^rib_height_m = .*$", "rib_height_m = 0.5"), "chute", r"^liner = .*$",
                    'liner = "hybrid"'), "chute.rib_height_m", "side_height_m"),
    (lambda t: edit(t, "material", r"^mass_fractions = .*$", "mass_fractions = [0.5, 0.5]"),
     "material.mass_fractions", "one entry per class"),
    (lambda t: edit(t, "material", r"^mass_fractions = .*$", "mass_fractions = [0.1, 0.2, 0.3]"),
     "material.mass_fractions", "sum to 1"),
    (lambda t: edit(t, "material", r"^coarse_graining_factor = .*$", "coarse_graining_factor = 0.5"),
     "material.coarse_graining_factor", "[1, 50]"),
    (lambda t: edit(t, "run", r"^dt_s = .*$", "dt_s = 1.0e-3"), "run.dt_s", "safe"),
    (lambda t: edit(edit(t, "chute", r"^rib_spacing_m = .*$", "rib_spacing_m = 0.1"), "chute", r"^liner = .*$",
                    'liner = "rockbox"'), "chute.rib_spacing_m", "largest parcel's diameter (0.1875 m)"),
    (fine_rock_box, "chute.rib_spacing_m", "ribs on the chute, more than 200"),
    (lambda t: edit(t, "chute", r"^rpm = .*$", "rpm = 8.0\nmax_wall_step_m = 0.01"), "chute.max_wall_step_m",
     "0.00731 m"),
    (lambda t: t.replace("[delivery]", "[pile]\nparticles = 10\n\n[delivery]"), "pile", "'pile'"),
]


@pytest.mark.parametrize("make,key,rule", BAD, ids=[b[1] + f"-{i}" for i, b in enumerate(BAD)])
def test_malformed_delivery_case_exits_2(tmp_path, capsys, make, key, rule):
    f = tmp_path / "bad_delivery.toml"
    f.write_text(make(QUICK_TEXT))
    out = tmp_path / "out"
    assert cli.main(["run", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(f) in err and key in err and rule in err, err
    assert "Traceback" not in err
    assert not out.exists() and not list(tmp_path.glob(".out*"))


def test_malformed_delivery_case_subprocess(tmp_path):
    f = tmp_path / "bad_delivery.toml"
    f.write_text(edit(QUICK_TEXT, "delivery", r"^sectors = .*$", "sectors = 1"))
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.run([sys.executable, "-m", "coupling.cli", "run", str(f), "--out", str(out)], cwd=ROOT,
                       capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 2, p.stderr
    assert "delivery.sectors = 1" in p.stderr and "Traceback" not in p.stderr
    assert not out.exists()


def test_quick_case_is_a_variant_of_a_shipped_scene():
    """The test scene differs from tata-d1-straight only in its charge, drain and output."""
    quick = load_lab_case(QUICK)
    full = load_lab_case(CASES_DIR / "tata" / "tata-d1-straight.toml")
    for t in ("material", "wall", "contact", "chute", "run"):
        assert getattr(quick, t) == getattr(full, t), t
    assert dataclasses.replace(quick.delivery, drain_s=full.delivery.drain_s) == full.delivery
    with pytest.raises(CaseError, match="charge.mass_t"):
        loads_lab_case(edit(QUICK_TEXT, "charge", r"^mass_t = .*$", "mass_t = 0"), "x.toml")


FINER_SCENES = sorted(f"{d.name}/{f.stem}" for d in (CASES_DIR / "tata" / "cg2", CASES_DIR / "tata" / "cg15",
                                                       CASES_DIR / "tata" / "cg1", CASES_DIR / "tata" / "fine")
                      for f in d.glob("*.toml"))


def test_finer_scene_folders_hold_the_documented_scenes():
    assert FINER_SCENES == sorted([f"cg2/tata-{d}-{c}" for d in ("d1", "d5") for c in ("straight", "hybrid", "rockbox")]
                                  + [f"cg15/tata-d1-{c}" for c in ("hybrid", "rockbox")]
                                  + [f"cg1/tata-{d}-{c}" for d in ("d1", "d5") for c in ("straight", "hybrid", "rockbox")]
                                  + [f"fine/tata-{d}-{c}" for d in ("d2", "d4") for c in ("straight", "hybrid", "rockbox")]
                                  + [f"fine/tata-ledge-{k}" for k in (1, 2, 3)])


@pytest.mark.parametrize("rel", FINER_SCENES)
def test_finer_scenes_change_only_the_parcel_size_and_step(rel):
    """cases/tata/cg2/ and cases/tata/fine/ (docs/cases.md, "At coarse-graining 2", "Finer
    parcels"): the shipped scene with smaller parcels and a step scaled down at least as the
    parcel size (the Hertz contact time and the Rayleigh time both scale as R at a given
    material and impact speed), written to results/tata-<folder>/; nothing else differs."""
    folder, name = rel.split("/")
    full = load_lab_case(CASES_DIR / "tata" / f"{name}.toml")
    fine = load_lab_case(CASES_DIR / "tata" / folder / f"{name}.toml")
    ratio = fine.material.coarse_graining_factor / full.material.coarse_graining_factor
    assert ratio < 1.0 and fine.material.coarse_graining_factor >= 1.0
    assert fine.run.dt_s <= full.run.dt_s * ratio
    assert fine.output.dir == f"results/tata-{folder}/{name}"
    assert dataclasses.replace(fine.material, coarse_graining_factor=full.material.coarse_graining_factor) == full.material
    assert dataclasses.replace(fine.run, dt_s=full.run.dt_s) == full.run
    for part in ("scene", "wall", "contact", "chute", "charge", "delivery"):
        assert getattr(fine, part) == getattr(full, part), part


RPM_SCENES = sorted(f.stem for f in (CASES_DIR / "tata" / "rpm").glob("*.toml"))


def test_rpm_scene_folder_holds_the_documented_scenes():
    assert RPM_SCENES == sorted([f"tata-d2-{c}-{n}rpm" for c in ("straight", "hybrid", "rockbox") for n in (6, 10)]
                                + [f"tata-{s}-{c}-6rpm" for s in ("d1", "d5") for c in ("straight", "hybrid", "rockbox")])


@pytest.mark.parametrize("stem", RPM_SCENES)
def test_rpm_scenes_change_only_the_chute_speed(stem):
    """cases/tata/rpm/ (docs/cases.md, "Does D2 need rings that do not close?" and "Do D1 and
    D5 need rings that do not close?"): the 5x D2 scene of cases/tata/fine/, or the 2x D1 or D5
    scene of cases/tata/cg2/, with the chute at another speed, so that the angles no longer
    get a whole revolution each; its own scene name, description and output folder, nothing else
    differs."""
    name, rpm = stem.rsplit("-", 1)
    base = load_lab_case(CASES_DIR / "tata" / ("fine" if name.startswith("tata-d2-") else "cg2") / f"{name}.toml")
    case = load_lab_case(CASES_DIR / "tata" / "rpm" / f"{stem}.toml")
    assert rpm.endswith("rpm") and case.chute.rpm == float(rpm[:-3]) != base.chute.rpm
    assert case.scene.name == stem and case.output.dir == f"results/tata-rpm/{stem}"
    assert dataclasses.replace(case.chute, rpm=base.chute.rpm) == base.chute
    assert f"{rpm[:-3]} rpm (seed 003: 8)" in case.scene.description
    assert dataclasses.replace(case.scene, name=base.scene.name, description=base.scene.description) == base.scene
    for part in ("material", "wall", "contact", "charge", "delivery", "run"):
        assert getattr(case, part) == getattr(base, part), part


GEOMETRY_SCENES = {  # cases/tata/geom/: stem -> the chute keys it changes from cases/tata/cg2/
    **{f"tata-d1-{c}-rib10cm": {"rib_height_m": 0.1} for c in ("hybrid", "rockbox")},
    **{f"tata-d1-{c}-rib30cm": {"rib_height_m": 0.3} for c in ("hybrid", "rockbox")},
    **{f"tata-d1-{c}-pitch80cm": {"rib_spacing_m": 0.8} for c in ("hybrid", "rockbox")},
    "tata-d1-hybrid-frac50": {"rib_fraction": 0.5},
    "tata-d1-hybrid-frac80": {"rib_fraction": 0.8},
    **{f"tata-d5-{c}-pitch80cm": {"rib_spacing_m": 0.8} for c in ("hybrid", "rockbox")},
}


def test_geometry_scene_folder_holds_the_documented_scenes():
    assert sorted(f.stem for f in (CASES_DIR / "tata" / "geom").glob("*.toml")) == sorted(GEOMETRY_SCENES)


@pytest.mark.parametrize("stem", sorted(GEOMETRY_SCENES))
def test_geometry_scenes_change_only_the_documented_chute_key(stem):
    """cases/tata/geom/ (docs/cases.md, "Is D1's tie the assumed chute's?"): a 2x scene of
    cases/tata/cg2/ (D1, D5) on a ribbed chute with one rib dimension changed; its own scene name,
    description and output folder, nothing else differs."""
    name = stem.rsplit("-", 1)[0]
    base = load_lab_case(CASES_DIR / "tata" / "cg2" / f"{name}.toml")
    case = load_lab_case(CASES_DIR / "tata" / "geom" / f"{stem}.toml")
    changes = GEOMETRY_SCENES[stem]
    assert base.chute.liner in ("hybrid", "rockbox") and case.chute.liner == base.chute.liner
    _assert_study(base, case, "chute", changes, stem, "results/tata-geom")


ROLL_CHANGES = {"rolling": "sds", "rolling_friction": 0.6, "k_roll_n_m": 3.1e4, "gamma_roll_n_s_m": 120.0}
ROLL_SCENES = [f"tata-{s}-{c}-sds" for s in ("d1", "d5") for c in ("straight", "hybrid", "rockbox")]


def test_roll_scene_folder_holds_the_documented_scenes():
    stems = sorted(f.stem for f in (CASES_DIR / "tata" / "roll").glob("*.toml"))
    assert stems == sorted(ROLL_SCENES + ["pile-coke-ct", "pile-coke-sds"])


def test_roll_piles_differ_in_the_rolling_model_only():
    """cases/tata/roll/pile-coke-{ct,sds}.toml: the same column of 95 mm coke parcels with the
    constant torque of cases/tata/cg2 and the SDS model of cases/tata/roll at the parcel scale
    (k_r x l, gamma_r x l^2 with l = 2, as costs.CoarseGraining.registry scales them)."""
    ct = load_lab_case(CASES_DIR / "tata" / "roll" / "pile-coke-ct.toml")
    sds = load_lab_case(CASES_DIR / "tata" / "roll" / "pile-coke-sds.toml")
    cg2 = load_lab_case(CASES_DIR / "tata" / "cg2" / "tata-d1-hybrid.toml")
    roll = load_lab_case(CASES_DIR / "tata" / "roll" / "tata-d1-hybrid-sds.toml")
    assert ct.contact == cg2.contact
    assert sds.contact == dataclasses.replace(roll.contact, k_roll_n_m=2.0 * roll.contact.k_roll_n_m,
                                              gamma_roll_n_s_m=4.0 * roll.contact.gamma_roll_n_s_m)
    assert ct.material.diameter_m == 2.0 * cg2.material.diameters_m[1]
    for part in ("material", "pile", "run"):
        assert getattr(ct, part) == getattr(sds, part), part
    assert ct.scene.seed == sds.scene.seed


def _assert_study(base, case, table, changes, stem, out_root):
    """``case`` is the delivery scene ``base`` with the keys ``changes`` of its ``table``
    ("chute", "contact") set (each differing from base's), its own scene name ``stem``,
    description and output folder ``out_root/stem``; nothing else differs."""
    new, old = getattr(case, table), getattr(base, table)
    for key, value in changes.items():
        assert getattr(new, key) == value != getattr(old, key), key
    assert dataclasses.replace(new, **{k: getattr(old, k) for k in changes}) == old
    assert case.scene.name == stem and case.output.dir == f"{out_root}/{stem}"
    assert case.scene.description != base.scene.description
    assert dataclasses.replace(case.scene, name=base.scene.name, description=base.scene.description) == base.scene
    for part in ("material", "wall", "contact", "chute", "charge", "delivery", "run"):
        if part != table:
            assert getattr(case, part) == getattr(base, part), part


@pytest.mark.parametrize("stem", ROLL_SCENES)
def test_roll_scenes_change_only_the_rolling_model(stem):
    """cases/tata/roll/ (docs/cases.md, "Does the rolling dashpot matter?"): a 2x scene of
    cases/tata/cg2/ with the SDS rolling model and its three parameters in place of the constant
    torque; its own scene name, description and output folder, nothing else differs."""
    name = stem.removesuffix("-sds")
    base = load_lab_case(CASES_DIR / "tata" / "cg2" / f"{name}.toml")
    case = load_lab_case(CASES_DIR / "tata" / "roll" / f"{stem}.toml")
    assert base.contact.rolling == "constant_torque" and base.contact.rolling_friction == 0.3
    _assert_study(base, case, "contact", ROLL_CHANGES, stem, "results/tata-roll")


TWIST_CHANGES = {"twisting": "constant_torque", "twisting_friction": 0.3}
TWIST_SCENES = [f"tata-{s}-{c}-twist" for s in ("d1", "d5") for c in ("straight", "hybrid", "rockbox")]


def test_twist_scene_folder_holds_the_documented_scenes():
    stems = sorted(f.stem for f in (CASES_DIR / "tata" / "twist").glob("*.toml"))
    assert stems == sorted(TWIST_SCENES + ["pile-coke-twist"])


def test_twist_pile_adds_only_the_twisting_couple():
    """cases/tata/twist/pile-coke-twist.toml: cases/tata/roll/pile-coke-ct.toml (the constant
    torque of cases/tata/cg2) with the twisting couple of the twist scenes."""
    ct = load_lab_case(CASES_DIR / "tata" / "roll" / "pile-coke-ct.toml")
    tw = load_lab_case(CASES_DIR / "tata" / "twist" / "pile-coke-twist.toml")
    for key, value in TWIST_CHANGES.items():
        assert getattr(tw.contact, key) == value != getattr(ct.contact, key), key
    assert dataclasses.replace(tw.contact, **{k: getattr(ct.contact, k) for k in TWIST_CHANGES}) == ct.contact
    assert tw.scene.name == "pile-coke-twist" and tw.output.dir == "results/tata-twist/pile-coke-twist"
    for part in ("material", "pile", "run"):
        assert getattr(tw, part) == getattr(ct, part), part


@pytest.mark.parametrize("stem", TWIST_SCENES)
def test_twist_scenes_add_only_the_twisting_couple(stem):
    """cases/tata/twist/ (docs/cases.md, "Does twisting resistance matter?"): a 2x scene of
    cases/tata/cg2/ with seed 003 Table 1's twisting coefficient as a constant twisting couple;
    its own scene name, description and output folder, nothing else differs."""
    name = stem.removesuffix("-twist")
    base = load_lab_case(CASES_DIR / "tata" / "cg2" / f"{name}.toml")
    case = load_lab_case(CASES_DIR / "tata" / "twist" / f"{stem}.toml")
    assert base.contact.twisting == "none"
    _assert_study(base, case, "contact", TWIST_CHANGES, stem, "results/tata-twist")
