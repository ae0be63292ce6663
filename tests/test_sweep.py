"""`bfsim sweep`: points from a sweep file, local workers and Dask give the same table, resume, failures."""

import csv
import os
import signal
import subprocess
import sys
import time
import tomllib

import pytest

from cases import CaseError, loads_case
from coupling.cli import main as bfsim
from coupling.sweep import Point, apply, load_sweep, parse_path, periodic_note, run_sweep
from coupling.tomlwrite import dumps

from .conftest import DEMO, ROOT

SWEEP = """
[sweep]
name = "t"
base = "base.toml"
mode = "grid"
workers = 2

[[sweep.parameters]]
key = "program.dumps[2].rings[*].notch"
shift = [0, 1, 2]

[[sweep.parameters]]
key = "program.dumps[1].mass_t"
values = [20.0, 25.0, 30.0]
"""


@pytest.fixture
def sweep_file(tmp_path):
    (tmp_path / "base.toml").write_text(DEMO.read_text().replace("cycles = 10", "cycles = 2"))
    path = tmp_path / "s.toml"
    path.write_text(SWEEP)
    return path


def table(path):
    with open(path) as fh:
        return list(csv.reader(fh))


@pytest.mark.parametrize("case", sorted((ROOT / "cases").glob("*.toml")), ids=lambda p: p.name)
def test_toml_writer_round_trips_the_shipped_cases(case):
    raw = tomllib.loads(case.read_text())
    assert tomllib.loads(dumps(raw)) == raw


def test_dotted_keys_and_shifts():
    raw = tomllib.loads(DEMO.read_text())
    assert parse_path("program.dumps[2].rings[*].notch") == ["program", "dumps", 1, "rings", "*", "notch"]
    apply(raw, "program.dumps[2].rings[*].notch", "shift", 1)
    assert [r["notch"] for r in raw["program"]["dumps"][1]["rings"]] == [2, 3, 4, 5, 6, 7, 8]
    apply(raw, "chute.rpm", "set", 9.5)
    assert raw["chute"]["rpm"] == 9.5
    with pytest.raises(ValueError, match="does not exist"):
        apply(raw, "program.dumps[5].mass_t", "set", 1.0)
    with pytest.raises(ValueError, match="not in the base case"):
        apply(raw, "chute.rmp", "shift", 1.0)


def test_points_are_valid_cases(sweep_file):
    sw = load_sweep(sweep_file)
    assert len(sw["points"]) == 9
    case = loads_case(sw["points"][5].case_text)
    assert case.program.dumps[0].mass_t == 30.0
    assert [r.notch for r in case.program.dumps[1].rings] == [2, 3, 4, 5, 6, 7, 8]
    assert not case.output.vtk and not case.output.plots


def test_a_point_outside_the_schema_refuses_the_sweep(sweep_file):
    sweep_file.write_text(SWEEP.replace("shift = [0, 1, 2]", "shift = [-1, 0]"))
    with pytest.raises(CaseError, match="p000"):
        load_sweep(sweep_file)
    assert bfsim(["sweep", str(sweep_file), "--out", str(sweep_file.parent / "out")]) == 2
    assert not (sweep_file.parent / "out").exists()


@pytest.mark.parametrize("edit, key, words", [
    (("values = [20.0, 25.0, 30.0]", "values = [20.0, 25.0, 20.0]"), "sweep.parameters[2].values",
     "gives 20.0 more than once"),
    (("shift = [0, 1, 2]", "shift = [0, 1, 1]"), "sweep.parameters[1].shift", "gives 1 more than once"),
    (("values = [20.0, 25.0, 30.0]", "range = { start = 20.0, stop = 20.0, num = 3 }"),
     "sweep.parameters[2].range", "gives 20.0 more than once"),
])
def test_a_value_given_twice_refuses_the_sweep(sweep_file, edit, key, words):
    """A repeated value ran the same point twice (a cost, and a table with a repeated row)."""
    sweep_file.write_text(SWEEP.replace(*edit))
    with pytest.raises(CaseError, match=words) as info:
        load_sweep(sweep_file)
    assert info.value.key == key
    assert bfsim(["sweep", str(sweep_file), "--out", str(sweep_file.parent / "out")]) == 2
    assert not (sweep_file.parent / "out").exists()


def test_a_point_given_twice_refuses_a_points_sweep(sweep_file):
    sweep_file.write_text('[sweep]\nname = "t"\nbase = "base.toml"\nmode = "points"\n'
                          '[[sweep.points]]\n"chute.rpm" = 8.0\n[[sweep.points]]\n"chute.rpm" = 9.0\n'
                          '[[sweep.points]]\n"chute.rpm" = 8.0\n')
    with pytest.raises(CaseError, match=r"repeats sweep.points\[1\]") as info:
        load_sweep(sweep_file)
    assert info.value.key == "sweep.points[3]"


def test_local_and_dask_give_identical_tables(sweep_file, tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    local = run_sweep(sweep_file, tmp_path / "local", workers=2, progress=False)
    # two cycles of the demo are the approach, and the sweep says so (each point ran, unseen here)
    assert "bfsim: note: 9 of 9 points end before their periodic state (p000, " in capsys.readouterr().err
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as lc:
        remote = run_sweep(sweep_file, tmp_path / "dask", scheduler=lc.scheduler_address, progress=False)
    a, b = table(local / "results.csv"), table(remote / "results.csv")
    assert len(a) == 10 and all(row[3] == "ok" for row in a[1:])
    assert a == b
    assert (local / "heatmap_pressure_drop_pa.png").exists() and (local / "lo_lc.png").exists()


def test_the_periodic_note_counts_the_points_on_the_approach():
    """Only ok points of two cycles or more whose from_cycle is empty; a point of one cycle (no
    change to measure), a failed one and one recorded before the measure are not counted."""
    def rec(status="ok", from_cycle=None, change=True, measured=True):
        figures = {"periodic_from_cycle": from_cycle} if measured else {}
        last = {"cycle": 3, "change_from_previous": {"stock_line_m": 0.1}} if change else {"cycle": 1}
        return {"status": status, "figures": figures if status == "ok" else {}, "summary": {"last_cycle": last}}
    recs = {"p000": rec(), "p001": rec(from_cycle=2), "p002": rec(change=False), "p003": rec(status="failed"),
            "p004": rec(measured=False), "p005": rec()}
    sw = {"points": [Point(k, [], "") for k in recs]}
    said = periodic_note(sw, recs)
    assert said.startswith("2 of 6 points end before their periodic state (p000, p005)")
    assert periodic_note(sw, {k: (rec(from_cycle=2) if k in ("p000", "p005") else v) for k, v in recs.items()}) is None
    many = {f"p{i:03d}": rec() for i in range(9)}
    assert "(p000, p001, p002, p003, p004, p005 and 3 more)" in periodic_note({"points": [Point(k, [], "") for k in many]},
                                                                             many)


def test_killed_sweep_reruns_only_the_missing_points(sweep_file, tmp_path):
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT), FIPY_SOLVERS="scipy")
    cmd = [sys.executable, "-m", "coupling.cli", "sweep", str(sweep_file), "--out", str(out), "--workers", "1",
           "--quiet"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.time() + 240
    while time.time() < deadline and len(list(out.glob("points/*/row.json"))) < 2:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("points/*/row.json")}
    assert 2 <= len(done) < 9
    res = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    assert f"{9 - len(done)} of 9 points to run" in res.stderr
    for name, mtime in done.items():
        assert (out / "points" / name / "row.json").stat().st_mtime_ns == mtime  # not rerun
    rows = table(out / "results.csv")
    assert len(rows) == 10 and all(r[3] == "ok" for r in rows[1:])


def test_a_failing_point_is_recorded_and_the_sweep_goes_on(tmp_path):
    (tmp_path / "base.toml").write_text(DEMO.read_text().replace("cycles = 10", "cycles = 1"))
    (tmp_path / "s.toml").write_text("""
[sweep]
name = "f"
base = "base.toml"
mode = "points"
workers = 1

[[sweep.points]]
"program.dumps[2].mass_t" = 120.0

[[sweep.points]]
"chute.notch_angles_deg" = [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
""")
    out = run_sweep(tmp_path / "s.toml", tmp_path / "out", progress=False)
    rows = table(out / "results.csv")
    status = {r[0]: r[rows[0].index("status")] for r in rows[1:]}
    assert status["p000"] == "ok"
    # a vertical chute: the first coke dump piles up on the axis and buries the chute tip
    assert status["p001"] == "failed"
    err = rows[2][rows[0].index("error")]
    assert "run stopped at dump 1" in err and "buried" in err
    assert (out / "points" / "p001" / "error.json").exists()


def test_points_of_an_edited_base_case_run_again(sweep_file, tmp_path):
    """After the base case was edited, a rerun used to stop at the first point ('the run there
    was made from a different case'), having rewritten the points' case files first, so that a
    later rerun took the old rows as done.  A point whose case changed now starts over: the
    table is that of a fresh sweep of the edited case."""
    sw_text = SWEEP.replace("shift = [0, 1, 2]", "shift = [0]").replace("values = [20.0, 25.0, 30.0]",
                                                                      "values = [20.0, 25.0]")
    sweep_file.write_text(sw_text)
    out = tmp_path / "out"
    run_sweep(sweep_file, out, workers=1, progress=False)
    before = table(out / "results.csv")
    base = sweep_file.parent / "base.toml"
    base.write_text(base.read_text().replace("rpm = 8.0", "rpm = 9.0"))
    run_sweep(sweep_file, out, workers=1, progress=False)
    again = table(out / "results.csv")
    fresh_dir = tmp_path / "fresh"
    fresh_dir.mkdir()
    (fresh_dir / "base.toml").write_text(base.read_text())
    (fresh_dir / "s.toml").write_text(sw_text)
    run_sweep(fresh_dir / "s.toml", tmp_path / "fresh_out", workers=1, progress=False)
    assert again == table(tmp_path / "fresh_out" / "results.csv") and again != before


def test_a_scheduler_that_does_not_answer_refuses_the_sweep_before_it_writes(sweep_file, tmp_path, monkeypatch):
    """--scheduler naming an address where no scheduler listens ended, after 30 s, in a
    traceback from distributed, the points folder already made; now a refusal naming the
    address (exit 2), nothing written.  The wait is cut to 2 s here."""
    pytest.importorskip("distributed")
    import coupling.sweep as sweep_mod
    monkeypatch.setattr(sweep_mod, "CONNECT_TIMEOUT_S", 2.0)
    out = tmp_path / "out"
    with pytest.raises(CaseError, match=r"--scheduler tcp://127.0.0.1:1: no Dask scheduler answers there"):
        run_sweep(sweep_file, out, scheduler="tcp://127.0.0.1:1", progress=False)
    assert not out.exists()
