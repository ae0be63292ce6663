"""Outputs of a run, and restart after a kill at any point."""

import json
import os
import subprocess
import sys

import h5py
import numpy as np
import pytest
import pyvista as pv

from .conftest import DEMO, ROOT, no_gas
from .helpers import figures

SHORT = DEMO.read_text().replace("cycles = 10", "cycles = 3")  # with its gas solve: the full output


def bfsim(args, env_extra=None, cwd=None):
    env = dict(os.environ, FIPY_SOLVERS="scipy", PYTHONPATH=str(ROOT))
    env.pop("BFSIM_KILL_AT", None)
    env.update(env_extra or {})
    return subprocess.run([sys.executable, "-m", "coupling.cli", *args], capture_output=True, text=True,
                          env=env, cwd=cwd or ROOT, timeout=300)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ref")
    case = tmp / "short.toml"
    case.write_text(SHORT)
    res = bfsim(["run", str(case), "--out", str(tmp / "out"), "--quiet"])
    assert res.returncode == 0, res.stderr
    return case, tmp / "out"


def test_outputs_are_complete_and_readable(reference):
    case, out = reference
    for name in ("summary.json", "run.h5", "cells.pvd", "stocklines.pvd", "section.png", "stock_lines.png",
                 "lo_lc.png", "o_c.png", "periodic.png"):
        assert (out / name).stat().st_size > 0, name
    assert not (out / "d_norm.png").exists() and not (out / "d_norm_coke.png").exists()   # one size everywhere
    s = json.loads((out / "summary.json").read_text())
    for key in ("case", "seed", "version", "radii_m", "dumps", "cycles", "conservation"):
        assert key in s
    assert len(s["dumps"]) == 6 and len(s["cycles"]) == 3
    d = s["dumps"][0]
    for key in ("cycle", "dump", "material", "mass_kg", "volume_m3", "layer_volume_m3", "wall_s", "surface"):
        assert key in d
    assert set(d["surface"]) == {"radii_m", "z_m", "filled_below_m"} and d["surface"]["filled_below_m"] == 0.0
    for key in ("cycle", "lo_lc", "o_c", "wall_s"):
        assert key in s["cycles"][0]
    assert s["conservation"]["mass_rel_error"] < 1e-12
    # every VTK file opens, and the .pvd lists one entry per dump with increasing furnace time
    vtk_files = sorted((out / "vtk").iterdir())
    assert len(vtk_files) == 12
    for f in vtk_files:
        mesh = pv.read(f)
        assert mesh.n_cells > 0
    cells = pv.read(out / "vtk" / "cells_00006.vtu")
    for name in ("porosity", "sauter_diameter_m", "shape_factor", "ore_fraction", "material"):
        assert name in cells.cell_data
        assert np.all(np.isfinite(cells.cell_data[name]))
    times = pv.get_reader(out / "cells.pvd").time_values
    assert len(times) == 6 and np.all(np.diff(times) > 0)
    with h5py.File(out / "run.h5") as f:
        assert f.attrs["seed"] == 1 and "case_text" in f.attrs and "case_resolved" in f.attrs and "code_version" in f.attrs
        assert len(f["dumps"]) == 6 and len(f["cycles"]) == 3
        def check_units(name, obj):
            if isinstance(obj, h5py.Dataset):
                assert "units" in obj.attrs, name
        f.visititems(check_units)


def test_pvd_collections_open_with_a_relative_output_folder(tmp_path):
    """The .pvd names its pieces relative to itself, whatever folder the run was started in."""
    (tmp_path / "c.toml").write_text(no_gas(SHORT).replace("cycles = 3", "cycles = 1"))
    res = bfsim(["run", "c.toml", "--out", "results/rel", "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    for name in ("cells.pvd", "stocklines.pvd"):
        reader = pv.get_reader(tmp_path / "results" / "rel" / name)
        assert len(reader.time_values) == 2
        mesh = pv.read(tmp_path / "results" / "rel" / name)
        assert mesh.n_blocks >= 1


def test_refuses_to_overwrite_without_force(reference):
    case, out = reference
    res = bfsim(["run", str(case), "--out", str(out), "--quiet"])
    assert res.returncode == 2 and "--resume" in res.stderr and "Traceback" not in res.stderr


@pytest.mark.parametrize("kill_at", ["after_checkpoint:2", "before_rename:4", "after_checkpoint:6"])
def test_killed_run_resumes_to_the_same_figures(reference, tmp_path, kill_at):
    case, ref_out = reference
    out = tmp_path / "out"
    killed = bfsim(["run", str(case), "--out", str(out), "--quiet"], {"BFSIM_KILL_AT": kill_at})
    assert killed.returncode == -9, killed.stderr
    resumed = bfsim(["run", str(case), "--out", str(out), "--quiet", "--resume"])
    assert resumed.returncode == 0, resumed.stderr
    assert "resuming" in resumed.stderr
    a = figures(json.loads((ref_out / "summary.json").read_text()))
    b = figures(json.loads((out / "summary.json").read_text()))
    assert a == b
    assert not list(out.rglob(".*.tmp*")), "temporary files left behind"


def test_sigterm_stops_after_the_dump_and_resumes_to_the_same_figures(reference, tmp_path):
    """A SIGTERM while dump 2's checkpoint is written (a batch scheduler's warning): the run stops
    after that dump with exit status 4, naming the signal; the summary says it is not complete;
    --resume ends with the figures of the run in one go."""
    case, ref_out = reference
    out = tmp_path / "out"
    stop = bfsim(["run", str(case), "--out", str(out), "--quiet"], {"BFSIM_KILL_AT": "after_checkpoint:2:TERM"})
    assert stop.returncode == 4, stop.stderr
    assert "stopped on SIGTERM after dump 2 of 6" in stop.stderr and "--resume" in stop.stderr
    assert "Traceback" not in stop.stderr
    part = json.loads((out / "summary.json").read_text())
    assert part["complete"] is False and len(part["dumps"]) == 2
    resumed = bfsim(["run", str(case), "--out", str(out), "--quiet", "--resume"])
    assert resumed.returncode == 0, resumed.stderr
    assert figures(json.loads((ref_out / "summary.json").read_text())) == figures(
        json.loads((out / "summary.json").read_text()))


def test_resume_refuses_a_different_case(reference, tmp_path):
    case, ref_out = reference
    other = tmp_path / "other.toml"
    other.write_text(SHORT.replace("mass_t = 25", "mass_t = 26"))
    res = bfsim(["run", str(other), "--out", str(ref_out), "--quiet", "--resume"])
    assert res.returncode == 2 and "different case" in res.stderr
    assert "program.dumps = " in res.stderr and "Traceback" not in res.stderr   # it names the key


def _with_recorded(ref_out, tmp_path, edit):
    """A copy of the finished reference run whose checkpoints' record of the resolved case is
    changed by ``edit`` (a function of the flat JSON dict; None: remove the record)."""
    import shutil
    out = tmp_path / "out"
    shutil.copytree(ref_out, out)
    for cp in (out / "checkpoints").glob("*.h5"):
        with h5py.File(cp, "r+") as f:
            rec = json.loads(f.attrs["case_resolved"])
            if edit is None:
                del f.attrs["case_resolved"]
            else:
                edit(rec)
                f.attrs["case_resolved"] = json.dumps(rec, sort_keys=True)
    return out


def test_resume_refuses_a_run_made_under_another_default(reference, tmp_path):
    """The checkpoint records the case as the code read it, defaults filled in.  A run made
    when a default was different (here: the sector stream, whose default changed on
    2026-12-24) is refused with exit 2 although its case file is unchanged, naming the key and
    both values; written into the case file, the run's value lets it continue."""
    case, ref_out = reference
    out = _with_recorded(ref_out, tmp_path, lambda rec: rec["dem"].update(sector_stream="spread"))
    res = bfsim(["run", str(case), "--out", str(out), "--quiet", "--resume"])
    assert res.returncode == 2, res.stderr
    assert "a default of this code was different" in res.stderr and "Traceback" not in res.stderr
    assert 'dem.sector_stream = "spread" there, "gated" here' in res.stderr
    pinned = tmp_path / "pinned.toml"
    pinned.write_text(SHORT + '\n[dem]\nsector_stream = "spread"\n')
    ok = bfsim(["run", str(pinned), "--out", str(out), "--quiet", "--resume"])
    assert ok.returncode == 0, ok.stderr


def test_a_run_made_before_a_key_was_added_resumes(reference, tmp_path):
    """A key added since (cases.loader.ADDED_KEYS: the periodic tolerances, the spin-up) is
    missing from an older run's record; the run ran as its default, and resumes (it was
    refused, "a default of this code was different", from the day the periodic tolerances
    came).  A missing key that is not listed is still refused, naming it."""
    from cases.loader import ADDED_KEYS
    case, ref_out = reference

    def older(rec):
        for k in ADDED_KEYS:
            if k.startswith("materials.*."):
                for mat in rec["materials"].values():
                    del mat[k.split(".", 2)[2]]
            else:
                table, key = k.split(".")
                del rec[table][key]
    out = _with_recorded(ref_out, tmp_path / "a", older)
    longer = tmp_path / "longer.toml"
    longer.write_text(SHORT.replace("cycles = 3", "cycles = 4"))
    res = bfsim(["run", str(longer), "--out", str(out), "--quiet", "--resume"])
    assert res.returncode == 0, res.stderr
    assert len(json.loads((out / "summary.json").read_text())["cycles"]) == 4
    out = _with_recorded(ref_out, tmp_path / "b", lambda rec: rec["grid"].pop("map_every"))
    res = bfsim(["run", str(longer), "--out", str(out), "--quiet", "--resume"])
    assert res.returncode == 2 and "grid.map_every = (none) there" in res.stderr, res.stderr


def test_every_key_added_since_checkpoints_recorded_the_case_is_listed():
    """A key added to the schema after 5a8bd00 is missing from the record of a run made before
    it, so that run's --resume is refused unless the key is in cases.loader.ADDED_KEYS (at a
    default that reproduces the code before it).  Against the shipped cases' keys at 5a8bd00
    (tests/data): a new key must be listed there, or this test names it."""
    import re
    from cases import load_case
    from cases.loader import ADDED_KEYS, flat_keys, resolved_json

    def general(keys):
        return {re.sub(r"^materials\.[^.]+\.", "materials.*.", k) for k in keys}
    then = json.loads((ROOT / "tests" / "data" / "resolved_keys_5a8bd00.json").read_text())["keys"]
    now = set()
    for f in sorted((ROOT / "cases").glob("*.toml")):
        now |= set(flat_keys(resolved_json(load_case(f))))
    added = general(now) - general(then)
    assert added == general(ADDED_KEYS), f"keys added since 5a8bd00 and not in ADDED_KEYS: {sorted(added - set(ADDED_KEYS))}"


def test_restored_run_builds_the_case_the_run_was_made_with(reference, tmp_path):
    """The analysis scripts' `restored_run` pins a changed default to the checkpoint's record
    (here the sector stream and the overlap guard, neither in the file); without the record
    it reads the text with today's defaults."""
    from coupling.restore import restored_run
    _case, ref_out = reference

    def edit(rec):
        rec["dem"].update(sector_stream="spread", overlap_guard=0.6)
    model, state = restored_run(_with_recorded(ref_out, tmp_path / "a", edit))
    assert (model.case.dem.sector_stream, model.case.dem.overlap_guard) == ("spread", 0.6)
    assert model.case.case.cycles == 3 and state is not None
    today, _ = restored_run(_with_recorded(ref_out, tmp_path / "b", None))
    assert today.case.dem.sector_stream == "gated" and today.case.dem.overlap_guard != 0.6


def test_resume_reads_an_old_checkpoint_by_its_text(reference, tmp_path):
    """A checkpoint written before the resolved record existed is compared by its case text,
    parsed with today's defaults: the same file resumes, another is refused."""
    case, ref_out = reference
    out = _with_recorded(ref_out, tmp_path, None)
    longer = tmp_path / "longer.toml"
    longer.write_text(SHORT.replace("cycles = 3", "cycles = 4"))
    assert bfsim(["run", str(longer), "--out", str(out), "--quiet", "--resume"]).returncode == 0
    other = tmp_path / "other.toml"
    other.write_text(SHORT.replace("mass_t = 25", "mass_t = 26"))
    res = bfsim(["run", str(other), "--out", str(out), "--quiet", "--resume"])
    assert res.returncode == 2 and "different case" in res.stderr


def test_resume_extends_a_finished_run(reference, tmp_path):
    case, ref_out = reference
    import shutil
    out = tmp_path / "out"
    shutil.copytree(ref_out, out)
    longer = tmp_path / "short.toml"
    longer.write_text(SHORT.replace("cycles = 3", "cycles = 4"))
    res = bfsim(["run", str(longer), "--out", str(out), "--quiet", "--resume"])
    assert res.returncode == 0, res.stderr
    s = json.loads((out / "summary.json").read_text())
    assert len(s["cycles"]) == 4 and s["complete"]


@pytest.mark.parametrize("damage", ["truncated", "empty"])
def test_an_unreadable_checkpoint_is_passed_over_on_resume(reference, tmp_path, damage):
    """A checkpoint cut short (a copy that stopped, a damaged disk: our own writes are atomic)
    used to end --resume in an h5py traceback.  The run now warns, resumes from the checkpoint
    before it, writes the rest again, and ends with the figures of the run in one go."""
    import shutil
    case, ref_out = reference
    out = tmp_path / "out"
    shutil.copytree(ref_out, out)
    bad = out / "checkpoints" / "dump_00004.h5"
    bad.write_bytes(bad.read_bytes()[:2000] if damage == "truncated" else b"")
    res = bfsim(["run", str(case), "--out", str(out), "--quiet", "--resume"])
    assert res.returncode == 0, res.stderr
    assert f"{bad} cannot be read" in res.stderr and "resuming demo after dump 3" in res.stderr
    assert "Traceback" not in res.stderr
    assert figures(json.loads((ref_out / "summary.json").read_text())) == \
        figures(json.loads((out / "summary.json").read_text()))
    with h5py.File(bad) as f:                       # written again, whole
        assert json.loads(f.attrs["record"])["dump"] == 4


def test_no_readable_checkpoint_is_refused_on_resume(reference, tmp_path):
    import shutil
    case, ref_out = reference
    out = tmp_path / "out"
    shutil.copytree(ref_out, out)
    (out / "checkpoints" / "dump_00001.h5").write_bytes(b"")
    res = bfsim(["run", str(case), "--out", str(out), "--quiet", "--resume"])
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "no checkpoint there can be read (dump_00001.h5:" in res.stderr and "--force" in res.stderr


def _h5(path, **attrs):
    with h5py.File(path, "w") as f:
        f.attrs.update(attrs)
        f["x"] = np.arange(3.0)


def test_resumable_checkpoint_needs_the_ones_before_it_and_its_dem_state(tmp_path):
    """The selection rule on small files: the newest checkpoint whose predecessors all read
    (run.h5 is consolidated from them) and, for a DEM run, whose DEM state reads too."""
    from coupling.writers import resumable_checkpoint
    ck = tmp_path / "checkpoints"
    ck.mkdir()
    for n in (1, 2, 3):
        _h5(ck / f"dump_{n:05d}.h5")
        _h5(ck / f"dem_{n:05d}.h5")
    assert resumable_checkpoint(tmp_path, dem=True) == (ck / "dump_00003.h5", [])
    (ck / "dem_00003.h5").write_bytes(b"junk")
    cp, skipped = resumable_checkpoint(tmp_path, dem=True)
    assert cp == ck / "dump_00002.h5" and [p for p, _ in skipped] == [ck / "dem_00003.h5"]
    assert resumable_checkpoint(tmp_path, dem=False)[0] == ck / "dump_00003.h5"   # no DEM state needed
    (ck / "dem_00002.h5").write_bytes(b"")
    cp, skipped = resumable_checkpoint(tmp_path, dem=True)
    assert cp == ck / "dump_00001.h5" and [p for p, _ in skipped] == [ck / "dem_00003.h5", ck / "dem_00002.h5"]
    (ck / "dem_00001.h5").unlink()          # before the engine started there is no DEM state: none needed
    assert resumable_checkpoint(tmp_path, dem=True)[0] == ck / "dump_00001.h5"
    (ck / "dump_00002.h5").write_bytes(b"")                 # a broken one hides the later good ones
    assert resumable_checkpoint(tmp_path, dem=False)[0] == ck / "dump_00001.h5"


def test_unreadable_h5_says_why(tmp_path):
    """A whole file reads; one cut in half (its datasets past the cut) or a missing one does not.
    (Raw data damaged in place, not cut, cannot be told from data: the files carry no checksums.)"""
    from charging.dem.atomic import unreadable_h5
    good = tmp_path / "g.h5"
    with h5py.File(good, "w") as f:
        f["big"] = np.arange(200_000.0)
    assert unreadable_h5(good) is None
    data = good.read_bytes()
    cut = tmp_path / "c.h5"
    cut.write_bytes(data[: len(data) // 2])
    assert unreadable_h5(cut) is not None and unreadable_h5(tmp_path / "none.h5").startswith("FileNotFoundError")


def test_an_unreadable_in_dump_checkpoint_is_dropped_with_a_warning(tmp_path):
    from types import SimpleNamespace

    from coupling.writers import drop_unreadable_mid
    eng, ch = tmp_path / "dem_mid_engine.h5", tmp_path / "dem_mid_charger.h5"
    _h5(eng)
    _h5(ch)
    charger = SimpleNamespace(mid_paths=lambda: (eng, ch))
    assert drop_unreadable_mid(charger) is None and eng.exists() and ch.exists()
    ch.write_bytes(b"")
    said = drop_unreadable_mid(charger)
    assert not eng.exists() and not ch.exists()
    assert f"{ch} cannot be read" in said and "starts again from its beginning" in said


def _fail_rename(monkeypatch, name: str, exc: OSError):
    """os.replace raises ``exc`` when it would put ``name`` into place (a full disk, a refused
    permission: injected, since root here ignores mode bits)."""
    real = os.replace

    def failing(src, dst, *a, **kw):
        if str(dst).endswith(name):
            raise exc
        return real(src, dst, *a, **kw)
    monkeypatch.setattr(os, "replace", failing)
    return real


def test_a_full_disk_stops_the_run_with_its_words_and_resume_goes_on(reference, tmp_path, monkeypatch, capsys):
    """ENOSPC while dump 3's checkpoint is renamed into place: exit 5, the file and the reason
    named, no traceback, no temporary file left; --resume (the disk freed) ends with the
    figures of the run in one go.  (Written 2026-12-24 with the exit status, lost in a
    refactoring the same day, restored.)"""
    import errno

    from coupling import cli
    case, ref_out = reference
    out = tmp_path / "out"
    target = out / "checkpoints" / "dump_00003.h5"
    real = _fail_rename(monkeypatch, target.name, OSError(errno.ENOSPC, "No space left on device", str(target)))
    assert cli.main(["run", str(case), "--out", str(out), "--quiet"]) == 5
    err = capsys.readouterr().err
    assert f"cannot write {target}: No space left on device" in err
    assert "--resume" in err and "Traceback" not in err
    assert not list(out.rglob(".*.tmp*")) and not target.exists()
    monkeypatch.setattr(os, "replace", real)
    assert cli.main(["run", str(case), "--out", str(out), "--quiet", "--resume"]) == 0
    assert figures(json.loads((ref_out / "summary.json").read_text())) == \
        figures(json.loads((out / "summary.json").read_text()))


def test_a_permission_refused_during_the_run_names_the_file_not_a_write(reference, tmp_path, monkeypatch, capsys):
    """EACCES may be met reading as well as writing: exit 5, 'access refused to FILE', with
    the fix, and no claim that a write failed."""
    import errno

    from coupling import cli
    case, _ref_out = reference
    out = tmp_path / "out"
    target = out / "checkpoints" / "dump_00002.h5"
    _fail_rename(monkeypatch, target.name, PermissionError(errno.EACCES, "Permission denied", str(target)))
    assert cli.main(["run", str(case), "--out", str(out), "--quiet"]) == 5
    err = capsys.readouterr().err
    assert f"access refused to {target}: Permission denied" in err
    assert "fix the permissions" in err and "cannot write" not in err and "Traceback" not in err
