"""A long run's writers cost the same at its last dump as at its first.

Each checkpoint holds only the records made since the one before it; summary.json and the
.pvd collections, which list every dump, are rewritten on a wall-time share
(coupling/schedule.py).  Before 2026-12-24 every checkpoint held every record and both were
rewritten after every dump: O(n^2) over a run (under cProfile, 23 of 56 s at 320 dumps of the demo
went to summary.json alone).
"""

import json
import shutil

import h5py
import pytest

from cases import loads_case
from coupling import cli, restore, vtk_out
from coupling.schedule import WallShare
from coupling.writers import checkpoint_history

from .conftest import DEMO, no_gas
from .helpers import figures

CYCLES = 4
TEXT = no_gas(DEMO.read_text()).replace("cycles = 10", f"cycles = {CYCLES}")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("long")
    case = tmp / "c.toml"
    case.write_text(TEXT)
    cli.run_case(loads_case(TEXT, str(case)), tmp / "out")
    return case, tmp / "out"


def _records(cp):
    with h5py.File(cp, "r") as f:
        a = f["state"].attrs
        return {k: json.loads(a[k]) for k in a if k.endswith("_records")}


def test_a_checkpoint_holds_only_its_new_records(run_dir):
    _case, out = run_dir
    cps = sorted((out / "checkpoints").glob("dump_*.h5"))
    assert len(cps) == 2 * CYCLES
    for k, cp in enumerate(cps, 1):
        rec = _records(cp)
        assert set(rec) == {"new_dump_records", "new_cycle_records"}
        assert [d["dump"] for d in rec["new_dump_records"]] == [k]
        assert [c["cycle"] for c in rec["new_cycle_records"]] == ([k // 2] if k % 2 == 0 else [])
    summary = json.loads((out / "summary.json").read_text())
    assert checkpoint_history(out, 2 * CYCLES) == (summary["dumps"], summary["cycles"])
    assert len(checkpoint_history(out, 3)[0]) == 3 and len(checkpoint_history(out, 3)[1]) == 1


def _resume(case, out):
    cli.run_case(loads_case(case.read_text(), str(case)), out, resume=True)
    return figures(json.loads((out / "summary.json").read_text()))


def test_resume_gathers_the_records_from_every_checkpoint(run_dir, tmp_path):
    """Resumed after dump 5 (the later checkpoints gone, as after a kill), the run ends with the
    figures of the run in one go."""
    case, ref = run_dir
    out = tmp_path / "out"
    shutil.copytree(ref, out)
    for cp in sorted((out / "checkpoints").glob("dump_*.h5"))[5:]:
        cp.unlink()
    assert _resume(case, out) == figures(json.loads((ref / "summary.json").read_text()))


def test_checkpoints_of_the_old_format_resume(run_dir, tmp_path):
    """A run whose first checkpoints were written before 2026-12-24 (each with every record so
    far) and then resumed on this code has both kinds: it resumes from either."""
    case, ref = run_dir
    out = tmp_path / "out"
    shutil.copytree(ref, out)
    dumps, cycles = checkpoint_history(ref, 2 * CYCLES)
    cps = sorted((out / "checkpoints").glob("dump_*.h5"))
    for k, cp in enumerate(cps[:3], 1):
        with h5py.File(cp, "r+") as f:
            a = f["state"].attrs
            del a["new_dump_records"], a["new_cycle_records"]
            a["dump_records"] = json.dumps(dumps[:k])
            a["cycle_records"] = json.dumps([c for c in cycles if c["cycle"] <= k // 2])
    assert checkpoint_history(out, 2 * CYCLES) == (dumps, cycles)
    for cp in cps[5:]:
        cp.unlink()
    assert _resume(case, out) == figures(json.loads((ref / "summary.json").read_text()))
    for cp in cps[3:]:
        cp.unlink(missing_ok=True)
    assert _resume(case, out) == figures(json.loads((ref / "summary.json").read_text()))


def test_a_missing_checkpoint_is_refused_by_name(run_dir, tmp_path):
    case, ref = run_dir
    out = tmp_path / "out"
    shutil.copytree(ref, out)
    (out / "checkpoints" / "dump_00002.h5").unlink()
    with pytest.raises(restore.RestoreError, match="record of dump 2.*--force"):
        cli.run_case(loads_case(case.read_text(), str(case)), out, resume=True)


def test_wall_share_puts_off_a_costly_rewrite():
    now = [0.0]
    s = WallShare(share=0.02, clock=lambda: now[0])
    assert s.due()
    with s.timed():
        now[0] += 1.0             # a rewrite that took 1 s ...
    now[0] += 49.0
    assert not s.due()            # ... is due again 50 s after it ended, not before
    now[0] += 1.0
    assert s.due()
    with pytest.raises(ValueError):
        WallShare(share=0.0)


def test_a_resumed_run_lists_every_vtk_file_though_a_killed_run_put_off_its_pvd(run_dir, tmp_path):
    """A run killed (SIGKILL) before its schedule rewrote the .pvd leaves a collection short of
    its files; --resume lists them all again."""
    case, ref = run_dir
    out = tmp_path / "out"
    shutil.copytree(ref, out)
    for name in ("stocklines", "cells"):
        pvd = out / f"{name}.pvd"
        vtk_out.write_pvd(pvd, vtk_out.read_pvd(pvd)[:2])
    for cp in sorted((out / "checkpoints").glob("dump_*.h5"))[6:]:
        cp.unlink()
    _resume(case, out)
    for name in ("stocklines", "cells"):
        assert vtk_out.read_pvd(out / f"{name}.pvd") == vtk_out.read_pvd(ref / f"{name}.pvd")
        assert len(vtk_out.read_pvd(out / f"{name}.pvd")) == 2 * CYCLES


def test_a_stop_by_the_model_writes_what_the_schedule_put_off(tmp_path, monkeypatch):
    """The schedule put off every rewrite after dump 1; the model stops the run inside dump 4:
    summary.json and the collections still list dumps 1-3."""
    from coupling.simulation import Simulation
    seen = []
    monkeypatch.setattr(WallShare, "due", lambda self: not seen.append(1) and len(seen) <= 2)
    real = Simulation.charge

    def charge(self, dump, dump_no):
        if dump_no == 4:
            raise ValueError("a stop inside dump 4")
        return real(self, dump, dump_no)
    monkeypatch.setattr(Simulation, "charge", charge)
    case = tmp_path / "c.toml"
    case.write_text(TEXT)
    with pytest.raises(cli.RunStopped, match="dump 4"):
        cli.run_case(loads_case(TEXT, str(case)), tmp_path / "out")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert [d["dump"] for d in summary["dumps"]] == [1, 2, 3] and summary["complete"] is False
    assert len(vtk_out.read_pvd(tmp_path / "out" / "stocklines.pvd")) == 3


def test_the_plots_of_a_run_of_many_cycles_stay_readable(run_dir, tmp_path):
    """Lo/Lc and O/C of 60 cycles: one figure of the usual size (a colour bar for the cycles),
    where a legend of 60 entries made it taller than wide."""
    import matplotlib.image as mpimg

    from coupling.simulation import Simulation
    from coupling.writers import PlotWriter
    _case, out = run_dir
    model, state = restore.restored_run(out)
    sim = Simulation(model, [], state)
    summary = json.loads((out / "summary.json").read_text())
    summary["cycles"] = [dict(summary["cycles"][k % CYCLES], cycle=k + 1) for k in range(60)]
    PlotWriter(tmp_path).finish(sim, summary)
    for png in ("lo_lc.png", "o_c.png"):
        h, w = mpimg.imread(tmp_path / png).shape[:2]
        assert h < w, (png, h, w)


@pytest.mark.parametrize("every", ["cycle", "end"])
def test_checkpoints_once_a_cycle_or_at_the_end_hold_every_record(tmp_path, every):
    """A sweep point checkpoints once a cycle (DEM) or at its end (profile model): each
    checkpoint then holds the records of several dumps, and together they hold them all."""
    from coupling.model import build_model
    from coupling.simulation import Simulation
    from coupling.writers import CheckpointWriter
    sim = Simulation(build_model(loads_case(TEXT, "c.toml")), [CheckpointWriter(tmp_path, every)])
    sim.run()
    cps = sorted((tmp_path / "checkpoints").glob("dump_*.h5"))
    assert len(cps) == (CYCLES if every == "cycle" else 1)
    assert checkpoint_history(tmp_path, 2 * CYCLES) == (sim.state.dumps, sim.state.cycles)
    if every == "cycle":
        assert checkpoint_history(tmp_path, 4) == (sim.state.dumps[:4], sim.state.cycles[:2])


def test_a_run_that_will_fill_the_disk_is_warned_of_early(tmp_path, monkeypatch, capsys):
    """The folder's growth over the first 4 dumps, carried on to the last, against the free
    room (a disk with 1 MB free, injected): one warning, naming the folder, the need and the
    room; on a disk with room, none."""
    import collections
    import shutil as sh
    Usage = collections.namedtuple("Usage", "total used free")
    case = tmp_path / "c.toml"
    case.write_text(TEXT)
    monkeypatch.setattr(sh, "disk_usage", lambda p: Usage(10**12, 0, 10**6))
    cli.run_case(loads_case(TEXT, str(case)), tmp_path / "out")
    err = capsys.readouterr().err
    assert err.count("bfsim: warning: at the rate so far") == 1, err
    assert f"the disk of {tmp_path / 'out'} has 0.001 GB free" in err and "exit status 5" in err
    monkeypatch.setattr(sh, "disk_usage", lambda p: Usage(10**12, 0, 10**11))
    cli.run_case(loads_case(TEXT, str(case)), tmp_path / "out2")
    assert "at the rate so far" not in capsys.readouterr().err
