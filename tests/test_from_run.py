"""initial_burden.from_run: a run that starts from the bed another run left."""

import shutil

import pytest

from cases import loads_case
from coupling import cli, from_run
from coupling.tradeoff import with_keys

from .conftest import DEMO, no_gas
from .helpers import dem_support, run_text as _run

NO_GAS = no_gas(DEMO.read_text())


def _text(cycles: int, source: str = "", spin: int = 0) -> str:
    text = NO_GAS.replace("cycles = 10", f"cycles = {cycles}")
    if source or spin:
        text += "\n[initial_burden]\n" + (f'from_run = "{source}"\n' if source else "")
        text += f"spin_up_cycles = {spin}\n" if spin else ""
    return text


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """One run of 6 cycles; one of 3 (the source); the other 3 from the source's bed, and 2
    after a spin-up of 1 from it."""
    tmp = tmp_path_factory.mktemp("from_run")
    out = {"whole": _run(tmp, "whole", _text(6)), "first": _run(tmp, "first", _text(3))}
    out["rest"] = _run(tmp, "rest", _text(3, source="first"))
    out["spun"] = _run(tmp, "spun", _text(2, source="first", spin=1))
    out["tmp"] = tmp
    return out


def _same_cycles(part: dict, whole: dict, first_cycle: int) -> None:
    """``part``'s cycles are ``whole``'s from ``first_cycle`` (1-based) on, to the bit."""
    n = len(part["cycles"])
    for a, b in zip(part["cycles"], whole["cycles"][first_cycle - 1:first_cycle - 1 + n]):
        assert a["lo_lc"] == b["lo_lc"] and a["o_c"] == b["o_c"]
        assert a["change_from_previous"] == b["change_from_previous"]
    for a, b in zip(part["dumps"], whole["dumps"][2 * (first_cycle - 1):]):
        assert a["surface"]["z_m"] == b["surface"]["z_m"] and a["mixed_layer"] == b["mixed_layer"]
        assert a["removed_during_wait_kg"] == b["removed_during_wait_kg"]


def test_a_run_from_another_runs_bed_is_the_rest_of_one_run(runs):
    """Against a run it did not make: 3 cycles, then 3 from their bed, give cycles 4-6 of one run
    of 6, to the bit; the new run's cycle 1 is measured against the source's last cycle, as the
    long run's cycle 4 against its 3rd, and the bed holds what the long run's does."""
    rest, whole = runs["rest"], runs["whole"]
    assert [c["cycle"] for c in rest["cycles"]] == [1, 2, 3]
    _same_cycles(rest, whole, 4)
    assert rest["cycles"][0]["change_from_previous"] is not None
    assert rest["conservation"]["mass_in_burden_kg"] == whole["conservation"]["mass_in_burden_kg"]


def test_the_run_records_its_source_and_starts_its_ledger_there(runs):
    """summary.json's from_run names the source and its last cycle; the mass balance holds from
    the source's bed (nothing removed before the run's first dump)."""
    rest, whole, first = runs["rest"], runs["whole"], runs["first"]
    rec = rest["from_run"]
    assert rec["folder"] == str((runs["tmp"] / "first").resolve()) and rec["case"] == "demo"
    assert rec["checkpoint"] == "dump_00006.h5" and rec["dumps"] == 6 and rec["cycles"] == 3
    assert rec["furnace_time_s"] == first["time_s"] == pytest.approx(whole["dumps"][5]["time_s"], rel=1e-12)
    assert rec["periodic_from_cycle"] is None and rec["last_cycle"]["lo_lc"] == first["cycles"][-1]["lo_lc"]
    c = rest["conservation"]
    assert c["mass_rel_error"] < 1e-12
    assert c["mass_removed_kg"] == pytest.approx(sum(d["removed_during_wait_kg"] for d in rest["dumps"]), rel=1e-12)
    assert whole["from_run"] is None


def test_a_spin_up_starts_from_the_source_bed(runs):
    """from_run and spin_up_cycles together: the spin-up charges from the source's bed, so 1
    spin-up cycle and 2 recorded after 3 are cycles 5-6 of the run of 6."""
    spun = runs["spun"]
    assert spun["spin_up"]["cycles"] == 1 and spun["from_run"]["cycles"] == 3
    _same_cycles(spun, runs["whole"], 5)


def test_a_source_stopped_inside_a_cycle_gives_its_last_cycles_end(runs, tmp_path):
    """A source whose last checkpoint is inside a cycle (dump 5 of 6: cycle 3's coke) gives the
    bed at its last cycle's end (dump 4), and the run from it is the long run's cycle 3."""
    src = tmp_path / "cut"
    shutil.copytree(runs["tmp"] / "first", src)
    (src / "checkpoints" / "dump_00006.h5").unlink()
    one = _run(tmp_path, "one", _text(1, source="cut"))
    assert one["from_run"]["checkpoint"] == "dump_00004.h5" and one["from_run"]["cycles"] == 2
    _same_cycles(one, runs["whole"], 3)


def test_a_resumed_run_does_not_read_its_source_again(runs, tmp_path, monkeypatch):
    """A run from a source's bed, stopped after 2 cycles and extended to 3 with --resume, ends as
    the run of 3 made in one go, without reading the source again (it may since have changed)."""
    tmp = runs["tmp"]
    text2 = _text(2, source=str(tmp / "first"))
    _run(tmp_path, "ext", text2)
    monkeypatch.setattr(from_run, "source_bed", lambda *a: pytest.fail("read the source again on --resume"))
    ext = _run(tmp_path, "ext", text2.replace("cycles = 2", "cycles = 3"), resume=True)
    _same_cycles(ext, runs["rest"], 1)
    assert ext["from_run"] == runs["rest"]["from_run"]


def test_check_names_the_source(runs, capsys):
    case = runs["tmp"] / "rest.toml"
    assert cli.main(["check", str(case)]) == 0
    out = capsys.readouterr().out
    assert f"from the bed of run demo ({(runs['tmp'] / 'first').resolve()}) after its cycle 3 (profile)" in out


def test_a_changed_charging_property_is_taken(runs, tmp_path):
    """The materials' charging properties (repose, friction) may differ from the source's: they
    act on the new dumps only.  The run differs from the long run from its first dump on."""
    text = _text(1, source=str(runs["tmp"] / "first")).replace("repose_inner_deg = 34", "repose_inner_deg = 38")
    one = _run(tmp_path, "repose", text)
    assert one["from_run"]["cycles"] == 3
    assert one["dumps"][1]["surface"]["z_m"] != runs["whole"]["dumps"][7]["surface"]["z_m"]


BAD = {
    "missing": ("{tmp}/nowhere", {}, "is not a folder"),
    "no checkpoint": ("{tmp}/empty", {}, "holds no checkpoint"),
    "throat": ("{tmp}/first", {"furnace.throat_radius_m": 5.6}, "furnace.throat_radius_m 5.4 there, 5.6 here"),
    "nodes": ("{tmp}/first", {"model.radial_nodes": 61}, "model.radial_nodes = "),
    "density": ("{tmp}/first", {"materials.sinter.bulk_density_kg_m3": 1900},
                "holds 'sinter' with other properties (bulk_density_kg_m3 1850 there, 1900 here"),
    "mixed": ("{tmp}/first", {}, "[model.mixed_layer] or the materials it mixes"),
    "material": ("{tmp}/first", {}, "holds material 'sinter', which this case does not define"),
}


@pytest.mark.parametrize("what", sorted(BAD))
def test_a_source_the_case_cannot_take_is_refused_before_any_work(runs, tmp_path, capsys, what):
    """Exit status 2, naming the file, the key and the folder, no traceback, no output folder."""
    folder, settings, msg = BAD[what]
    folder = folder.format(tmp=runs["tmp"])
    (runs["tmp"] / "empty").mkdir(exist_ok=True)
    case = tmp_path / "c.toml"
    text = _text(1, source=folder)
    if what == "material":      # a case without the bed's sinter: the ore dump made of a new 'pellet'
        text = text.replace("[materials.sinter]", "[materials.pellet]").replace('material = "sinter"',
                                                                                'material = "pellet"')
    if what == "mixed":         # the mixed layers the bed holds are made another way
        text = text.replace("coke_collapse = true\n", "coke_collapse = true\n\n[model.mixed_layer]\nporosity = 0.30\n")
    case.write_text(with_keys(text, str(case), settings) if settings else text)
    rc = cli.main(["run", str(case), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and msg in err, err
    assert str(case) in err and "initial_burden.from_run" in err and folder in err
    assert "Traceback" not in err and not (tmp_path / "out").exists()


def test_from_run_and_a_given_bed_are_refused_together(tmp_path, capsys):
    case = tmp_path / "c.toml"
    case.write_text(_text(1, source="x").replace("[initial_burden]\n", "[initial_burden]\nsurface_m = -1.5\n"))
    assert cli.main(["check", str(case)]) == 2
    err = capsys.readouterr().err
    assert "initial_burden.surface_m" in err and "from_run gives the whole bed" in err


def test_a_sweep_takes_the_source_relative_to_the_base_case(runs, tmp_path):
    """The points' case files lie in the sweep's folder: a relative from_run of the base case is
    still the base case's folder's, and one the sweep sets is the sweep file's."""
    from coupling.sweep import load_sweep
    base_dir = tmp_path / "cases"
    base_dir.mkdir()
    shutil.copytree(runs["tmp"] / "first", base_dir / "src")
    (base_dir / "base.toml").write_text(_text(1, source="src"))
    sw = tmp_path / "s.toml"
    sw.write_text('[sweep]\nname = "s"\nbase = "cases/base.toml"\nmode = "points"\n\n'
                  '[[sweep.points]]\n"case.cycles" = 1\n\n'
                  '[[sweep.points]]\n"initial_burden.from_run" = "cases/src"\n"case.cycles" = 2\n')
    points = load_sweep(sw)["points"]
    for pt in points:
        case = loads_case(pt.case_text, str(tmp_path / "elsewhere" / "case.toml"))
        assert from_run.folder(case) == (base_dir / "src").resolve()


def test_a_dem_run_from_a_profile_runs_bed_builds_its_support_on_it(tmp_path):
    """A DEM run from a profile run's bed charges its parcels onto that bed: the frozen support
    follows the source's V-shaped surface and takes its layers' coke and sinter (the initial
    bed of demo-dem-quick is flat coke).  (The engine is built, not run.)"""
    from .conftest import ROOT
    quick = (ROOT / "cases" / "demo-dem-quick.toml").read_text().replace("cycles = 2", "cycles = 1")
    profile = quick.replace('charging = "dem"', 'charging = "profile"').replace("cycles = 1", "cycles = 6")
    assert profile != quick
    _run(tmp_path, "src", profile)
    s = dem_support(quick + '\n[initial_burden]\nfrom_run = "src"\n', str(tmp_path / "dq.toml"))
    assert s["state"].from_run["cycles"] == 6 and s["relief_m"] > 0.1 and s["materials"] == {"coke", "sinter"}
    assert s["rings_follow"]


def test_a_changed_program_reaches_the_same_periodic_state_from_either_bed(tmp_path):
    """The periodic state is the program's, not the start's: the ore dump cut from 120 to 108 t,
    run from the old program's periodic bed (16 cycles) and from the initial burden, ends both
    ways in the same stock line and Lo/Lc to rounding (measured: the from-run start repeats
    from its cycle 10, the fresh one from 13: docs/physics.md)."""
    def text(cycles, ore_t=120, source=""):
        t = _text(cycles, source=source).replace("mass_t = 120", f"mass_t = {ore_t}")
        return t.replace("[output]\n", "[output]\nvtk = false\nplots = false\n", 1)
    _run(tmp_path, "old", text(16))
    fresh, moved = _run(tmp_path, "fresh", text(16, 108)), _run(tmp_path, "moved", text(16, 108, "old"))
    assert fresh["periodic"]["from_cycle"] == 13 and moved["periodic"]["from_cycle"] == 10
    za, zb = fresh["dumps"][-1]["surface"]["z_m"], moved["dumps"][-1]["surface"]["z_m"]
    assert max(abs(a - b) for a, b in zip(za, zb)) < 1e-6
    la, lb = fresh["cycles"][-1]["lo_lc"], moved["cycles"][-1]["lo_lc"]
    assert max(abs(a - b) for a, b in zip(la, lb) if a is not None) < 1e-6
    assert moved["cycles"][0]["change_from_previous"]["stock_line_m"] > 0.1    # the step from the old state
    # the source's periodic cycle, from its summary.json and, without one, from its checkpoints
    assert moved["from_run"]["periodic_from_cycle"] == 16
    (tmp_path / "old" / "summary.json").unlink()
    from coupling.model import build_model
    case = loads_case(text(1, 108, "old"), str(tmp_path / "again.toml"))
    assert from_run.source_bed(build_model(case))[1] == moved["from_run"]


def test_a_tradeoffs_rungs_take_the_source_relative_to_the_scene(tmp_path):
    """A trade-off writes each rung's case file in its own folder: the scene's relative from_run
    is made absolute against the scene's folder first; a scene without one keeps its text."""
    from coupling.tradeoff import base_text
    scene = tmp_path / "cases" / "scene.toml"
    scene.parent.mkdir()
    scene.write_text(_text(1, source="../runs/src"))
    case = loads_case(base_text(scene), str(tmp_path / "elsewhere" / "rungs" / "r1" / "case.toml"))
    assert from_run.folder(case) == (tmp_path / "runs" / "src").resolve()
    scene.write_text(_text(1))
    assert base_text(scene) == _text(1)


def test_a_damaged_checkpoint_is_passed_over(runs, tmp_path, capsys):
    """A source whose newest checkpoint is cut short gives the bed at the last cycle's end before
    it; one whose every checkpoint is damaged is refused (exit 2, nothing written)."""
    src = tmp_path / "cut"
    shutil.copytree(runs["tmp"] / "first", src)
    cps = sorted((src / "checkpoints").glob("dump_*.h5"))
    cps[-1].write_bytes(cps[-1].read_bytes()[:2000])
    one = _run(tmp_path, "one", _text(1, source="cut"))
    assert one["from_run"]["checkpoint"] == "dump_00004.h5"
    _same_cycles(one, runs["whole"], 3)
    for cp in cps:
        cp.write_bytes(b"not hdf5")
    case = tmp_path / "c.toml"
    case.write_text(_text(1, source=str(src)))
    assert cli.main(["run", str(case), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert "no checkpoint in" in capsys.readouterr().err and not (tmp_path / "out").exists()


def test_with_the_gas_solve_the_run_from_a_bed_is_the_rest_of_one_run_too(tmp_path):
    """The gas solve starts from the bed alone: 2 cycles with gas, then 1 from their bed, give
    cycle 3 of one run of 3 to the bit, its pressure drop and flow indices, and its change of
    pressure drop from the cycle before (measured against the source's last cycle)."""
    def text(cycles, source=""):
        t = DEMO.read_text().replace("cycles = 10", f"cycles = {cycles}")
        t = t.replace("[output]\n", "[output]\nvtk = false\nplots = false\n", 1)
        return t + (f'\n[initial_burden]\nfrom_run = "{source}"\n' if source else "")
    whole = _run(tmp_path, "whole", text(3))
    _run(tmp_path, "two", text(2))
    one = _run(tmp_path, "one", text(1, "two"))
    a, b = one["cycles"][0], whole["cycles"][2]
    for k in ("pressure_drop_pa", "centre_flow_index", "wall_flow_index", "lo_lc", "change_from_previous"):
        assert a[k] == b[k], k
    assert a["change_from_previous"]["pressure_drop_rel"] > 0.0


def test_a_run_with_other_stations_has_no_first_change(runs, tmp_path):
    """Lo/Lc at 21 stations cannot be compared with the source's 11: the run's cycle 1 has no
    change from the one before (not a made-up one), and its cycle 2 has."""
    text = _text(2, source=str(runs["tmp"] / "first")).replace("radial_stations = 11", "radial_stations = 21")
    assert "radial_stations = 21" in text
    two = _run(tmp_path, "stations", text)
    assert "last_cycle" not in two["from_run"]
    assert two["cycles"][0].get("change_from_previous") is None and two["cycles"][1]["change_from_previous"]
