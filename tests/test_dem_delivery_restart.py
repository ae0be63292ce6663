"""Restart checkpoints of a delivery scene (charging/dem/delivery_restart.py): a run stopped at a
checkpoint and resumed is the run made in one go, bit for bit; checkpoints on a schedule do not
change the run; the command line stops at --max-wall-min with exit status 4 and continues with
--resume; a checkpoint of another case text, or none, is refused."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from cases.lab_schema import load_lab_case, loads_lab_case
from charging.dem import delivery_restart as rs
from charging.dem.delivery import delivery_summary, run_delivery
from charging.dem.lab import checkpoint_dir, run_lab_case
from coupling import cli

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "tests" / "data" / "delivery-quick.toml"   # 0.3 t at 0.2 t/s: 1.5 s of stream, then the drain


def _same(a: dict, b: dict) -> None:
    """The summaries of two runs agree in everything but the wall and CPU seconds and the
    times they were resumed at."""
    a, b = dict(a), dict(b)
    for s in (a, b):
        s.pop("wall_s"), s.pop("cpu_s"), s.pop("resumed_at_s")
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


@pytest.fixture(scope="module")
def plain():
    case = load_lab_case(QUICK)
    res = run_delivery(case)
    return case, res, delivery_summary(case, res)


def test_a_run_stopped_twice_and_resumed_is_the_run_in_one_go(plain, tmp_path):
    case, res0, s0 = plain
    ck = tmp_path / "ck"
    with pytest.raises(rs.DeliveryStopped) as stop1:           # in the stream
        run_delivery(case, checkpoint_dir=ck, stop_at_s=0.5)
    assert 0.5 <= stop1.value.time_s < 0.6 and rs.latest(ck) == stop1.value.path
    with pytest.raises(rs.DeliveryStopped) as stop2:           # in the drain, after a resume
        run_delivery(case, checkpoint_dir=ck, resume=True, stop_at_s=1.9)
    assert stop2.value.time_s >= 1.9 and len(list(ck.glob("ckpt-*"))) == 1   # the older one removed
    with h5py.File(stop2.value.path / "scene.h5", "r") as f:
        assert json.loads(f.attrs["scene"])["loop"]["phase"] == "drain"
    res = run_delivery(case, checkpoint_dir=ck, resume=True)
    _same(s0, delivery_summary(case, res))
    assert res["resumed_at_s"] == [stop1.value.time_s, stop2.value.time_s] and s0["resumed_at_s"] == []
    for name, col in res0["records"].items():
        np.testing.assert_array_equal(res["records"][name], col, err_msg=name)
    assert res["delivered_kg"] == res0["delivered_kg"] and res["left_kg"] == res0["left_kg"]
    assert res["max_overlap_ratio"] == res0["max_overlap_ratio"] > 0.0
    assert res["cpu_s"] > 0.0


def counted_saves(monkeypatch) -> list:
    """Count the checkpoints written (rs.save deletes the older ones, so the folder cannot)."""
    calls, save = [], rs.save

    def spy(*args, **kwargs):
        calls.append(1)
        return save(*args, **kwargs)
    monkeypatch.setattr(rs, "save", spy)
    return calls


def test_checkpoints_on_a_schedule_leave_the_run_as_it_is(plain, tmp_path, monkeypatch):
    case0, _res0, s0 = plain
    text = QUICK.read_text().replace("drain_s = 4.0", "drain_s = 4.0\ncheckpoint_every_min = 1e-6")
    case = loads_lab_case(text, str(QUICK))
    assert case.delivery.checkpoint_every_min == 1e-6          # a checkpoint after every chunk
    out = tmp_path / "out"
    saves = counted_saves(monkeypatch)
    s = run_lab_case(case, out)
    assert len(saves) >= 10                                   # the schedule did write them
    s0 = dict(s0, case=s["case"], case_file=s["case_file"])     # the case text differs by the key only
    _same(s0, s)
    assert not checkpoint_dir(out).exists()                   # removed once the outputs are in place
    assert (out / "delivery.h5").exists()


def test_a_checkpoint_of_another_case_or_none_is_refused(plain, tmp_path):
    case, _res, _s = plain
    ck = tmp_path / "ck"
    with pytest.raises(rs.CheckpointError, match="no checkpoint"):
        run_delivery(case, checkpoint_dir=ck, resume=True)
    with pytest.raises(rs.DeliveryStopped):
        run_delivery(case, checkpoint_dir=ck, stop_at_s=0.1)
    other = loads_lab_case(QUICK.read_text().replace("drain_s = 4.0", "drain_s = 3.9"), str(QUICK))
    with pytest.raises(rs.CheckpointError, match="another case text"):
        run_delivery(other, checkpoint_dir=ck, resume=True)
    # the same text, read when a default was different (the record of the resolved case edited)
    with h5py.File(rs.latest(ck) / "scene.h5", "r+") as f:
        rec = json.loads(f.attrs["case_resolved"])
        assert rec["delivery"]["check_every_s"] == case.delivery.check_every_s
        rec["delivery"]["check_every_s"] = 2.0 * case.delivery.check_every_s
        f.attrs["case_resolved"] = json.dumps(rec, sort_keys=True)
    with pytest.raises(rs.CheckpointError, match="a default of this code was different: delivery.check_every_s = "):
        run_delivery(case, checkpoint_dir=ck, resume=True)


@pytest.mark.parametrize("name", ["scene.h5", "engine.h5"])
def test_an_unreadable_delivery_checkpoint_is_refused_by_name(plain, tmp_path, capsys, name):
    """A delivery scene keeps one checkpoint (each save removes the older), so a damaged one
    leaves nothing to fall back on: --resume is refused naming the file (exit 2), where it was
    an h5py traceback."""
    case, _res, _s = plain
    ck = checkpoint_dir(tmp_path / "out")        # where the command line looks
    with pytest.raises(rs.DeliveryStopped):
        run_delivery(case, checkpoint_dir=ck, stop_at_s=0.1)
    bad = rs.latest(ck) / name
    bad.write_bytes(bad.read_bytes()[:1000])
    with pytest.raises(rs.CheckpointError, match=f"{name}: the checkpoint cannot be read"):
        run_delivery(case, checkpoint_dir=ck, resume=True)
    assert cli.main(["run", str(QUICK), "--out", str(tmp_path / "out"), "--resume", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "cannot be read" in err and "--force" in err and "Traceback" not in err


def test_the_command_line_stops_at_the_wall_limit_and_resumes(plain, tmp_path, capsys):
    _case, _res, s0 = plain
    out = tmp_path / "out"
    args = ["run", str(QUICK), "--out", str(out), "--quiet"]
    assert cli.main(args + ["--max-wall-min", "1e-9"]) == 4
    err = capsys.readouterr().err
    assert "stopped at the wall-time limit" in err and "--resume" in err
    assert not (out / "summary.json").exists() and rs.latest(checkpoint_dir(out)) is not None
    assert cli.main(args) == 2                                 # a run's checkpoint is not overwritten silently
    assert "holds a checkpoint of an unfinished run" in capsys.readouterr().err
    assert cli.main(args + ["--resume"]) == 0
    _same(s0, json.loads((out / "summary.json").read_text()))
    assert not checkpoint_dir(out).exists()
    assert cli.main(args + ["--resume"]) == 2                  # nothing left to resume
    assert "no checkpoint to resume from" in capsys.readouterr().err


def test_resume_and_the_wall_limit_are_refused_for_other_lab_scenes(capsys):
    pile = ROOT / "cases" / "lab" / "pile.toml"
    assert cli.main(["run", str(pile), "--resume"]) == 2
    assert "--resume is for delivery scenes" in capsys.readouterr().err
    assert cli.main(["run", str(pile), "--max-wall-min", "5"]) == 2
    assert "--max-wall-min is for delivery scenes" in capsys.readouterr().err


@pytest.mark.parametrize("value", [-1.0, 1441.0, float("nan")])
def test_a_checkpoint_interval_out_of_range_is_refused(value):
    from cases import CaseError
    text = QUICK.read_text().replace("drain_s = 4.0", f"drain_s = 4.0\ncheckpoint_every_min = {value}")
    with pytest.raises(CaseError, match="delivery.checkpoint_every_min"):
        loads_lab_case(text, str(QUICK))


def test_no_scheduled_checkpoint_at_interval_zero_but_the_stop_still_writes_one(plain, tmp_path, monkeypatch):
    case0, _res, _s = plain
    case = loads_lab_case(QUICK.read_text().replace("drain_s = 4.0", "drain_s = 4.0\ncheckpoint_every_min = 0"),
                          str(QUICK))
    ck = tmp_path / "ck"
    saves = counted_saves(monkeypatch)
    with pytest.raises(rs.DeliveryStopped):
        run_delivery(case, checkpoint_dir=ck, stop_at_s=1.0)
    assert len(saves) == 1 and len(list(ck.glob("ckpt-*"))) == 1      # the stop's only


def test_sigterm_stops_the_command_line_at_the_next_chunk_and_resumes(plain, tmp_path, capsys, monkeypatch):
    """A SIGTERM (a batch scheduler's warning before it kills a job) during the stream: the scene
    writes a checkpoint after the chunk it is in and stops with exit status 4, naming the signal;
    the handler the test runner had is back afterwards; --resume ends as the run in one go."""
    import signal
    _case, _res, s0 = plain
    out = tmp_path / "out"
    args = ["run", str(QUICK), "--out", str(out), "--quiet"]
    before = signal.getsignal(signal.SIGTERM)
    monkeypatch.setenv("BFSIM_KILL_AT", "delivery_chunk:3:TERM")   # charging.dem.atomic.fault_point
    monkeypatch.setenv("_BFSIM_KILL_SEEN", "0")   # setenv, not delenv: monkeypatch then removes the counter after the test
    assert cli.main(args) == 4
    err = capsys.readouterr().err
    assert "SIGTERM: stopping at the next checkpoint" in err and "stopped on SIGTERM at t = " in err
    assert "--resume" in err and not (out / "summary.json").exists()
    assert signal.getsignal(signal.SIGTERM) is before
    ck = rs.latest(checkpoint_dir(out))
    with h5py.File(ck / "scene.h5", "r") as f:
        assert json.loads(f.attrs["scene"])["loop"]["phase"] == "stream"
    monkeypatch.delenv("BFSIM_KILL_AT")
    assert cli.main(args + ["--resume"]) == 0
    _same(s0, json.loads((out / "summary.json").read_text()))


def test_a_second_signal_stops_at_once():
    """charging.stop_request.on_signals: the first SIGTERM or Ctrl-C only asks for a stop; the
    second SIGTERM exits with 143, the second Ctrl-C raises KeyboardInterrupt; outside the block
    the flag is clear and the old handlers are back."""
    import os
    import signal

    from charging import stop_request
    before = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)}
    with stop_request.on_signals():
        os.kill(os.getpid(), signal.SIGTERM)
        assert stop_request.requested() and stop_request.reason() == "SIGTERM"
        with pytest.raises(SystemExit) as exc:
            os.kill(os.getpid(), signal.SIGTERM)
        assert exc.value.code == 143
    assert not stop_request.requested()
    with stop_request.on_signals():
        os.kill(os.getpid(), signal.SIGINT)
        assert stop_request.reason() == "Ctrl-C"
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
    assert not stop_request.requested()
    assert {s: signal.getsignal(s) for s in before} == before
