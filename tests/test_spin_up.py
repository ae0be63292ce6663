"""initial_burden.spin_up_cycles: a run that starts from the bed the fast path's cycles leave."""

import json

import numpy as np
import pytest

from cases import CaseError, loads_case
from coupling import cli, spin_up
from coupling.model import build_model
from coupling.simulation import Simulation

from .conftest import DEMO, ROOT, no_gas
from .helpers import dem_support, run_text as _run

NO_GAS = no_gas(DEMO.read_text())


def _text(cycles: int, spin: int = 0, base: str = NO_GAS) -> str:
    text = base.replace("cycles = 10", f"cycles = {cycles}")
    return text + (f"\n[initial_burden]\nspin_up_cycles = {spin}\n" if spin else "")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("spin")
    return {"plain": _run(tmp, "plain", _text(22)), "spun": _run(tmp, "spun", _text(6, spin=16))}


def test_a_spun_up_run_is_the_end_of_a_longer_run(runs):
    """Against a run it did not make: 16 spin-up cycles and 6 recorded give, cycle for cycle, the
    figures of cycles 17-22 of one run of 22 (the spin-up is the same fast path, so to the bit)."""
    plain, spun = runs["plain"], runs["spun"]
    assert len(spun["cycles"]) == 6 and [c["cycle"] for c in spun["cycles"]] == list(range(1, 7))
    for k in range(6):
        a, b = spun["cycles"][k], plain["cycles"][16 + k]
        assert a["lo_lc"] == b["lo_lc"] and a["o_c"] == b["o_c"]
    for a, b in zip(spun["dumps"], plain["dumps"][32:]):
        assert a["surface"]["z_m"] == b["surface"]["z_m"]
        assert a["removed_during_wait_kg"] == b["removed_during_wait_kg"]
        assert a["mixed_layer"] == b["mixed_layer"]
    assert spun["conservation"]["mass_in_burden_kg"] == plain["conservation"]["mass_in_burden_kg"]


def test_the_run_records_its_spin_up_and_starts_its_ledger_there(runs):
    """summary.json's spin_up: the plain run's own figures at cycle 16; the mass balance holds
    from the spun-up bed (removal counted from the run's first dump); the run's cycle 1 is
    measured against the spin-up's last, as the plain run's cycle 17 against its 16th, and so
    the run repeats from its cycle 1."""
    plain, spun = runs["plain"], runs["spun"]
    rec = spun["spin_up"]
    assert rec["cycles"] == 16 and rec["periodic_from_cycle"] == plain["periodic"]["from_cycle"] == 16
    assert rec["last_change_from_previous"] == plain["cycles"][15]["change_from_previous"]
    assert rec["furnace_time_s"] == pytest.approx(plain["dumps"][31]["time_s"], rel=1e-12)
    assert plain["spin_up"] is None
    assert spun["cycles"][0]["change_from_previous"] == plain["cycles"][16]["change_from_previous"]
    assert spun["periodic"]["from_cycle"] == 1
    c = spun["conservation"]
    assert c["mass_rel_error"] < 1e-12
    assert c["mass_removed_kg"] == pytest.approx(sum(d["removed_during_wait_kg"] for d in spun["dumps"]), rel=1e-12)


def test_the_spin_ups_layers_are_the_initial_bed():
    """Its layers carry dump 0, cycle 0 (the initial bed's marks), so the run's cycle 1 is its own."""
    sim = Simulation(build_model(loads_case(_text(1, spin=3), "s.toml")))
    assert len(sim.state.burden.info) > 10
    assert all(i.dump == 0 and i.cycle == 0 for i in sim.state.burden.info)
    assert not sim.state.burden.removed_mass_kg.any()


def test_a_resumed_spun_up_run_does_not_spin_up_again(tmp_path, monkeypatch):
    """Extended from 3 cycles to 5 with --resume, it ends as the 5-cycle run in one go, its
    spin-up record taken from the checkpoint (the spin-up is not run again)."""
    one_go = _run(tmp_path, "one", _text(5, spin=4))
    _run(tmp_path, "ext", _text(3, spin=4))
    monkeypatch.setattr(spin_up, "spin_up", lambda *a: pytest.fail("spun up again on --resume"))
    ext = _run(tmp_path, "ext", _text(5, spin=4), resume=True)
    assert ext["spin_up"]["cycles"] == 4 and ext["spin_up"]["furnace_time_s"] == one_go["spin_up"]["furnace_time_s"]
    assert [d["surface"]["z_m"] for d in ext["dumps"]] == [d["surface"]["z_m"] for d in one_go["dumps"]]
    assert ext["conservation"]["mass_in_burden_kg"] == one_go["conservation"]["mass_in_burden_kg"]
    s = json.loads((tmp_path / "ext" / "summary.json").read_text())
    assert s["spin_up"]["periodic_from_cycle"] == one_go["spin_up"]["periodic_from_cycle"]


def test_a_spin_up_without_a_program_is_refused():
    text = _text(1, spin=5)
    start = text.index("[[program.dumps]]")
    end = text.index("[descent]")
    no_dumps = text[:start] + "[program]\ndumps = []\n\n" + text[end:]
    with pytest.raises(CaseError) as err:
        loads_case(no_dumps, "nodumps.toml")
    assert err.value.key == "initial_burden.spin_up_cycles" and "no dumps" in str(err.value)


def test_the_dem_support_is_built_on_the_spun_up_bed():
    """The DEM's parcels are charged onto the spun-up bed: its frozen support follows that bed's
    surface (the fast path's V, not the initial flat one) and takes its layers' materials, coke
    and sinter, where the initial bed gives coke alone.  (The engine is built, not run.)"""
    quick = (ROOT / "cases" / "demo-dem-quick.toml").read_text().replace("cycles = 2", "cycles = 1")
    supports = {}
    for spin in (0, 6):
        text = quick + (f"\n[initial_burden]\nspin_up_cycles = {spin}\n" if spin else "")
        supports[spin] = s = dem_support(text, "dq.toml")
        assert np.all(s["top"] <= s["surface"] + 1e-9)    # by construction (the lattice is cut at the surface)
    assert supports[0]["relief_m"] == 0.0 and supports[0]["materials"] == {"coke"}
    assert supports[6]["relief_m"] > 0.1 and supports[6]["materials"] == {"coke", "sinter"}
    # the support's top follows the V ring by ring, within one support diameter of the surface
    assert supports[6]["rings_follow"]


def test_spin_up_lines_are_spaced_and_end_with_the_last_cycle():
    import io
    buf = io.StringIO()
    lines = spin_up.SpinUpLines("demo", every_s=10.0, file=buf)
    for k, wall in enumerate([1.0, 5.0, 11.0, 12.0, 25.0, 26.0], start=1):
        lines(k, 6, wall)
    out = buf.getvalue().splitlines()
    assert [ln.split("cycle ")[1].split(" ")[0] for ln in out] == ["3/6", "5/6", "6/6"]
    assert "to go" in out[0] and "to go" not in out[-1]


def test_check_names_the_spin_up(tmp_path, capsys):
    case = tmp_path / "s.toml"
    case.write_text(_text(6, spin=16))
    assert cli.main(["check", str(case)]) == 0
    assert "ok (2 dumps per cycle, 6 cycles, after 16 spin-up cycles on the profile path)" in capsys.readouterr().out


def test_a_spin_up_too_short_for_the_periodic_state_is_named(tmp_path, capsys):
    """3 spin-up cycles of the demo do not reach its periodic state (cycle 16): the run says so,
    naming the key; 16 do, and it says nothing of the spin-up."""
    case = tmp_path / "s.toml"
    case.write_text(_text(2, spin=3))
    assert cli.main(["run", str(case), "--out", str(tmp_path / "a"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "bfsim: note: the spin-up's 3 cycles did not reach the profile path's periodic state" in err
    assert "raise initial_burden.spin_up_cycles" in err and "bed_gain" in err
    case.write_text(_text(2, spin=16))
    assert cli.main(["run", str(case), "--out", str(tmp_path / "b"), "--quiet"]) == 0
    assert "spin-up" not in capsys.readouterr().err


def test_a_spin_up_the_profile_path_cannot_charge_is_refused_before_the_folder_is_touched(tmp_path):
    """mio-1to3-quick's program buries the chute tip in its 8th cycle on the profile path: the
    run is refused with exit 2 naming the key and that cycle, no traceback, and an existing
    output folder is left as it was (--force replaces it only once the spin-up is done)."""
    import subprocess
    import sys
    text = (ROOT / "cases" / "mio-1to3-quick.toml").read_text().replace(
        "[initial_burden]", "[initial_burden]\nspin_up_cycles = 20", 1)
    case = tmp_path / "mq.toml"
    case.write_text(text)
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("an earlier run")
    res = subprocess.run([sys.executable, "-m", "coupling.cli", "run", str(case), "--out", str(out), "--force"],
                         capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "initial_burden.spin_up_cycles = 20: the spin-up on the profile path stopped: dump 15 (cycle 8" in res.stderr
    assert [p.name for p in out.iterdir()] == ["keep.txt"]


def test_one_cycle_after_a_spin_up_says_whether_it_repeats(tmp_path, capsys):
    """The cheapest periodic study: a spin-up and one recorded cycle.  After 16 spin-up cycles the
    demo's cycle 1 repeats (periodic from cycle 1, no note); after 3 it does not, and the run
    says so of both the spin-up and the cycle."""
    case = tmp_path / "one.toml"
    case.write_text(_text(1, spin=16))
    assert cli.main(["run", str(case), "--out", str(tmp_path / "a"), "--quiet"]) == 0
    assert "note:" not in capsys.readouterr().err
    assert json.loads((tmp_path / "a" / "summary.json").read_text())["periodic"]["from_cycle"] == 1
    case.write_text(_text(1, spin=3))
    assert cli.main(["run", str(case), "--out", str(tmp_path / "b"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "the spin-up's 3 cycles did not reach" in err and "the last cycle (1) does not yet repeat" in err


def test_a_stop_during_the_spin_up_stops_at_once_and_writes_nothing(tmp_path, monkeypatch, capsys):
    """A stop request met in the spin-up ends it after the cycle under way (a long spin-up made
    SIGTERM wait for all of it), with exit 4 and no output folder: nothing is there to resume."""
    from charging import stop_request
    calls = []

    def report(cycle, cycles, wall_s):
        calls.append(cycle)
        if cycle == 2:
            stop_request.request("SIGTERM")
    monkeypatch.setattr(spin_up, "SpinUpLines", lambda name: report)
    case = tmp_path / "s.toml"
    case.write_text(_text(2, spin=500))
    try:
        assert cli.main(["run", str(case), "--out", str(tmp_path / "out")]) == 4
    finally:
        stop_request.clear()
    assert calls == [1, 2] and not (tmp_path / "out").exists()
    err = capsys.readouterr().err
    assert "stopped on SIGTERM during the spin-up (after its dump 4, cycle 2 of 500); nothing was written" in err
