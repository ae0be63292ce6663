"""Progress as plain lines when stderr is a log file (coupling/progress_lines.py): when a line
comes, what rate and ETA it gives, and that `bfsim run` writes them for a cycle run and a
delivery scene, and refuses a bad --log-every-min."""

from __future__ import annotations

import io
from datetime import datetime, timezone
from types import SimpleNamespace

import pytest

from coupling import cli
from coupling.lab_progress import LabProgress
from coupling.progress_lines import ProgressLines

from .conftest import DEMO, no_gas

NOON = datetime(2026, 12, 23, 12, 0, 0, tzinfo=timezone.utc)


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def lines_with(clock, every_s=60.0):
    buf = io.StringIO()
    return ProgressLines("scene-x", every_s=every_s, file=buf, clock=clock, now=lambda: NOON), buf


def test_a_line_every_interval_with_the_rate_and_eta_of_this_process():
    clock = Clock()
    pl, buf = lines_with(clock)
    assert not pl.report(30.0, 88.0, "s")            # the first report (a resumed scene at 30 s): no line
    clock.t += 59.9
    assert not pl.report(35.0, 88.0, "s")            # under a minute since the stream began
    clock.t += 0.1                                   # 60 s after the first report, 10 s simulated since
    assert pl.report(40.0, 88.0, "s", "12 parcels alive")
    line = buf.getvalue().splitlines()[-1]
    # 10 simulated s in 60 wall s: 10 s per wall min; 48 s left: 288 s, 12:04:48 -> "12:04", 5 min
    assert line == ("2026-12-23 12:00:00 UTC scene-x: 40.0/88.0 s (45 %), 12 parcels alive; "
                    "10 s per wall min, ETA 12:04 UTC (5 min)")
    clock.t += 30.0
    assert not pl.report(45.0, 88.0, "s")            # 30 s since the last line
    assert pl.report(45.0, 88.0, "s", "stopped", final=True)   # the final line always, without an ETA
    assert buf.getvalue().splitlines()[-1] == "2026-12-23 12:00:00 UTC scene-x: 45.0/88.0 s (51 %), stopped"
    assert pl.lines == 2


def test_every_report_at_zero_and_no_eta_without_progress():
    clock = Clock()
    pl, buf = lines_with(clock, every_s=0.0)
    assert pl.report(0, 0, "dumps", fmt="d")         # a zero total: no percentage, no division
    assert pl.report(0, 0, "dumps", fmt="d")         # no time passed, nothing done: no rate, no ETA
    text = buf.getvalue()
    assert text.count("\n") == 2 and "ETA" not in text and "%" not in text and "nan" not in text
    pl.restart()
    clock.t += 5.0
    assert pl.report(3, 3, "dumps", fmt="d")          # the rate counts afresh after restart: none yet
    assert "ETA" not in buf.getvalue().splitlines()[-1]


@pytest.mark.parametrize("bad", [-1.0, float("nan")])
def test_a_negative_or_nan_interval_is_refused(bad):
    with pytest.raises(ValueError, match="every_s"):
        ProgressLines("x", every_s=bad)


def test_lab_progress_writes_lines_to_a_log_and_a_bar_only_to_a_terminal():
    case = SimpleNamespace(scene=SimpleNamespace(name="d", kind="delivery"), delivery=SimpleNamespace(drain_s=8.0))
    buf = io.StringIO()
    bar = LabProgress(case, file=buf, every_s=0.0)  # not a terminal, not --quiet: lines
    assert bar.enabled is False and bar.lines is not None
    bar(dict(time_s=10.0, charge_s=80.0, alive=5, inserted_kg=1e3, delivered_kg=5e2))
    bar.close({"simulated_time_s": 83.04, "mass": {"inserted_kg": 2e3, "delivered_kg": 1.9e3}})
    bar.close()                                     # the CLI closes again in its finally: no second line
    first, last = buf.getvalue().splitlines()
    assert "d: 10.0/88.0 s (11 %), 5 parcels alive, 1.00 t in, 0.50 t delivered" in first
    assert last.endswith("d: 83.0/83.0 s (100 %), 2.00 t in, 1.90 t delivered, done")
    short = io.StringIO()                           # a scene that ended before its first report
    LabProgress(case, file=short, every_s=60.0).close({"simulated_time_s": 0.5,
                                                       "mass": {"inserted_kg": 10.0, "delivered_kg": 10.0}})
    assert short.getvalue().rstrip().endswith("d: 0.5/0.5 s (100 %), 0.01 t in, 0.01 t delivered, done")
    pile = SimpleNamespace(scene=SimpleNamespace(name="p", kind="pile"),
                           pile=SimpleNamespace(settle_steps=300, collapse_steps=700))
    pbuf = io.StringIO()
    pb = LabProgress(pile, file=pbuf, every_s=0.0)   # a pile's steps, and its end from the summary
    pb("collapse", SimpleNamespace(steps_done=450, particles=[0] * 12))
    pb.close({"steps": 1000})
    first, last = pbuf.getvalue().splitlines()
    assert first.endswith("p: 450/1,000 step (45 %), collapse, 12 particles")
    assert last.endswith("p: 1,000/1,000 step (100 %), collapse, 12 particles, done")
    quiet = io.StringIO()
    q = LabProgress(case, enabled=False, file=quiet)  # --quiet: nothing at all
    q(dict(time_s=10.0, charge_s=80.0, alive=5, inserted_kg=1e3, delivered_kg=5e2))
    q.close()
    assert quiet.getvalue() == "" and q.lines is None


def test_a_cycle_run_logs_a_line_per_dump_and_the_last_as_done(tmp_path, capsys):
    case = tmp_path / "c.toml"
    case.write_text(no_gas(DEMO.read_text()).replace("cycles = 10", "cycles = 2"))
    assert cli.main(["run", str(case), "--out", str(tmp_path / "out"), "--log-every-min", "0"]) == 0
    err = capsys.readouterr().err.splitlines()
    dump_lines = [ln for ln in err if " dumps (" in ln]
    assert len(dump_lines) >= 2
    assert "1/" in dump_lines[0] and "cycle 1/2 dump 1" in dump_lines[0]
    n = int(dump_lines[-1].split(": ", 1)[1].split("/")[0])
    assert dump_lines[-1].split(": ", 1)[1].startswith(f"{n}/{n} dumps (100 %), cycle 2/2")
    assert len(dump_lines) == n and all("UTC" in ln for ln in dump_lines)


def test_a_delivery_scene_logs_lines(tmp_path, capsys):
    quick = cli.Path(__file__).resolve().parent / "data" / "delivery-quick.toml"
    assert cli.main(["run", str(quick), "--out", str(tmp_path / "out"), "--log-every-min", "0"]) == 0
    err = capsys.readouterr().err.splitlines()
    # the scene reports at most once a second of wall time and runs for about two: at least one
    # report, which has a rate only if a second one came (the rate is the unit test's, above)
    assert any("parcels alive" in ln and " UTC delivery-quick: " in ln for ln in err[:-1])
    assert err[-1].endswith("t delivered, done") and "(100 %)" in err[-1]


@pytest.mark.parametrize("bad", ["-1", "nan", "2000"])
def test_cli_refuses_a_bad_log_interval(bad, tmp_path, capsys):
    assert cli.main(["run", str(DEMO), "--out", str(tmp_path / "o"), "--log-every-min", bad]) == 2
    err = capsys.readouterr().err
    assert "--log-every-min" in err and "[0, 1440]" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()                 # refused before any work
