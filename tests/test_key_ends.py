"""Every numeric key of the fast path at the ends of its range, and just outside (cases/ends.py).

At each end a one-cycle run of cases/demo.toml (gas on) finishes with the mass balanced, a
finite stock line and finite, converged gas figures, or the case is refused before any work
by a cross-check that is listed below (REFUSED_ENDS: ends that no consistent case reaches
with the partner edits of cases/ends.py, e.g. a chute too flat for the burden to leave it).
Just outside every range the loader refuses the value naming the key and the range.  The
DEM's keys are run by docs/make_extremes_atlas.py (20 s each) and the DEM tests; here they are
built at their ends on cases/demo-dem-quick.toml and checked just outside their ranges, and
so are the lab and delivery scenes' keys (loaded at their ends).  One pair of ends is checked against physics:
the zero level of the heights is arbitrary, so throat_top_m's ends (every height moved with
it) give the base run's figures, the stock line moved by the shift.
"""

import math
import tomllib

import pytest

from cases import CaseError, loads_case
from cases.ends import is_costly, is_dem_key, numeric_keys, place, trial_values
from cases.lab_schema import CASE_CLASSES, loads_lab_case
from cases.schema import Case
from coupling.cli import run_case
from coupling.model import build_model
from coupling.simulation import Simulation
from coupling.tomlwrite import dumps

from .conftest import DEMO, ROOT

# (key, end) refused by a cross-check with the message's words: ends of a range that no
# consistent case of this furnace reaches (each message names what to change)
REFUSED_ENDS = {
    ("furnace.throat_radius_m", "low"): "over 6 throat radii wide",
    ("furnace.throat_height_m", "low"): "must lie inside the vertical throat",
    ("furnace.stockline_setpoint_m", "low"): "must lie inside the vertical throat",
    ("furnace.stockline_setpoint_m", "high"): "must lie inside the vertical throat",
    ("furnace.domain_bottom_m", "low"): "over 6 throat radii wide",
    ("furnace.domain_bottom_m", "high"): "below the stock-line set point",
    ("chute.length_m", "high"): "outside the throat",
    ("chute.pivot_height_m", "low"): "not above the stock-line set point",
    ("chute.rpm", "low"): "a chute at rest charges one spot",
    ("chute.notch_angles_deg", "high"): "burden stops on the chute",
    ("materials.coke.chute_friction", "high"): "burden stops on the chute",
    ("materials.coke.burden_friction", "high"): "burden stops on the chute",
    ("model.flight_gas_velocity_m_s", "high"): "the gas would carry it up",
    ("program.dumps[1].mass_t", "high"): "overfills the throat",
    ("program.dumps[1].rings[1].notch", "high"): "must be a notch of chute.notch_angles_deg",
    ("descent.stockrod_radius_m", "high"): "must be inside the throat",
    ("descent.rod_speed_mm_s", "low"): "burden cannot rise",
    ("descent.rod_speed_mm_s", "high"): "burden cannot rise",
    ("initial_burden.surface_m", "low"): "must lie in the vertical throat",
    ("initial_burden.surface_m", "high"): "must lie in the vertical throat",
    ("initial_burden.surface_z_m", "low"): "must lie in the vertical throat",
    ("initial_burden.surface_z_m", "high"): "must lie in the vertical throat",
    ("output.division_width_m", "high"): "no division would fit",
}


# DEM ends refused when the model is built (the parcel count; the pole a sector leaves out;
# parcels over half the throat radius)
DEM_REFUSED_ENDS = {("dem.sector_deg", "low"), ("dem.max_particles", "low"),
                    ("materials.coke.coarse_grain", "high")}
DEM_QUICK = ROOT / "cases" / "demo-dem-quick.toml"


def base() -> dict:
    raw = tomllib.loads(DEMO.read_text())
    raw["case"]["cycles"] = 1
    return raw


def trials(kind: str, dem: bool | None = False):
    out = []
    for key, spec in numeric_keys(Case):
        if dem is not None and is_dem_key(key) != dem:
            continue
        for label, k, value in trial_values(spec):
            if k == kind:
                out.append(pytest.param(key, spec, label, value, id=f"{key}:{label}"))
    return out


def edited(key, label, value, partners: bool = True) -> str:
    raw = base()
    place(raw, key, value, label, partners)
    return dumps(raw)


def check_run(s: dict) -> None:
    assert s["complete"] is not False
    assert s["conservation"]["mass_rel_error"] <= 1e-9
    assert s["conservation"]["volume_rel_error"] <= 1e-9
    for d in s["dumps"]:
        assert all(math.isfinite(z) for z in d["surface"]["z_m"])
    gas = [c for c in s["cycles"] if "pressure_drop_pa" in c]
    assert gas, "the demo solves the gas after its cycle"
    for c in gas:
        assert math.isfinite(c["pressure_drop_pa"]) and c["pressure_drop_pa"] > 0.0
        assert math.isfinite(c["centre_flow_index"]) and math.isfinite(c["wall_flow_index"])


@pytest.mark.parametrize("key, spec, label, value", trials("outside", dem=None))
def test_just_outside_every_range_is_refused_naming_key_and_range(key, spec, label, value):
    with pytest.raises(CaseError) as err:
        loads_case(edited(key, label, value, partners=False), "demo.toml")
    item = spec.item if hasattr(spec, "item") else spec
    assert err.value.key == key and item.range_text() in err.value.rule, str(err.value)


# lab and delivery ends refused by a cross-check (scene, key, end): the rule's first words;
# each names what it needs (a diameter that fits its lattice, a trough wider than the stream, ...)
LAB_REFUSED_ENDS = {
    ("pile", "material.diameter_m", "low"): "makes a base of about",
    ("pile", "material.diameter_m", "high"): "must exceed material.diameter_m",
    ("pile", "contact.k_roll_n_m", "low"): "must be >",
    ("pile", "pile.column_radius_m", "low"): "must be at least two diameters",
    ("pile", "pile.column_radius_m", "high"): "must be at least",
    ("pile", "pile.base_radius_m", "low"): "must be at least",
    ("pile", "pile.base_radius_m", "high"): "makes a base of about",
    ("pile", "pile.lattice_spacing_m", "low"): "must exceed material.diameter_m",
    ("pile", "pile.jitter_m", "high"): "must be below",
    ("pile", "pile.bin_width_m", "low"): "must be at least half a diameter",
    ("pile", "pile.flank_low", "high"): "must be below pile.flank_high",
    ("pile", "pile.flank_high", "low"): "must be below pile.flank_high",
    ("bed", "material.diameter_m", "high"): "must exceed material.diameter_m",
    ("bed", "contact.k_roll_n_m", "low"): "must be >",
    ("bed", "bed.cylinder_radius_m", "low"): "puts spheres outside the cylinder",
    ("bed", "bed.lattice_spacing_m", "low"): "must exceed material.diameter_m",
    ("bed", "bed.lattice_radius_m", "high"): "puts spheres outside the cylinder",
    ("bed", "bed.lattice_z_min_m", "low"): "must be at least a radius",
    ("bed", "bed.lattice_z_min_m", "high"): "must be above bed.lattice_z_min_m",
    ("bed", "bed.jitter_m", "high"): "must be at most",
    ("bed", "bed.lattice_z_max_m", "low"): "must be above bed.lattice_z_min_m",
    ("delivery", "material.diameters_m", "low"): "parcels, more than",
    ("delivery", "material.diameters_m", "high"): "must exceed the largest parcel's radius",
    ("delivery", "material.mass_fractions", "low"): "must sum to",
    ("delivery", "material.mass_fractions", "high"): "must sum to",
    ("delivery", "material.coarse_graining_factor", "high"): "is about",
    ("delivery", "chute.length_m", "high"): "must lie below the lowest chute tip",
    ("delivery", "chute.width_m", "low"): "puts the stream wider than the trough",
    ("delivery", "chute.width_m", "high"): "must be wider than the chute's reach",
    ("delivery", "chute.side_height_m", "low"): "must not exceed chute.side_height_m",
    ("delivery", "chute.side_height_m", "high"): "puts the spout into the chute's path",
    ("delivery", "chute.pivot_z_m", "low"): "must lie below the lowest chute tip",
    ("delivery", "chute.rib_height_m", "high"): "must not exceed chute.side_height_m",
    ("delivery", "chute.s_top_m", "low"): "puts the spout into the chute's path",
    ("delivery", "chute.s_top_m", "high"): "must be below the tip",
    ("delivery", "chute.rib_spacing_m", "low"): "must be at least the largest parcel's diameter",
    ("delivery", "chute.max_wall_step_m", "high"): "lets the chute's plates jump more than half the overlap",
    ("delivery", "charge.mass_t", "low"): "is about",
    ("delivery", "charge.angles_deg", "high"): "must be wider than the chute's reach",
    ("delivery", "charge.weight_percent", "high"): "must sum to",
    ("delivery", "charge.spout_radius_m", "low"): "must exceed the largest parcel's radius",
    ("delivery", "charge.spout_radius_m", "high"): "puts the stream wider than the trough",
    ("delivery", "charge.spout_gap_m", "low"): "puts the spout into the chute's path",
    ("delivery", "charge.spout_height_m", "low"): "must hold the largest parcel",
    ("delivery", "delivery.plane_z_m", "high"): "must lie below the lowest chute tip",
    ("delivery", "delivery.throat_radius_m", "low"): "must be wider than the chute's reach",
    ("delivery", "delivery.ring_outer_m", "high"): "must not exceed delivery.throat_radius_m",
}


LAB_SCENES = {"pile": ROOT / "cases" / "lab" / "pile.toml", "bed": ROOT / "cases" / "lab" / "bed.toml",
              "delivery": ROOT / "cases" / "tata" / "tata-d1-hybrid.toml"}


def lab_trials():
    return [pytest.param(kind, key, spec, label, value, id=f"{kind}:{key}:{label}")
            for kind, cls in CASE_CLASSES.items() for key, spec in numeric_keys(cls)
            for label, _, value in trial_values(spec)]


@pytest.mark.parametrize("scene, key, spec, label, value", lab_trials())
def test_lab_and_delivery_keys_at_their_ends_load_or_are_refused_clearly(scene, key, spec, label, value):
    """The lab and delivery scenes' keys (DEM runs: loaded here, not run): just outside the
    range refused naming key and range; at an end loaded, or refused by a cross-check."""
    path = LAB_SCENES[scene]
    raw = tomllib.loads(path.read_text())
    place(raw, key, value, label, partners=False, schema=CASE_CLASSES[scene])
    if label.startswith("just outside"):
        with pytest.raises(CaseError) as err:
            loads_lab_case(dumps(raw), str(path))
        item = spec.item if hasattr(spec, "item") else spec
        assert err.value.key == key and item.range_text() in err.value.rule, str(err.value)
        return
    end = label.split()[0]
    try:
        loads_lab_case(dumps(raw), str(path))
    except CaseError as exc:        # a cross-check: it names a key of the scene and a rule
        expected = LAB_REFUSED_ENDS.get((scene, key, end))
        assert expected is not None, f"{scene} {key} {label}: refused, not in LAB_REFUSED_ENDS: {exc}"
        assert expected in exc.rule and exc.key and str(path) in str(exc), str(exc)
        return
    assert (scene, key, end) not in LAB_REFUSED_ENDS, f"{scene} {key} {label} now loads: take it off"


@pytest.mark.parametrize("key, spec, label, value", trials("end", dem=True))
def test_dem_keys_at_their_ends_build_or_are_refused_naming_the_key(key, spec, label, value):
    """The DEM path's keys at their ends on demo-dem-quick (run for 20 s each by
    docs/make_extremes_atlas.py): the model builds, or the case is refused naming a key, its
    value and the rule (a charger's refusal names the key it is about, not a bare "dem")."""
    raw = tomllib.loads(DEM_QUICK.read_text())
    raw["case"]["cycles"] = 1
    if key == "dem.normal_stiffness_n_m":
        place(raw, "dem.contact", "linear")
    place(raw, key, value, label)
    try:
        build_model(loads_case(dumps(raw), "demo-dem-quick.toml"))
    except CaseError as exc:
        assert (key, label.split()[0]) in DEM_REFUSED_ENDS, str(exc)
        assert exc.key == key and " = '':" not in str(exc), str(exc)
        return
    assert (key, label.split()[0]) not in DEM_REFUSED_ENDS, f"{key} {label} now builds: take it off"


@pytest.mark.parametrize("key, spec, label, value", trials("end"))
def test_every_end_of_the_fast_path_runs_or_is_refused_clearly(key, spec, label, value, tmp_path):
    end = label.split()[0]
    if is_costly(key, label):
        build_model(loads_case(edited(key, label, value), "demo.toml"))   # loaded and built only
        return
    try:
        model = build_model(loads_case(edited(key, label, value), "demo.toml"))
    except (CaseError, ValueError) as exc:
        expected = REFUSED_ENDS.get((key, end))
        assert expected is not None, f"{key} {label}: refused, not listed in REFUSED_ENDS: {exc}"
        assert expected in str(exc), str(exc)
        return
    assert (key, end) not in REFUSED_ENDS, f"{key} {label} now runs: take it off REFUSED_ENDS"
    if key.startswith("output."):        # the writers read these: run as `bfsim run` does
        s = run_case(model.case, tmp_path / "out")
    else:
        s = Simulation(model).run()
    check_run(s)
    if key == "gas.max_iterations" and end == "low":
        assert not s["cycles"][-1]["gas_converged"]
        assert any("did not converge" in w for w in s["dumps"][-1]["warnings"])
    else:
        assert all(c["gas_converged"] for c in s["cycles"] if "gas_converged" in c), f"{key} {label}"


def test_the_refused_ends_are_ends_of_the_schema():
    keys = {(k, label.split()[0]) for k, spec in numeric_keys(Case) for label, kind, _ in trial_values(spec)
            if kind == "end"}
    assert set(REFUSED_ENDS) <= keys


def _figures(text: str):
    s = Simulation(build_model(loads_case(text, "demo.toml"))).run()
    c = s["cycles"][-1]
    return c["pressure_drop_pa"], c["centre_flow_index"], c["wall_flow_index"], s["dumps"][-1]["surface"]["z_m"]


@pytest.mark.parametrize("top_m", [-50.0, 50.0])
def test_the_zero_level_is_arbitrary(top_m):
    """throat_top_m at its ends with every height moved with it (cases/ends.py): the same run
    shifted, so the same pressure drop and flow indices and the stock line moved by the shift."""
    dp0, c0, w0, z0 = _figures(dumps(base()))
    dp, c, w, z = _figures(edited("furnace.throat_top_m", "", top_m))
    shift = top_m - base()["furnace"]["throat_top_m"]
    assert dp == pytest.approx(dp0, rel=1e-9) and c == pytest.approx(c0, rel=1e-9) and w == pytest.approx(w0, rel=1e-9)
    assert [a - shift for a in z] == pytest.approx(z0, abs=1e-9)



def test_a_lab_scene_too_big_to_build_is_refused_at_load():
    """Before anything is built: a bed lattice of 0.2 mm for 0.1 mm spheres (4·10⁹ grid points)
    and a pile of 0.1 mm spheres on the 0.35 m base (44 million base spheres) are refused naming
    the key, as a delivery charge of 0.1 mm parcels is (the atlas once ran into the pile's: 17 GB)."""
    bed = tomllib.loads(LAB_SCENES["bed"].read_text())
    bed["material"]["diameter_m"], bed["bed"]["lattice_spacing_m"] = 1e-4, 2e-4
    bed["bed"]["lattice_z_min_m"], bed["bed"]["jitter_m"] = 1e-4, 0.0
    with pytest.raises(CaseError, match="grid points, more than") as err:
        loads_lab_case(dumps(bed), "bed.toml")
    assert err.value.key == "bed.lattice_spacing_m"
    pile = tomllib.loads(LAB_SCENES["pile"].read_text())
    pile["material"]["diameter_m"], pile["pile"]["lattice_spacing_m"], pile["pile"]["bin_width_m"] = 1e-4, 2e-4, 1e-4
    pile["pile"]["jitter_m"] = 0.0
    with pytest.raises(CaseError, match="spheres of 0.0001 m") as err:
        loads_lab_case(dumps(pile), "pile.toml")
    assert err.value.key == "pile.base_radius_m"
