"""bfsim scatter: a DEM run's cycle charged again, nudged, against the run (coupling/scatter.py)."""

import json

import numpy as np
import pytest

from charging.dem.particles import Particles
from coupling import scatter

from .conftest import ROOT, edit_case
from .helpers import bfsim, run_text

QUICK = (ROOT / "cases" / "demo-dem-quick.toml").read_text()
# one cycle of one ring a dump (the tool, not the case, is under test: 7 s a cycle, not 16)
TWO_RINGS = "rings = [{ notch = 1, revolutions = 1 }, { notch = 2, revolutions = 1 }]"
assert QUICK.count(TWO_RINGS) == 2                      # both dumps
ONE_CYCLE = edit_case(edit_case(QUICK, "cycles = 2", "cycles = 1"), "settle_time_s = 1.0", "settle_time_s = 0.5"
                      ).replace(TWO_RINGS, "rings = [{ notch = 1, revolutions = 1 }]")


def _dump(z, removed_kg, mass_kg=10.0):
    return {"surface": {"z_m": list(z)}, "mass_kg": mass_kg, "dem": {"parcel_mass_removed_kg": removed_kg}}


def test_compare_gives_the_periodic_figures_of_two_records():
    run_dumps = [_dump([1.0, 1.0, 1.0], 2.0), _dump([1.2, 1.1, 1.0], 5.0)]
    dumps = [_dump([1.0, 0.97, 1.0], 2.0), _dump([1.2, 1.15, 0.9], 4.0)]
    run_cycle = {"lo_lc": [None, 1.0, 2.0], "pressure_drop_pa": 100.0}
    cycle = {"lo_lc": [0.5, 1.25, 1.9], "pressure_drop_pa": 102.0}
    c = scatter.compare(run_cycle, run_dumps, cycle, dumps)
    assert c["stock_line_m"] == pytest.approx(0.1)           # the last dump's surfaces, station 3
    assert c["stock_line_by_dump_m"] == pytest.approx([0.03, 0.1])
    assert c["stock_line_diff_m"] == pytest.approx([0.0, 0.05, -0.1]) and c["lo_lc_diff"][0] is None
    assert c["lo_lc_diff"][1:] == pytest.approx([0.25, -0.1])
    assert c["lo_lc"] == pytest.approx(0.25)                  # station 1 has no run value: left out
    assert c["bed_gain"] == pytest.approx(1.0 / 20.0)         # 1 kg less removed of the cycle's 20 kg
    assert c["pressure_drop_rel"] == pytest.approx(0.02)
    same = scatter.compare(run_cycle, run_dumps, run_cycle, run_dumps)
    assert {k: same[k] for k in scatter.FIGURES} == {"stock_line_m": 0.0, "lo_lc": 0.0, "bed_gain": 0.0,
                                                      "pressure_drop_rel": 0.0}
    # no gas solved, no Lo/Lc anywhere: those figures are None, not 0
    bare = scatter.compare({"lo_lc": [None]}, run_dumps, {"lo_lc": [1.0]}, dumps)
    assert bare["lo_lc"] is None and bare["pressure_drop_rel"] is None


def test_largest_and_the_advice():
    samples = [{"stock_line_m": 0.02, "lo_lc": 0.3, "bed_gain": 0.0, "pressure_drop_rel": None},
               {"stock_line_m": 0.031, "lo_lc": 150.0, "bed_gain": 0.0, "pressure_drop_rel": None}]
    big = scatter.largest(samples)
    assert big == {"stock_line_m": 0.031, "lo_lc": 150.0, "bed_gain": 0.0, "pressure_drop_rel": None}
    tol = {"stock_line_m": 0.01, "lo_lc": 0.02, "bed_gain": 1e-3, "pressure_drop_rel": 0.005}
    res = {"case": "c", "cycle": 3, "vary": "nudge", "lead": 0,
           "samples": [dict(s, nudge_m=1e-6 * (j + 1), stream=None) for j, s in enumerate(samples)],
           "scatter": big, "tolerances": tol, "tolerances_below_scatter": ["stock_line_m", "lo_lc"]}
    text = "\n".join(scatter.advice(res))
    assert "periodic_stock_line_m = 0.031" in text
    assert "periodic_lo_lc =" not in text and "above the largest tolerance output.periodic_lo_lc takes (100)" in text
    assert "pressure_drop_rel  scatter not measured" in text
    zero = dict(res, samples=[dict(samples[0], nudge_m=0.0, stream=None)], scatter=dict.fromkeys(big, 0.0),
                tolerances_below_scatter=[])
    assert "every figure is 0, the restart is bit for bit" in "\n".join(scatter.advice(zero))
    assert [scatter._round_up(x) for x in (0.0181, 20.3, 0.119, 1e-5, 0.03)] == [0.019, 21.0, 0.12, 1e-5, 0.03]


def test_the_nudge_moves_the_first_parcel_once():
    from charging.dem_charger import DemCharger
    ch = DemCharger.__new__(DemCharger)       # the nudge needs no engine
    ch.nudge_m = 1e-6
    new = Particles.create(np.zeros((2, 3)) + [1.0, 2.0, 3.0], radius_m=0.01, density_kg_m3=1000.0)
    ch._nudged(new)
    assert new.position_m[0].tolist() == [1.0 + 1e-6, 2.0, 3.0] and new.position_m[1].tolist() == [1.0, 2.0, 3.0]
    again = Particles.create(np.zeros((1, 3)), radius_m=0.01, density_kg_m3=1000.0)
    ch._nudged(again)
    assert ch.nudge_m == 0.0 and again.position_m[0].tolist() == [0.0, 0.0, 0.0]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("scatter")
    run_text(tmp, "quick", ONE_CYCLE)
    return tmp / "quick"


def test_a_nudge_changes_the_cycle(quick_run):
    """A parcel moved 1 µm changes the quick case's stock line (the chaos of the heap), by less
    than its heaps are high.  (Without a nudge every figure is 0: the test below.)"""
    p = scatter.plan(quick_run, None, 1e-6, 1, vary="nudge")
    assert p["cycle"] == 1 and p["start"] is None and p["changes"] == [{"stream": None, "nudge_m": 1e-6}]
    assert p["estimate_s"] == pytest.approx(sum(d["wall_s"] for d in p["run_dumps"]))   # one sample, one cycle
    nudged = scatter.measure(p)
    s = nudged["scatter"]
    assert 0.0 < s["stock_line_m"] < 0.5 and s["lo_lc"] > 0.0
    assert nudged["tolerances_below_scatter"] and nudged["seed"] == 7


def test_another_random_stream_changes_the_cycle(quick_run):
    """The cycle's random draws from another stream (the dumps' parcel order, their slots): the
    same mass charged, a different stock line."""
    p = scatter.plan(quick_run, 1, None, 1)
    assert p["vary"] == "stream" and p["changes"] == [{"stream": 1, "nudge_m": 0.0}]
    res = scatter.measure(p)
    assert 0.0 < res["scatter"]["stock_line_m"] < 0.5
    assert res["samples"][0]["stream"] == 1 and "random streams 1)" in scatter.advice(res)[0]


def test_without_a_nudge_the_cycle_is_the_run(quick_run, tmp_path):
    """Charged again without a nudge, the quick case's cycle is the run's to the bit: every figure
    0 exactly (the restart, not chaos), and the CLI says so."""
    target = tmp_path / "s.json"
    res = bfsim(["scatter", str(quick_run), "--vary", "nudge", "--nudge-m", "0", "--json", str(target), "--quiet"])
    assert res.returncode == 0, res.stderr
    assert "every figure is 0, the restart is bit for bit" in res.stdout
    got = json.loads(target.read_text())
    assert got["scatter"] == {"stock_line_m": 0.0, "lo_lc": 0.0, "bed_gain": 0.0, "pressure_drop_rel": 0.0}
    assert got["samples"][0]["stock_line_by_dump_m"] == [0.0, 0.0] and got["cycle"] == 1


def test_bad_input_is_refused_before_any_work(quick_run, tmp_path, capsys):
    from coupling.cli import main
    bad = [(["--cycle", "2"], "--cycle 2: must be in [1, 1]"),
           (["--cycle", "0"], "--cycle 0: must be in [1, 1]"),
           (["--vary", "nudge", "--nudge-m", "0.01"], "--nudge-m 0.01: must be in [0, 0.001] m"),
           (["--vary", "nudge", "--nudge-m=-1e-6"], "must be in [0, 0.001] m"),
           (["--vary", "nudge", "--nudge-m", "nan"], "--nudge-m nan: must be in [0, 0.001] m"),
           (["--nudge-m", "1e-6"], "given with --vary stream, which moves no parcel"),
           (["--samples", "0"], "--samples 0: must be in [1, 20]"),
           (["--lead", "1"], "--lead 1: must be in [0, 0]"),
           (["--samples", "21"], "--samples 21: must be in [1, 20]"),
           (["--threads", "0"], "--threads 0"),
           (["--json", str(tmp_path / "no" / "s.json")], "does not exist")]
    for extra, said in bad:
        where = [] if extra[0] == "--json" else ["--json", str(tmp_path / "x.json")]
        assert main(["scatter", str(quick_run), "--quiet", *where, *extra]) == 2, extra
        assert said in capsys.readouterr().err, extra
    assert not (tmp_path / "x.json").exists()
    assert main(["scatter", str(tmp_path / "none")]) == 2 and "no such folder" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["scatter", str(tmp_path / "empty")]) == 2 and "holds no checkpoint" in capsys.readouterr().err


def test_a_profile_run_has_no_scatter(tmp_path):
    case = tmp_path / "p.toml"
    case.write_text(edit_case(ONE_CYCLE, 'charging = "dem"', 'charging = "profile"'))
    assert bfsim(["run", str(case), "--out", str(tmp_path / "p"), "--quiet"]).returncode == 0
    r = bfsim(["scatter", str(tmp_path / "p")])
    assert r.returncode == 2 and "profile path" in r.stderr and "no scatter" in r.stderr
    assert not (tmp_path / "p" / "scatter.json").exists()
