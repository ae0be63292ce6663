"""Lab scenes of the DEM engine (cases/lab/, charging/dem/lab.py, charging/dem/repose.py).

* the shipped lab cases load, and `bfsim run` tells them from process cases;
* malformed lab files exit 2 naming the file and key, with no traceback and no output folder;
* the bed's start is bench.in's lattice of scenes.peer_lattice, bit for bit;
* the measurement returns the angle of synthetic cones within 0.5°;
* a small pile gives a finite, physically sensible angle and is deterministic by seed;
* `bfsim run` of a lab case writes summary.json (angle, seed) and the PNG, atomically.

The LAMMPS comparison is benchmarks/pile_peer.py (CI has no LAMMPS).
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

import numpy as np
import pytest

from cases import CASES_DIR, CaseError
from cases.lab_schema import BedCase, PileCase, is_lab_file, load_lab_case, loads_lab_case
from charging.dem import lab
from charging.dem.repose import repose_angle
from coupling import cli

ROOT = Path(__file__).resolve().parents[1]
PILE = CASES_DIR / "lab" / "pile.toml"
BED = CASES_DIR / "lab" / "bed.toml"
PILE_TEXT = PILE.read_text(encoding="utf-8")

#: a pile small enough for the suite: 700 spheres in a column of R = 6 cm (a squat column: a
#: heap about 3 diameters high, whose flank is fitted over 0.2–0.8 of its height), 0.47 s
QUICK = dict(particles=700, column_radius_m=0.06, base_radius_m=0.15, settle_steps=3000, collapse_steps=8000,
             flank_low=0.2, flank_high=0.8)


def quick_case(seed: int | None = None) -> PileCase:
    case = load_lab_case(PILE)
    scene = case.scene if seed is None else dataclasses.replace(case.scene, seed=seed)
    return dataclasses.replace(case, scene=scene, pile=dataclasses.replace(case.pile, **QUICK))


def edit(text: str, table: str, pattern: str, new: str) -> str:
    """Replace the first match of `pattern` inside [table] (its header line up to the next header)."""
    head = re.search(r"^\[" + re.escape(table) + r"\][ \t]*(#.*)?$", text, re.M)
    assert head, table
    nxt = re.compile(r"^\[", re.M).search(text, head.end())
    end = nxt.start() if nxt else len(text)
    sec, n = re.subn(pattern, new, text[head.end():end], count=1, flags=re.M)
    assert n == 1, (table, pattern)
    return text[:head.end()] + sec + text[end:]


# ---- loading -----------------------------------------------------------------------------
def test_lab_cases_load():
    pile, bed = load_lab_case(PILE), load_lab_case(BED)
    assert isinstance(pile, PileCase) and pile.scene.kind == "pile" and pile.pile.particles == 4000
    assert isinstance(bed, BedCase) and bed.scene.kind == "bed" and bed.bed.particles == 20000
    assert (pile.contact.normal, pile.contact.damping, pile.contact.tangential, pile.contact.rolling) == \
        ("hertz", "tsuji", "mindlin", "sds")
    assert is_lab_file(PILE) and is_lab_file(BED) and not is_lab_file(CASES_DIR / "demo.toml")
    assert lab.dt_of(pile) == pytest.approx(4.28e-5, rel=2e-3)   # T_R/10, bench.in's step


def test_bed_start_is_bench_lattice():
    from charging.dem.scenes import peer_lattice

    np.testing.assert_array_equal(lab.bed_start(load_lab_case(BED)), peer_lattice())


BAD = [
    # (edit, key named, words of the rule)
    (lambda t: edit(t, "pile", r"^particles = .*$", "partcles = 4000"), "pile.partcles", "did you mean"),
    (lambda t: edit(t, "pile", r"^particles = .*$", "particles = 5"), "pile.particles", "[10, 200000]"),
    (lambda t: edit(t, "contact", r"^friction = .*$", 'friction = "high"'), "contact.friction", "number"),
    (lambda t: edit(t, "contact", r"^restitution = .*$", "restitution = 1.5"), "contact.restitution", "(0, 1]"),
    (lambda t: edit(t, "contact", r"^rolling = .*$", 'rolling = "area"'), "contact.rolling", "one of"),
    (lambda t: edit(t, "scene", r"^kind = .*$", 'kind = "sand"'), "scene.kind", "one of"),
    (lambda t: edit(t, "material", r"^poisson_ratio = .*$", "poisson_ratio = 0.5"), "material.poisson_ratio", "0.5)"),
    (lambda t: edit(t, "pile", r"^lattice_spacing_m = .*$", "lattice_spacing_m = 0.009"), "pile.lattice_spacing_m",
     "exceed"),
    (lambda t: edit(t, "pile", r"^flank_low = .*$", "flank_low = 0.9"), "pile.flank_low", "below"),
    (lambda t: edit(t, "pile", r"^settle_steps = .*$", "settle_steps = 10.5"), "pile.settle_steps", "whole"),
    (lambda t: edit(t, "run", r"^dt_s = .*$", "dt_s = 1.0e-3"), "run.dt_s", "safe"),
    (lambda t: t.replace("[pile]", "[bed]\nparticles = 10\n\n[pile]"), "bed", "'bed'"),
    (lambda t: re.sub(r"^\[output\]", "[outptu]", t, flags=re.M), "outptu", "did you mean"),
]


@pytest.mark.parametrize("make,key,rule", BAD, ids=[b[1] for b in BAD])
def test_malformed_lab_case_exits_2(tmp_path, capsys, make, key, rule):
    f = tmp_path / "bad_pile.toml"
    f.write_text(make(PILE_TEXT))
    out = tmp_path / "out"
    assert cli.main(["run", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(f) in err and key in err and rule in err, err
    assert "Traceback" not in err
    assert not out.exists() and not list(tmp_path.glob(".out*"))


def test_malformed_lab_case_subprocess(tmp_path):
    f = tmp_path / "bad_pile.toml"
    f.write_text(edit(PILE_TEXT, "pile", r"^column_radius_m = .*$", "column_radius_m = -1"))
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.run([sys.executable, "-m", "coupling.cli", "run", str(f), "--out", str(out)], cwd=ROOT,
                       capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 2, p.stderr
    assert "pile.column_radius_m = -1" in p.stderr and "Traceback" not in p.stderr
    assert not out.exists()


def test_missing_scene_table_is_refused():
    with pytest.raises(CaseError, match=r"scene"):
        loads_lab_case('[material]\ndiameter_m = 0.01\n', "x.toml")


# ---- measurement -------------------------------------------------------------------------
def cone_spheres(theta_deg: float, r0_m: float, radius_m: float, n: int, rng) -> np.ndarray:
    """Sphere centres whose tops lie on the cone z = (r0 − r)·tan θ (uniform over its area) plus
    spheres below the surface, as a filled heap would have."""
    t = math.tan(math.radians(theta_deg))
    r = r0_m * np.sqrt(rng.uniform(0.0, 1.0, n))
    phi = rng.uniform(-math.pi, math.pi, n)
    z_top = (r0_m - r) * t
    depth = np.where(rng.uniform(size=n) < 0.5, 0.0, rng.uniform(0.0, 1.0, n) * z_top)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z_top - depth - radius_m])


@pytest.mark.parametrize("theta", [20.0, 30.0, 40.0])
def test_repose_angle_of_analytic_cone(theta):
    rng = np.random.default_rng(7)
    pos = cone_spheres(theta, 0.3, 0.005, 60_000, rng)
    res = repose_angle(pos, 0.005, base_z_m=0.0, bin_width_m=0.01, sectors=8)
    assert abs(res["angle_deg"] - theta) < 0.5, res["angle_deg"]
    assert res["flank"].sum() >= 10


def test_repose_angle_ignores_perched_sphere_and_toe():
    rng = np.random.default_rng(3)
    pos = cone_spheres(30.0, 0.3, 0.005, 60_000, rng)
    toe = np.column_stack([rng.uniform(-0.5, 0.5, (4000, 2)), np.full(4000, 0.005)])
    toe = toe[np.hypot(toe[:, 0], toe[:, 1]) > 0.3]
    perched = np.array([[0.15, 0.0, 0.3]])          # one sphere far above the surface
    res = repose_angle(np.concatenate([pos, toe, perched]), 0.005, base_z_m=0.0, bin_width_m=0.01, sectors=8)
    assert abs(res["angle_deg"] - 30.0) < 0.5


def test_repose_angle_stops_at_the_toe_before_strewn_spheres():
    """Spheres strewn on the base beyond the toe, each one sphere up (a heap of elastic
    spheres throws some 0.3 m out), lay in the flank's height window: the fit took them and
    read a 30° cone as a few degrees (3.1° for the shipped pile at e = 1).  The flank now ends
    at the toe, the first bin outward under the window."""
    rng = np.random.default_rng(5)
    pos = cone_spheres(30.0, 0.3, 0.005, 60_000, rng)
    base_z = 0.0                       # the strewn tops 0.05 m up: in the 0.17 m heap's window, 0.035-0.14
    r = rng.uniform(0.4, 0.6, 3000)
    phi = rng.uniform(-math.pi, math.pi, 3000)
    strewn = np.column_stack([r * np.cos(phi), r * np.sin(phi), np.full(3000, base_z + 0.045)])
    res = repose_angle(np.concatenate([pos, strewn]), 0.005, base_z_m=base_z, bin_width_m=0.01, sectors=8)
    assert abs(res["angle_deg"] - 30.0) < 0.5, res["angle_deg"]
    assert res["r_m"][res["flank"]].max() < 0.3


# ---- a small pile ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def quick_piles():
    return lab.run_pile(quick_case()), lab.run_pile(quick_case())


def test_quick_pile_angle_is_sensible(quick_piles):
    a = quick_piles[0]["measure"]
    # a heap this small (about 3 diameters) gives 20.5° for the case's seed and scatters by a few
    # degrees with the seed; the 4000-sphere pile of cases/lab/pile.toml gives 22–25°
    # (docs/validation.md)
    assert math.isfinite(a["angle_deg"]) and 15.0 < a["angle_deg"] < 35.0, a["angle_deg"]
    assert a["flank"].sum() >= 4
    # the column did collapse: the heap is much wider than the cylinder and lower than the column
    pos = quick_piles[0]["position_m"]
    assert np.quantile(np.hypot(pos[:, 0], pos[:, 1]), 0.9) > 1.3 * QUICK["column_radius_m"]


def test_quick_pile_has_no_warning_and_an_unmeasurable_one_says_why(quick_piles):
    """A heap at rest with a flank gives no warning; a column that has not collapsed (the quick
    pile stopped after 200 of its collapse steps) has no angle, and one of light spheres is
    still moving at its last step; the summary says so."""
    case = quick_case()
    assert lab.pile_warnings(case, quick_piles[0]) == []
    short = dataclasses.replace(case, pile=dataclasses.replace(case.pile, settle_steps=0, collapse_steps=200))
    res = lab.run_pile(short)
    assert math.isnan(res["measure"]["angle_deg"])
    (no_angle,) = lab.pile_summary(short, res)["warnings"]        # it has only begun to fall
    assert "no angle of repose" in no_angle and "pile.collapse_steps" in no_angle
    # spheres of 100 kg/m3: Δt is 5x smaller, the same steps simulate 0.09 s, the column still falls
    light = dataclasses.replace(case, material=dataclasses.replace(case.material, density_kg_m3=100.0))
    warnings = lab.pile_warnings(light, lab.run_pile(light))
    assert len(warnings) == 2 and "not at rest" in warnings[1] and "0.25 of N·m·g·d" in warnings[1]


def test_sectors_too_narrow_for_the_heap_are_warned_of(quick_piles):
    """The surface profile takes each sector's highest sphere: a sector narrower than about two
    diameters where the flank begins may hold only spheres under the surface.  Re-measured on
    the quick pile's heap: the shipped 8 sectors give no warning, 360 give one naming the key,
    the width and the largest usable count, and that count gives none."""
    case = quick_case()
    pos = quick_piles[0]["position_m"]

    def warned(sectors):
        c = dataclasses.replace(case, pile=dataclasses.replace(case.pile, sectors=sectors))
        res = dict(quick_piles[0], measure=lab.measure_pile(c, pos), kinetic_energy_j=0.0)
        return [w for w in lab.pile_warnings(c, res) if w.startswith("pile.sectors")]
    assert warned(case.pile.sectors) == []
    (w,) = warned(360)
    assert "pile.sectors = 360 is too many" in w and "sphere diameters wide" in w
    most = int(re.search(r"use at most (\d+)", w).group(1))
    assert 1 <= most < 360 and warned(most) == []


def test_a_bed_damped_too_hard_for_its_step_is_refused_before_it_runs():
    """bed.viscous_kg_s = 1000 (its range's top) with bench.in's spheres: c·Δt/m = 33, the
    explicit damping flips every velocity's sign; refused as the engine is built, naming the key
    (it used to run into the overlap guard at step 4, 21 radii deep)."""
    case = load_lab_case(BED)
    hard = dataclasses.replace(case, bed=dataclasses.replace(case.bed, viscous_kg_s=1000.0))
    with pytest.raises(CaseError, match="c·Δt/m = 32.7") as err:
        lab.bed_engine(hard, lab.bed_start(hard))
    assert err.value.key == "bed.viscous_kg_s"
    lab.bed_engine(case, lab.bed_start(case))            # bench.in's 0.002 kg/s: c·Δt/m = 6.5e-5


def test_quick_pile_is_deterministic_by_seed(quick_piles):
    a, b = quick_piles
    np.testing.assert_array_equal(a["position_m"], b["position_m"])
    assert a["measure"]["angle_deg"] == b["measure"]["angle_deg"]
    # the seed alone sets the start (column jitter and vacancies); the base is the same lattice
    (c0, b0), (c1, b1) = lab.pile_start(quick_case()), lab.pile_start(quick_case(seed=12345))
    np.testing.assert_array_equal(b0, b1)
    assert c0.shape == c1.shape and not np.array_equal(c0, c1)
    np.testing.assert_array_equal(c0, lab.pile_start(quick_case())[0])


# ---- the command line --------------------------------------------------------------------
def _tiny(text: str, **pile) -> str:
    for k, v in pile.items():
        text = edit(text, "pile", rf"^{k} = .*$", f"{k} = {v}")
    return text


def test_cli_runs_a_lab_pile(tmp_path, capsys):
    f = tmp_path / "tiny_pile.toml"
    f.write_text(_tiny(PILE_TEXT, particles=150, column_radius_m=0.03, base_radius_m=0.08, settle_steps=1000,
                       collapse_steps=1000))
    out = tmp_path / "out"
    assert cli.main(["run", str(f), "--out", str(out)]) == 0
    assert "pile scene, seed 20261214" in capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())
    assert s["seed"] == 20261214 and s["scene"] == "pile" and "angle_of_repose_deg" in s
    assert s["particles"] == 150 and s["steps"] == 2000
    assert (out / "heap_profile.png").stat().st_size > 1000 and (out / "final_positions.npz").exists()
    assert int(np.load(out / "final_positions.npz")["seed"]) == 20261214
    assert not list(tmp_path.glob(".out*"))                       # no temporary folder left
    assert cli.main(["run", str(f), "--out", str(out)]) == 2       # not empty: refused
    assert "not empty" in capsys.readouterr().err
    assert cli.main(["run", str(f), "--out", str(out), "--force"]) == 0


def test_cli_runs_a_lab_bed(tmp_path):
    text = BED.read_text(encoding="utf-8")
    for k, v in dict(particles=300, damped_steps=400, free_steps=200).items():
        text = edit(text, "bed", rf"^{k} = .*$", f"{k} = {v}")
    f = tmp_path / "tiny_bed.toml"
    f.write_text(text)
    out = tmp_path / "bed"
    assert cli.main(["run", str(f), "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["scene"] == "bed" and s["seed"] == 4512871 and s["particles"] == 300 and s["steps"] == 600
    assert (out / "bed_profile.png").exists()


@pytest.mark.parametrize("scene, table, line, new, key", [
    ("pile", "run", "dt_s = ", "dt_s = 1.0e-2", "run.dt_s"),
    ("bed", "bed", "viscous_kg_s = ", "viscous_kg_s = 1000.0", "bed.viscous_kg_s"),
    ("bed", "bed", "particles = ", "particles = 10000000", "bed.particles"),
    ("delivery", "run", "dt_s = ", "dt_s = 1.0e-2", "run.dt_s"),
])
def test_check_refuses_what_run_refuses_as_the_engine_is_built(scene, table, line, new, key, tmp_path, capsys):
    """`bfsim check` on a lab scene said "ok" for a case that `bfsim run` then refused as its
    engine was built (an unsafe Δt, a damping the step cannot hold, more spheres than lattice
    sites); it now builds the engine too, and both refuse with the same words, exit 2."""
    src = {"pile": PILE, "bed": BED, "delivery": ROOT / "tests" / "data" / "delivery-quick.toml"}[scene]
    text = re.sub(rf"(?m)^{re.escape(line)}.*$", new, src.read_text(encoding="utf-8"), count=1)
    assert new in text
    f = tmp_path / f"{scene}.toml"
    f.write_text(text)
    assert cli.main(["check", str(f)]) == 2
    checked = capsys.readouterr().err
    assert cli.main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    ran = capsys.readouterr().err
    assert f"{key} = " in checked and checked == ran and "Traceback" not in checked
    assert cli.main(["check", str(src)]) == 0
