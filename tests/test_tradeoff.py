"""`bfsim tradeoff`: rungs run, errors against the reference, the table, the plot, the recommendation."""

import csv
import json
import math
import os
import subprocess
import sys

import pytest

from cases import loads_case
from coupling.tradeoff import LABEL_SLOTS, default_ladder, errors, label_offsets, rung_text

from .conftest import ROOT, edit_case

QUICK = (ROOT / "cases" / "demo-dem-quick.toml").read_text()
SMALL = edit_case(edit_case(edit_case(QUICK, "cycles = 2", "cycles = 1"), "mass_t = 0.25", "mass_t = 0.15"),
                  "mass_t = 0.8", "mass_t = 0.3")
LADDER = '''reference = "dem-cg5"
[[rung]]
name = "profile"
set = { "model.charging" = "profile" }
[[rung]]
name = "dem-cg6"
set = { "dem.coarse_grain" = 6.0 }
[[rung]]
name = "dem-cg5"
set = { "dem.coarse_grain" = 5.0 }
'''


def bfsim(args):
    env = dict(os.environ, FIPY_SOLVERS="scipy", PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "coupling.cli", *args], capture_output=True, text=True, env=env,
                          cwd=ROOT, timeout=900)


def test_default_ladder_is_the_issue_ladder():
    rungs, ref = default_ladder()
    names = [r["name"] for r in rungs]
    assert names == ["profile", "dem-cg2", "dem-cg3", "dem-cg4", "dem-sector90", "dem-sector30", "dem-E1e+08",
                     "dem-E1e+07"] and ref == "dem-cg2"
    assert [r["name"] for r in default_ladder(True)[0]][1] == "dem-cg1" and default_ladder(True)[1] == "dem-cg1"


def test_rung_text_sets_keys_and_drops_material_coarse_grain():
    text = rung_text(QUICK, "q.toml", {"dem.coarse_grain": 3.0, "dem.sector_deg": 90.0})
    assert "coarse_grain = 3" in text and "sector_deg = 90" in text
    assert text.count("coarse_grain") == 1        # the materials' own factors are gone
    coke = rung_text(QUICK, "q.toml", {"materials.coke.coarse_grain": 5.0, "dem.coarse_grain": 3.0})
    assert loads_case(coke).materials["coke"].coarse_grain == 5.0 and coke.count("coarse_grain") == 2   # set by the rung: kept


def test_with_keys_sets_and_removes_keys_and_keeps_material_coarse_grain():
    """`with_keys` (the pinning of `coupling.restore.case_as_run`) sets a key as given, removes one
    given None, and has no ladder rule: the materials' own coarse-graining stays."""
    from cases import loads_case
    from coupling.tradeoff import with_keys
    text = with_keys(QUICK, "q.toml", {"dem.coarse_grain": 3.0, "dem.sector_deg": 90.0, "case.description": None})
    case = loads_case(text)
    assert case.dem.coarse_grain == 3.0 and case.dem.sector_deg == 90.0
    assert "description" in QUICK and "description" not in text
    assert text.count("coarse_grain") == 3        # dem's and the two materials'


def test_errors_of_a_rung_against_itself_are_zero():
    s = {"dumps": [{"surface": {"z_m": [1.0, 2.0]}}],
         "cycles": [{"lo_lc": [1.0, None], "centre_flow_index": 1.2, "pressure_drop_pa": 900.0}]}
    e = errors(s, s)
    assert e["stockline_max_m"] == 0.0 and e["lo_lc_rms"] == 0.0 and e["pressure_drop_pa_abs"] == 0.0
    t = json.loads(json.dumps(s))
    t["dumps"][0]["surface"]["z_m"] = [1.3, 2.0]
    assert errors(t, s)["stockline_max_m"] == pytest.approx(0.3)
    assert errors(t, s)["stockline_rms_m"] == pytest.approx(0.3 / 2**0.5)


def test_ore_fraction_error_in_the_divisions():
    """The bounded O/C figure: M_ore/(M_ore + M_coke) per division, RMS over the divisions both filled."""
    base = {"surface": {"z_m": [0.0]}, "division_ore_kg": [0.0, 3.0, 9.0, 0.0], "division_coke_kg": [0.0, 1.0, 1.0, 2.0]}
    other = dict(base, division_ore_kg=[1.0, 1.0, 9.0, 2.0], division_coke_kg=[1.0, 1.0, 1.0, 2.0])
    s = {"dumps": [base], "cycles": []}
    t = {"dumps": [other], "cycles": []}
    assert errors(s, s)["ore_fraction_divisions_rms"] == 0.0
    # the first division is empty in s: left out; then 0.75 vs 0.5, 0.9 vs 0.9, 0.0 vs 0.5
    assert errors(t, s)["ore_fraction_divisions_rms"] == pytest.approx(((0.25**2 + 0 + 0.5**2) / 3) ** 0.5)
    assert math.isnan(errors({"dumps": [{"surface": {"z_m": [0.0]}}], "cycles": []}, s)["ore_fraction_divisions_rms"])


def test_d_norm_error_in_the_divisions_is_weighted_by_the_reference_ore():
    """RMS of d_norm against the reference's, weighted by the reference's ore mass per division,
    over the divisions where both hold ore."""
    ref = {"surface": {"z_m": [0.0]}, "division_ore_kg": [0.0, 1.0, 3.0], "d_norm_divisions": [None, 1.2, 0.9]}
    run = dict(ref, d_norm_divisions=[1.0, 1.0, 1.0])
    s, t = {"dumps": [ref], "cycles": []}, {"dumps": [run], "cycles": []}
    assert errors(s, s)["d_norm_divisions_rms"] == 0.0
    assert errors(t, s)["d_norm_divisions_rms"] == pytest.approx(((1 * 0.2**2 + 3 * 0.1**2) / 4) ** 0.5)
    assert math.isnan(errors({"dumps": [{"surface": {"z_m": [0.0]}}], "cycles": []}, s)["d_norm_divisions_rms"])


def test_tradeoff_runs_the_ladder(tmp_path):
    case = tmp_path / "small.toml"
    case.write_text(SMALL)
    ladder = tmp_path / "ladder.toml"
    ladder.write_text(LADDER)
    out = tmp_path / "t"
    res = bfsim(["tradeoff", str(case), "--ladder", str(ladder), "--out", str(out), "--quiet", "--tolerance-m", "10",
                 "--tolerance-lolc", "100"])
    assert res.returncode == 0, res.stderr
    rows = list(csv.DictReader(open(out / "tradeoff.csv")))
    assert [r["rung"] for r in rows] == ["profile", "dem-cg6", "dem-cg5"]
    assert all(r["status"] == "ok" for r in rows)
    assert all(float(r["cpu_s"]) > 0.0 for r in rows)       # each rung's own process time
    ref = rows[2]
    assert float(ref["stockline_max_m"]) == 0.0 and float(ref["stockline_rms_m"]) == 0.0
    assert float(rows[0]["stockline_max_m"]) > 0.0
    assert all(r["stockline_outside_max_m"] == r["stockline_max_m"] for r in rows)   # 360°: nothing filled
    md = (out / "tradeoff.md").read_text()
    assert "Recommendation" in md and "`profile`" in md      # with wide tolerances the cheapest rung wins
    assert (out / "pareto.png").stat().st_size > 1000
    # rerun: finished rungs are not rerun
    again = bfsim(["tradeoff", str(case), "--ladder", str(ladder), "--out", str(out), "--quiet"])
    assert again.returncode == 0, again.stderr
    # ranked by CPU time instead: the same rows, the recommendation names its figure
    by_cpu = bfsim(["tradeoff", str(case), "--ladder", str(ladder), "--out", str(out), "--quiet", "--cost", "cpu",
                    "--tolerance-m", "10", "--tolerance-lolc", "100"])
    assert by_cpu.returncode == 0, by_cpu.stderr
    assert "CPU time" in (out / "tradeoff.md").read_text()
    assert [r["cpu_s"] for r in csv.DictReader(open(out / "tradeoff.csv"))] == [r["cpu_s"] for r in rows]


def test_a_bad_ladder_is_refused(tmp_path):
    case = tmp_path / "small.toml"
    case.write_text(SMALL)
    ladder = tmp_path / "ladder.toml"
    ladder.write_text('reference = "x"\n[[rung]]\nname = "a"\nset = { "dem.coarse_grain" = 0.5 }\n')
    res = bfsim(["tradeoff", str(case), "--ladder", str(ladder), "--out", str(tmp_path / "t")])
    assert res.returncode == 2 and "reference" in res.stderr and "Traceback" not in res.stderr
    ladder.write_text('[[rung]]\nname = "a"\nset = { "dem.coarse_grain" = 0.5 }\n')
    res = bfsim(["tradeoff", str(case), "--ladder", str(ladder), "--out", str(tmp_path / "t")])
    assert res.returncode == 2 and "dem.coarse_grain" in res.stderr and "Traceback" not in res.stderr


def test_a_noise_rung_is_the_floor_and_never_the_recommendation(tmp_path):
    """A rung marked noise = true (the reference's fidelity, another seed) is reported as the
    noise floor and drawn as a line, and is never recommended even when it is the cheapest."""
    from coupling.tradeoff import _write, load_ladder
    lad = tmp_path / "l.toml"
    lad.write_text('reference = "ref"\n[[rung]]\nname = "seed2"\nnoise = true\nset = { "case.seed" = 2 }\n'
                   '[[rung]]\nname = "ref"\nset = {}\n')
    rungs, ref = load_ladder(lad)
    assert [r["noise"] for r in rungs] == [True, False] and ref == "ref"
    lad.write_text('[[rung]]\nname = "a"\nnoise = "yes"\nset = {}\n')
    with pytest.raises(Exception, match="noise"):
        load_ladder(lad)
    rows = [{"rung": "seed2", "status": "ok", "wall_s": 1.0, "cpu_s": 1.0, "error": "", "noise": True,
             "stockline_max_m": 0.01, "stockline_rms_m": 0.005},
            {"rung": "ref", "status": "ok", "wall_s": 5.0, "cpu_s": 5.0, "error": "", "noise": False,
             "stockline_max_m": 0.0, "stockline_rms_m": 0.0}]
    from coupling.tradeoff import recommend
    best = recommend(rows, 0.05, 0.1, "cpu_s")
    assert best["rung"] == "ref"                          # seed2 is cheaper and within tolerance, but noise
    rows[0]["noise"] = False
    assert recommend(rows, 0.05, 0.1, "cpu_s")["rung"] == "seed2"
    rows[0]["noise"] = True
    _write(tmp_path, rows, "ref", best, 0.05, 0.1, tmp_path / "case.toml")
    md = (tmp_path / "tradeoff.md").read_text()
    assert "Noise floor: `seed2`" in md and "**Recommendation:** `ref`" in md
    assert (tmp_path / "pareto.png").stat().st_size > 1000


@pytest.mark.parametrize("ladder, case", [("quick.toml", "demo-dem-quick.toml"), ("quick-cg.toml", "demo-dem-quick.toml"),
                                          ("mio.toml", "mio-1to3.toml"), ("mio-cg5.toml", "mio-1to3.toml"),
                                          ("mio-segregation.toml", "mio-1to3.toml")])
def test_shipped_ladders_give_valid_rungs_of_their_case(ladder, case):
    """Every rung of a shipped ladder (docs/tradeoff.md) is a valid case: rung_text refuses a bad one."""
    from coupling.tradeoff import load_ladder
    path = ROOT / "cases" / "ladders" / ladder
    rungs, _ref = load_ladder(path)
    assert ladder in path.read_text() and case in path.read_text()      # its header names how to run it
    base = ROOT / "cases" / case
    for r in rungs:
        rung_text(base.read_text(), str(base), r["set"])


def test_the_stock_line_outside_a_sectors_filled_axis_region():
    """A rung whose axis stations are a copy (filled_below_m) is judged there apart: the
    full max sees the axis, the outside max only the stations both runs measured."""
    ref = {"dumps": [{"surface": {"radii_m": [0.0, 0.5, 1.0, 1.5], "z_m": [-0.4, -0.2, 0.0, 0.1]}}], "cycles": []}
    rung = {"dumps": [{"surface": {"radii_m": [0.0, 0.5, 1.0, 1.5], "z_m": [-0.1, -0.1, 0.05, 0.08],
                                   "filled_below_m": 0.6}}], "cycles": []}
    e = errors(rung, ref)
    assert e["stockline_max_m"] == pytest.approx(0.3)
    assert e["stockline_outside_max_m"] == pytest.approx(0.05)        # r = 1.0 and 1.5 m only
    assert errors(ref, rung)["stockline_outside_max_m"] == pytest.approx(0.05)   # either run's region counts
    old = {"dumps": [{"surface": {"z_m": [-0.1, -0.1, 0.05, 0.08]}}], "cycles": []}   # a run before the key: all stations
    assert errors(old, ref)["stockline_outside_max_m"] == pytest.approx(0.3)
    assert errors(ref, old)["stockline_outside_max_m"] == pytest.approx(0.3)     # a reference without radii too
    full = json.loads(json.dumps(rung))
    full["dumps"][0]["surface"]["filled_below_m"] = 0.0
    assert errors(full, ref)["stockline_outside_max_m"] == e["stockline_max_m"]


def test_labels_of_nearby_points_do_not_sit_on_each_other():
    """The two 180-degree sector rungs of docs/figures/tradeoff_mio-1to3_sectors.png (CPU s, max error m)
    lie 0.016 decades apart: the second one's label goes below its point; distant points keep theirs above."""
    above, below, above_left, below_left = LABEL_SLOTS
    pts = [(1114.0, 0.363), (1154.0, 0.378), (486.0, 0.457), (2.96, 0.242), (1852.0, 1e-4)]
    assert label_offsets(pts) == [above, below, above, above, above]
    # three mutually close points take three slots; a fifth near all four takes the least held
    near = [(10.0, 1.0), (10.5, 1.0), (11.0, 1.02), (10.2, 1.01), (10.1, 0.99)]
    assert label_offsets(near) == [above, below, above_left, below_left, above]
    # a point 0.18 decades from the nearest (over near_decades) keeps the slot above
    assert label_offsets([(10.0, 1.0), (10.5, 1.0), (16.0, 1.0)]) == [above, below, above]


def test_plot_marks_the_error_outside_a_sectors_filled_region(tmp_path, monkeypatch):
    """A rung whose outside error is below its max gets a second, hollow marker joined to the first."""
    import matplotlib.axes
    from pathlib import Path
    from coupling.tradeoff import _write
    hollow = []
    real = matplotlib.axes.Axes.scatter
    def spy(self, x, y, *a, **kw):
        if kw.get("facecolors") == "none":
            hollow.append((x, y))
        return real(self, x, y, *a, **kw)
    monkeypatch.setattr(matplotlib.axes.Axes, "scatter", spy)
    base = dict(status="ok", stockline_rms_m=0.1, lo_lc_rms=0.1, centre_flow_index_abs=0.0,
                pressure_drop_pa_abs=0.0, ore_fraction_divisions_rms=0.0, error="")
    rows = [dict(base, rung="ref", wall_s=100.0, cpu_s=100.0, stockline_max_m=0.0, stockline_outside_max_m=0.0),
            dict(base, rung="sector", wall_s=50.0, cpu_s=50.0, stockline_max_m=0.36, stockline_outside_max_m=0.05),
            dict(base, rung="full", wall_s=20.0, cpu_s=20.0, stockline_max_m=0.2, stockline_outside_max_m=0.2)]
    _write(tmp_path, rows, "ref", None, 0.05, 0.1, Path("c.toml"), key="cpu_s")
    assert hollow == [(50.0, 0.05)]
    assert (tmp_path / "pareto.png").stat().st_size > 1000


def test_a_rung_of_an_edited_base_case_is_run_again(tmp_path):
    """A finished rung was reused by a rerun whatever the base case had become, so an edited
    case kept the old figures.  A rung whose case text changed is now run again: the rerun's
    figures are those of a fresh tradeoff of the edited case."""
    from coupling.cli import main
    ladder = tmp_path / "ladder.toml"
    ladder.write_text('reference = "fine"\n[[rung]]\nname = "coarse"\nset = { "model.charging" = "profile", '
                      '"model.radial_nodes" = 21 }\n[[rung]]\nname = "fine"\nset = { "model.charging" = "profile" }\n')
    case = tmp_path / "c.toml"
    case.write_text(SMALL)
    args = ["tradeoff", str(case), "--ladder", str(ladder), "--quiet", "--tolerance-m", "10", "--tolerance-lolc", "100"]
    def surface(out):       # the reference rung's last stock line, from its record
        rec = json.loads((out / "rungs" / "fine" / "rung.json").read_text())
        return rec["summary"]["dumps"][-1]["surface"]["z_m"]
    assert main([*args, "--out", str(tmp_path / "t")]) == 0
    before = surface(tmp_path / "t")
    case.write_text(edit_case(SMALL, "rpm = 15.0", "rpm = 11.0"))
    assert main([*args, "--out", str(tmp_path / "t")]) == 0
    assert main([*args, "--out", str(tmp_path / "fresh")]) == 0
    assert surface(tmp_path / "t") == surface(tmp_path / "fresh") != before
