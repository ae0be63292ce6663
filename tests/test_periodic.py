"""The periodic state: is the last cycle the state a study of the last cycle wants?"""

import json

import pytest

from cases import loads_case
from coupling import cli, periodic
from coupling.sweep import headline

from .conftest import DEMO, no_gas

NO_GAS = no_gas(DEMO.read_text())


def _run(tmp_path, cycles: int, gas: bool = False) -> dict:
    text = (DEMO.read_text() if gas else NO_GAS).replace("cycles = 10", f"cycles = {cycles}")
    case = tmp_path / f"c{cycles}.toml"
    case.write_text(text)
    return cli.run_case(loads_case(text, str(case)), tmp_path / f"out{cycles}")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("periodic")
    return {n: _run(tmp, n) for n in (10, 20, 26)}


def _last(summary):
    return summary["dumps"][-1]["surface"]["z_m"], summary["cycles"][-1]["lo_lc"], \
        summary["conservation"]["mass_in_burden_kg"]


def test_a_run_found_periodic_ends_as_a_longer_one_does(runs):
    """Checked against runs, not against the figures the measure is made of: the 20-cycle demo
    is reported periodic (from cycle 16), and a run of 26 cycles ends with its stock line,
    Lo/Lc and burden mass within the tolerances (the mass within 0.1 % of a cycle's charge);
    the 10-cycle demo is reported not periodic, and it ends measurably elsewhere."""
    k = runs[20]["periodic"]["from_cycle"]
    assert k is not None and k <= 20
    charge_kg = sum(d["mass_kg"] for d in runs[20]["dumps"] if d["cycle"] == 20)
    z, lo, m = _last(runs[20])
    z2, lo2, m2 = _last(runs[26])
    assert max(abs(a - b) for a, b in zip(z, z2)) <= periodic.TOLERANCES["stock_line_m"]
    assert max(abs(a - b) for a, b in zip(lo, lo2) if a is not None) <= periodic.TOLERANCES["lo_lc"]
    assert abs(m - m2) <= 1e-3 * charge_kg
    assert runs[10]["periodic"]["from_cycle"] is None
    z, lo, m = _last(runs[10])
    z2, lo2, m2 = _last(runs[26])
    assert max(abs(a - b) for a, b in zip(lo, lo2) if a is not None) > periodic.TOLERANCES["lo_lc"]
    assert abs(m - m2) > 1e-3 * charge_kg


def test_in_the_periodic_state_the_domain_passes_on_what_it_is_charged(runs):
    """Mass conservation: once periodic, each cycle's removal at the domain bottom equals its
    charge (bed_gain within 1e-3); before, the domain fills (the first cycles) or empties."""
    s = runs[26]
    k = s["periodic"]["from_cycle"]
    for c in s["cycles"][1:]:
        ch = c["change_from_previous"]
        charged = sum(d["mass_kg"] for d in s["dumps"] if d["cycle"] == c["cycle"])
        removed = sum(d["removed_during_wait_kg"] for d in s["dumps"] if d["cycle"] == c["cycle"])
        assert ch["bed_gain"] == pytest.approx((charged - removed) / charged, abs=1e-12)
        if c["cycle"] >= k:
            assert abs(ch["bed_gain"]) <= 1e-3
    assert s["cycles"][1]["change_from_previous"]["bed_gain"] > 0.4     # cycle 2 fills the domain


def _bed_at_cycle_ends(text: str, cycles: int) -> tuple[list, list, list]:
    """Run the case by hand: the burden's mass by material (kg) after each cycle, read from
    the layers themselves, each cycle's record, and the run's dump records."""
    from coupling.model import build_model
    from coupling.simulation import Simulation
    case = loads_case(text.replace("cycles = 10", f"cycles = {cycles}"), "bed.toml")
    sim = Simulation(build_model(case))
    assert [m.name for m in sim.state.burden.materials] == ["coke", "sinter", "mixed:coke+sinter"]
    beds = [sim.state.burden.mass_by_material()]
    while not sim.finished:
        if sim.step()["dump_in_cycle"] == len(case.program.dumps):
            beds.append(sim.state.burden.mass_by_material())
    return beds, sim.state.cycles, sim.state.dumps


def test_the_demo_bed_passes_on_more_than_its_charge_while_its_early_mixed_layers_leave():
    """Why bed_gain is negative in cycles 10-15 of the demo (docs/physics.md, "The periodic
    state").  The early cycles lay a larger mixed layer than the periodic ones (the central
    funnel is still flat, so the Kajiwara pool of L_c holds more), and the mixed layer packs
    ore into the coke's voids: more mass a cubic metre.  Once those layers reach the domain
    bottom, the removed volume carries more than a cycle's charge.  Checked against the
    burden's own mass (not the records the figure is made of), and by the prediction it makes:
    without coke collapse the gain never turns negative and the run repeats sooner."""
    beds, cycles, dumps = _bed_at_cycle_ends(NO_GAS, 22)
    mixed = [b[2] for b in beds]                      # material 2: the mixed layer
    for c in cycles[9:15]:                            # cycles 10-15
        k = c["cycle"]
        charged = sum(d["mass_kg"] for d in dumps if d["cycle"] == k)
        gain = c["change_from_previous"]["bed_gain"]
        assert gain < -1e-3
        assert (beds[k].sum() - beds[k - 1].sum()) / charged == pytest.approx(gain, abs=1e-9)
        assert mixed[k] < mixed[k - 1]                # the mixed layer is what the bed loses
        assert beds[k][0] > beds[k - 1][0]            # while it gains coke
    made = [d["mixed_layer"]["volume_m3"] for d in dumps if d["mixed_layer"]]
    assert made[1] > 2.5 * made[-1]                   # cycle 2's pool against the periodic one
    with_collapse = periodic.from_cycle(cycles, periodic.TOLERANCES)

    _, cycles_nc, _ = _bed_at_cycle_ends(NO_GAS.replace("coke_collapse = true", "coke_collapse = false"), 22)
    assert min(c["change_from_previous"]["bed_gain"] for c in cycles_nc[1:]) > -1e-12
    assert periodic.from_cycle(cycles_nc, periodic.TOLERANCES) < with_collapse


def test_the_run_says_when_its_last_cycle_is_not_yet_periodic(tmp_path, capsys):
    case = tmp_path / "c.toml"
    case.write_text(NO_GAS)
    assert cli.main(["run", str(case), "--out", str(tmp_path / "a"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "bfsim: note: the last cycle (10) does not yet repeat the one before" in err and "lo_lc 0.111" in err
    case.write_text(NO_GAS.replace("cycles = 10", "cycles = 20"))
    assert cli.main(["run", str(case), "--out", str(tmp_path / "b"), "--quiet"]) == 0
    assert "note:" not in capsys.readouterr().err
    row = headline(json.loads((tmp_path / "b" / "summary.json").read_text()))
    assert row["periodic_from_cycle"] == 16


def test_a_resumed_run_finds_the_same_periodic_state(runs, tmp_path):
    """The cycle it is periodic from is kept as cycles end, and taken again from the records
    on --resume."""
    text = NO_GAS.replace("cycles = 10", "cycles = 26")
    case = tmp_path / "c.toml"
    case.write_text(text)
    out = tmp_path / "out"
    cli.run_case(loads_case(text.replace("cycles = 26", "cycles = 18"), str(case)), out)
    resumed = cli.run_case(loads_case(text, str(case)), out, resume=True)
    assert resumed["periodic"] == runs[26]["periodic"]


def _cycle(k, lo, dp=None):
    c = {"cycle": k, "lo_lc": lo}
    if dp is not None:
        c["pressure_drop_pa"] = dp
    return c


def _dump(z, mass=10.0, removed=10.0, dem=None):
    d = {"surface": {"z_m": z}, "mass_kg": mass, "removed_during_wait_kg": removed}
    if dem is not None:
        d["dem"] = dem
    return d


def test_change_and_repeats_on_small_records():
    ch = periodic.change(_cycle(1, [1.0, None, 2.0], 100.0), _cycle(2, [1.01, 3.0, None], 100.2),
                         _dump([0.0, 0.1]), [_dump([0.0, 0.0]), _dump([0.005, 0.1], removed=9.99)])
    assert ch["stock_line_m"] == pytest.approx(0.005)
    assert ch["lo_lc"] == pytest.approx(0.01)                 # only the station both cycles have
    assert ch["bed_gain"] == pytest.approx(0.01 / 20.0)
    assert ch["pressure_drop_rel"] == pytest.approx(0.002)
    assert periodic.repeats(ch) and not periodic.repeats(None)
    assert not periodic.repeats(dict(ch, stock_line_m=0.02))
    none = periodic.change(_cycle(1, [None]), _cycle(2, [None]), _dump([0.0]), [_dump([0.0])])
    assert none["lo_lc"] is None and none["pressure_drop_rel"] is None and periodic.repeats(none)
    # the DEM path counts parcels: cumulative supplied and removed after each dump
    dem = periodic.change(_cycle(1, [1.0]), _cycle(2, [1.0]),
                          _dump([0.0], dem={"parcel_mass_supplied_kg": 100.0, "parcel_mass_removed_kg": 40.0}),
                          [_dump([0.0], removed=0.0, dem={"parcel_mass_supplied_kg": 150.0,
                                                          "parcel_mass_removed_kg": 85.0})])
    assert dem["bed_gain"] == pytest.approx((50.0 - 45.0) / 50.0)


def test_from_cycle_is_the_start_of_the_last_run_of_repeating_cycles():
    ok = {"stock_line_m": 0.0, "lo_lc": 0.0, "bed_gain": 0.0, "pressure_drop_rel": None}
    bad = dict(ok, bed_gain=0.01)
    cycles = [{"cycle": 1}] + [{"cycle": k, "change_from_previous": ch}
                               for k, ch in zip(range(2, 8), [ok, bad, ok, ok, ok, ok])]
    assert periodic.from_cycle(cycles) == 4
    assert periodic.from_cycle(cycles[:3]) is None
    assert periodic.from_cycle([{"cycle": 1}]) is None


def test_the_note_on_a_dem_run_names_the_parcels_scatter():
    ch = {"stock_line_m": 0.05, "lo_lc": None, "bed_gain": 0.0, "pressure_drop_rel": None}
    summary = {"cycles": [{"cycle": 1}, {"cycle": 2, "change_from_previous": ch}],
               "periodic": {"from_cycle": None, "tolerances": periodic.TOLERANCES}, "charging_model": "dem"}
    said = periodic.note(summary)
    assert "stock_line_m 0.05 (tolerance 0.01: output.periodic_stock_line_m)" in said and "parcels' scatter" in said
    assert "bfsim scatter results/x measures it" in periodic.note(summary, "results/x")
    assert "scatter" not in periodic.note(dict(summary, charging_model="profile"))
    assert periodic.note(dict(summary, periodic={"from_cycle": 2, "tolerances": periodic.TOLERANCES})) is None
    # bed_gain counts parcels: while none has left, the note says that no tolerance mends it
    filling = dict(summary, dumps=[{"dem": {"parcel_mass_removed_kg": 0.0}}])
    assert "no parcel has reached the domain bottom yet" in periodic.note(filling)
    leaving = dict(summary, dumps=[{"dem": {"parcel_mass_removed_kg": 12.5}}])
    assert "domain bottom" not in periodic.note(leaving) and "parcels' scatter" in periodic.note(leaving)
    # and the last cycle's standard errors of Lo/Lc, where it has them (coupling/lo_lc_error.py)
    assert "standard error" not in said
    with_se = dict(summary, cycles=[{"cycle": 1}, {"cycle": 2, "change_from_previous": ch,
                                                  "lo_lc_se": [None, 0.31, 0.2249, None]}])
    assert "standard error of Lo/Lc of 0.22-0.31 from the parcels alone" in periodic.note(with_se)
    one = dict(summary, cycles=[{"cycle": 1}, {"cycle": 2, "change_from_previous": ch, "lo_lc_se": [0.3]}])
    assert "of 0.3 from" in periodic.note(one)


def test_the_tolerances_are_the_cases(tmp_path):
    """Looser tolerances in [output] (a DEM user's scatter, say) make the demo's 10th cycle,
    whose changes are 0.022 m, 0.11 and -0.5 %, repeat the 9th (whose Lo/Lc moved 0.34)."""
    text = NO_GAS.replace("[output]\n", "[output]\nperiodic_stock_line_m = 0.03\nperiodic_lo_lc = 0.2\n"
                                         "periodic_bed_gain = 0.01\n", 1)
    case = tmp_path / "c.toml"
    case.write_text(text)
    s = cli.run_case(loads_case(text, str(case)), tmp_path / "out")
    assert s["periodic"]["from_cycle"] == 10
    assert s["periodic"]["tolerances"] == dict(periodic.TOLERANCES, stock_line_m=0.03, lo_lc=0.2, bed_gain=0.01)


def test_the_demo_has_the_cycles_line_the_tests_edit():
    """Sixteen places in the tests and benchmarks/long_run.py set the demo's cycle count with a
    plain str.replace of its 'cycles = 10' line, which would do nothing, silently, if the line
    changed (the demo's 10 cycles end on the approach to the periodic state, so someone may
    well change it): this fails first, and points at them (the benchmark asserts it too)."""
    assert DEMO.read_text().count("\ncycles = 10\n") == 1, \
        "cases/demo.toml's 'cycles = 10' line changed: update every .replace('cycles = 10', ...) in tests/ and benchmarks/"
