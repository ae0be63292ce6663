"""Numerical extremes of the fast path: each result is right, or the input is refused clearly."""

import math

import numpy as np
import pytest

from cases import CaseError
from charging.profile import OverfillError
from coupling.model import build_model
from coupling.simulation import Simulation

from .helpers import demo_case

UNIFORM = {"rod_speed_mm_s = 2.1\n": ""}  # uniform descent: the rod reads the mean speed
NOTCHES = "notch_angles_deg = [47, 45, 43, 41, 38, 36, 33, 30, 26, 23, 3]"


def run(case):
    sim = Simulation(build_model(case))
    s = sim.run()
    assert s["conservation"]["mass_rel_error"] < 1e-9
    assert s["conservation"]["volume_rel_error"] < 1e-9
    for d in s["dumps"]:
        assert all(math.isfinite(z) for z in d["surface"]["z_m"])
    return s, sim


def run_or_refused(case):
    try:
        return run(case)
    except OverfillError as exc:
        msg = str(exc)
        assert "dump" in msg and ("throat top" in msg or "buried" in msg), msg
        return None, None


COKE_RINGS = ("{ notch = 2, revolutions = 2 }, { notch = 3, revolutions = 2 }, { notch = 4, revolutions = 2 },\n"
               "  { notch = 5, revolutions = 2 }, { notch = 6, revolutions = 2 },")
ORE_RINGS = ("{ notch = 1, revolutions = 2 }, { notch = 2, revolutions = 2 }, { notch = 3, revolutions = 2 },\n"
              "  { notch = 4, revolutions = 2 }, { notch = 5, revolutions = 2 }, { notch = 6, revolutions = 1 },\n"
              "  { notch = 7, revolutions = 1 },")


def test_notch_60_reaches_the_wall():
    case = demo_case(**{NOTCHES: "notch_angles_deg = [60, 45]", "cycles = 10": "cycles = 2",
                        COKE_RINGS: "{ notch = 1, revolutions = 2 },", ORE_RINGS: "{ notch = 2, revolutions = 4 },"})
    s, sim = run(case)
    assert min(s["dumps"][0]["landing_r_m"]) == pytest.approx(case.furnace.throat_radius_m)


def test_vertical_chute_piles_on_the_axis():
    case = demo_case(**{NOTCHES: "notch_angles_deg = [0, 45]", "cycles = 10": "cycles = 1", "mass_t = 25": "mass_t = 2",
                        COKE_RINGS: "{ notch = 1, revolutions = 2 },", ORE_RINGS: "{ notch = 2, revolutions = 2 },"},
                     **UNIFORM)
    s, sim = run(case)
    assert max(s["dumps"][0]["landing_r_m"]) < 0.05  # the centre line starts half a stream thickness off axis
    z = np.array(s["dumps"][0]["surface"]["z_m"])
    assert np.argmax(z) == 0  # the coke cone stands on the axis


def test_vertical_chute_that_buries_its_tip_is_stopped_clearly():
    case = demo_case(**{NOTCHES: "notch_angles_deg = [0, 45]", "cycles = 10": "cycles = 1",
                        COKE_RINGS: "{ notch = 1, revolutions = 2 },", ORE_RINGS: "{ notch = 2, revolutions = 2 },"})
    with pytest.raises(OverfillError, match="dump 1 .*buried"):
        Simulation(build_model(case)).run()


def test_rpm_20_and_slow_rotation():
    s20, _ = run(demo_case(**{"rpm = 8.0": "rpm = 20.0", "cycles = 10": "cycles = 2"}))
    s01, _ = run(demo_case(**{"rpm = 8.0": "rpm = 0.1", "cycles = 10": "cycles = 2"}))
    # a faster chute throws the burden further out (the tangential speed adds to the radius)
    assert np.mean(s20["dumps"][2]["landing_r_m"]) > np.mean(s01["dumps"][2]["landing_r_m"])


def test_rpm_0_refused():
    with pytest.raises(CaseError, match="rpm"):
        demo_case(**{"rpm = 8.0": "rpm = 0.0"})


def test_one_kilogram_dump():
    s, _ = run(demo_case(**{"mass_t = 25": "mass_t = 0.001", "cycles = 10": "cycles = 2"}, **UNIFORM))
    assert s["dumps"][0]["layer_volume_m3"] == pytest.approx(1.0 / 550.0, rel=1e-9)


def test_three_hundred_tonne_dumps():
    # 300 t of coke is 545 m3, more than the throat above the set point: refused before any work
    with pytest.raises(CaseError, match="overfills the throat"):
        build_model(demo_case(**{"mass_t = 25": "mass_t = 300"}, **UNIFORM))
    # 300 t of sinter (162 m3) fits the throat volume: it runs
    s, _ = run(demo_case(**{"mass_t = 120": "mass_t = 300", "cycles = 10": "cycles = 2"}, **UNIFORM))
    assert s["dumps"][1]["volume_m3"] == pytest.approx(300e3 / 1850)


def test_ring_that_overfills_at_run_time_is_stopped_clearly():
    """The load-time check compares a dump with the room above the set point; a ring that meets a bed
    already higher than that (here: a bed filled to 0.5 m under the throat top) is stopped by the model."""
    case = demo_case(**{"cycles = 10": "cycles = 1"}, **UNIFORM)
    model = build_model(case)
    burden = model.new_burden()
    burden.add_layer(np.full(len(burden.xi), case.furnace.throat_top_m - 0.5), burden.info[-1])
    room = burden.throat.area_m2 * 0.5
    mat = model.materials[model.index["sinter"]]
    top = model.charger.pile(burden, 3.0, mat, 0.999 * room)  # fits: fills the throat up to its top
    assert top.max() == pytest.approx(case.furnace.throat_top_m)
    with pytest.raises(OverfillError, match="left below the throat top"):
        model.charger.pile(burden, 3.0, mat, 1.001 * room)


def test_stock_line_at_the_throat_top_is_reported():
    """A rod at the axis lets the wall side fill up to the throat top; each such dump says so."""
    case = demo_case(**{"stockrod_radius_m = 4.6": "stockrod_radius_m = 0.3", "cycles = 10": "cycles = 4"}, **UNIFORM)
    s, _ = run(case)
    flagged = [d for d in s["dumps"] if d["warnings"]]
    assert flagged and all("throat top" in w for d in flagged for w in d["warnings"])
    assert all(max(d["surface"]["z_m"]) <= case.furnace.throat_top_m + 1e-12 for d in s["dumps"])


def repose_case(inner, outer):
    return demo_case(**{"repose_inner_deg = 37": f"repose_inner_deg = {inner}",
                        "repose_outer_deg = 30": f"repose_outer_deg = {outer}",
                        "repose_inner_deg = 34": f"repose_inner_deg = {inner}",
                        "repose_outer_deg = 28": f"repose_outer_deg = {outer}",
                        "cycles = 10": "cycles = 3"})


@pytest.mark.parametrize("inner,outer", [(5, 5), (50, 50), (5, 50), (50, 5)])
def test_repose_angles_5_and_50(inner, outer):
    s, _ = run(repose_case(inner, outer))       # all four run (mass, volume balanced; finite)
    assert len(s["dumps"]) == 6


@pytest.mark.parametrize("angle", [5, 50])
def test_the_stock_line_stands_at_the_repose_angle(angle):
    """The angles act, at both ends: after the first coke dump no slope between the output
    stations is steeper than the repose angle, and the steepest is the angle itself (both
    flanks at the same angle here; stations 0.54 m apart on one flank read it exactly)."""
    s, _ = run(repose_case(angle, angle))
    d = s["dumps"][0]["surface"]
    r, z = np.array(d["radii_m"]), np.array(d["z_m"])
    steepest = np.degrees(np.arctan(np.max(np.abs(np.diff(z) / np.diff(r)))))
    assert angle - 0.5 <= steepest <= angle + 1e-6


def test_one_hundred_cycles_without_drift():
    case = demo_case(**{"cycles = 10": "cycles = 100", "nz = 90": 'nz = 90\nmap_every = "cycle"'})
    s, sim = run(case)
    assert len(s["cycles"]) == 100
    assert s["conservation"]["mass_rel_error"] < 1e-9
    # the periodic state: the last cycles' Lo/Lc agree with each other
    a = np.array([np.nan if v is None else v for v in s["cycles"][-1]["lo_lc"]])
    b = np.array([np.nan if v is None else v for v in s["cycles"][-2]["lo_lc"]])
    np.testing.assert_allclose(a, b, rtol=1e-3)
