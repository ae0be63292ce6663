"""The literature scenes mio-1to3 (seed 002) and yu-1to10 (seed 001 §4.3.2), their new keys and figures.

* the quick mio variant runs end to end and writes seven finite O/C and d_norm divisions;
* the divisions hold the charged mass to 1e-9 (DEM: the parcels; profile path: exact integration of the layers);
* the size drift keeps every class's mass and releases fines first (against SizeClasses);
* the per-parcel rolling coefficients lie in their range and are drawn only for area_torque;
* the division binning against a plain loop;
* the new keys are refused at exit 2, key named, just outside their ranges and accepted at them;
* the shipped case files pass `bfsim check`.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from cases import loads_case
from charging.dem.insertion import SizeClasses
from charging.dem_setup import drift_fractions, drift_order, rolling_alphas
from coupling import cli, divisions, restore
from coupling.model import build_model
from coupling.simulation import Simulation

from .conftest import ROOT

MIO = ROOT / "cases" / "mio-1to3.toml"
QUICK = ROOT / "cases" / "mio-1to3-quick.toml"
YU = ROOT / "cases" / "yu-1to10.toml"
DEMO = ROOT / "cases" / "demo.toml"


@pytest.fixture(scope="module")
def quick_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("mio") / "out"
    assert cli.main(["run", str(QUICK), "--out", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def quick_run(quick_dir):
    return json.loads((quick_dir / "summary.json").read_text())


def test_resurface_reproduces_a_batch_run_made_with_the_axis_spheres_held(quick_dir, quick_run):
    """docs/resurface.py takes every dump's surface again from its checkpoint: on a run made
    with the current code (the support's axis spheres already held) it gives the summary's
    surfaces (docs/cases.md uses it to correct the mio-1to3 run made before)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("resurface", ROOT / "docs" / "resurface.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    rows = mod.resurface(quick_dir)
    assert len(rows) == len(quick_run["dumps"]) == 2
    for row in rows:
        np.testing.assert_allclose(row["z_m_axis_held"], row["z_m_as_run"], atol=1.5e-3)   # rounded to mm


def test_axis_parcels_lists_the_charged_parcels_near_the_axis_highest_first(quick_dir):
    """docs/resurface.py --axis (docs/cases.md: the mio-1to3 surface at the axis): per dump the
    charged parcels within r_max of the axis, against a plain filter of the checkpoint's
    parcels; none of the support's spheres among them."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("resurface", ROOT / "docs" / "resurface.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    rows = mod.axis_parcels(quick_dir, r_max_m=0.3)
    assert [r["dump"] for r in rows] == [1, 2]
    model, _state = restore.restored_run(quick_dir, sorted((quick_dir / "checkpoints").glob("dump_*.h5"))[-1])
    p = model.charger.all_particles()
    r = np.hypot(p.position_m[:, 0], p.position_m[:, 1])
    want = sorted((round(float(z), 3) for z, rr, d in zip(p.position_m[:, 2] + p.radius_m, r, p.dump_id)
                   if rr < 0.3 and d > 0), reverse=True)
    got = [c["top_z_m"] for c in rows[-1]["charged"]]
    assert got == want and len(got) > 0
    assert all(c["r_m"] < 0.3 and c["dump"] >= 1 for c in rows[-1]["charged"])


def test_quick_mio_writes_seven_finite_divisions(quick_run):
    last = quick_run["dumps"][-1]
    assert last["material"] == "sinter" and last["division_source"] == "parcels"
    assert np.allclose(last["division_edges_m"], 0.262 * np.arange(8))
    for key in ("o_c_divisions", "d_norm_divisions"):
        vals = last[key]
        assert len(vals) == 7 and all(v is not None and math.isfinite(v) and v > 0.0 for v in vals), (key, vals)
    # d_norm is normalised by its mean over the divisions
    assert np.mean(last["d_norm_divisions"]) == pytest.approx(1.0, rel=1e-12)
    # after the coke dump: no ore yet, so O/C is 0 wherever there is coke
    first = quick_run["dumps"][0]
    assert all(v in (None, 0.0) for v in first["o_c_divisions"])


def test_division_mass_is_the_charged_mass(quick_run):
    charged = 0.0
    for d in quick_run["dumps"]:
        charged += d["mass_kg"]
        held = sum(d["division_ore_kg"]) + sum(d["division_coke_kg"]) + d["division_outside_kg"]
        assert abs(held - charged) <= 1e-9 * charged, (held, charged)
    assert quick_run["conservation"]["parcel_mass_rel_error"] <= 1e-12


def test_profile_path_divisions_from_layers():
    """The fast path reports the same keys: O/C from the layers, d_norm = 1; the mass is the dumps'."""
    text = DEMO.read_text().replace("cycles = 10", "cycles = 1", 1).replace("enabled = true", "enabled = false", 1)
    case = loads_case(text, str(DEMO))
    sim = Simulation(build_model(case))
    recs = [sim.step() for _ in case.program.dumps]
    last = recs[-1]
    assert len(last["o_c_divisions"]) == 7 and last["division_source"] == "layers"
    # Σ m·d̄ / Σ m per division with one d̄: 1 to round-off (without heap segregation)
    assert all(v == pytest.approx(1.0, abs=1e-14) for v in last["d_norm_divisions"] if v is not None)
    assert any(v is not None for v in last["d_norm_divisions"])
    held = sum(last["division_ore_kg"]) + sum(last["division_coke_kg"]) + last["division_outside_kg"]
    assert held == pytest.approx(sum(r["mass_kg"] for r in recs), rel=1e-9)


def test_bin_parcels_against_a_loop():
    rng = np.random.default_rng(4)
    n = 500
    r = rng.uniform(0.0, 2.0, n)
    m = rng.uniform(0.1, 2.0, n)
    ore = rng.random(n) < 0.6
    d = rng.uniform(0.005, 0.02, n)
    edges = divisions.division_edges(0.262, 7)
    o, c, dm, out, dmc = divisions.bin_parcels(r, m, ore, d, edges)
    o2, c2, dm2, out2, dmc2 = np.zeros(7), np.zeros(7), np.zeros(7), 0.0, np.zeros(7)
    for i in range(n):
        k = next((k for k in range(7) if edges[k] <= r[i] < edges[k + 1]), None)
        if k is None:
            out2 += m[i]
        elif ore[i]:
            o2[k] += m[i]
            dm2[k] += m[i] * d[i]
        else:
            c2[k] += m[i]
            dmc2[k] += m[i] * d[i]
    assert np.allclose(o, o2, rtol=1e-13) and np.allclose(c, c2, rtol=1e-13) and np.allclose(dm, dm2, rtol=1e-13)
    assert np.allclose(dmc, dmc2, rtol=1e-13)
    assert out == pytest.approx(out2, rel=1e-13)
    fig = divisions.figures(o, c, dm, out, edges, "parcels", dmc)
    dbar = dm2 / o2
    assert np.allclose(fig["d_norm_divisions"], dbar / dbar.mean(), rtol=1e-12)
    dbar = dmc2 / c2
    assert np.allclose(fig["coke_d_norm_divisions"], dbar / dbar.mean(), rtol=1e-12)
    assert np.allclose(fig["division_coke_d_mean_mm"], 1e3 * dbar, rtol=1e-12)


def test_drift_keeps_class_mass_and_releases_fines_first():
    d = np.array([6, 8, 10, 12, 14, 16, 18, 20]) * 1e-3
    f = np.array([0.028, 0.087, 0.254, 0.190, 0.272, 0.113, 0.048, 0.008])
    s = 0.5
    f0, f1 = drift_fractions(d, f, s)
    assert f0.sum() == pytest.approx(1.0) and f1.sum() == pytest.approx(1.0)
    assert np.allclose(0.5 * (f0 + f1), f)
    assert f0[0] > f[0] > f1[0] and f0[-1] < f[-1] < f1[-1]     # fines first, coarse last
    masses = 3300 * math.pi / 6 * d**3
    counts = np.maximum(1, np.round(5500 * f / masses / 30)).astype(int)   # a few thousand parcels
    order = np.repeat(np.arange(8), counts)
    rng = np.random.default_rng(1)
    out = drift_order(order, masses, d, s, rng)
    assert np.array_equal(np.bincount(out, minlength=8), counts)     # same parcels, reordered
    # the released class shares follow SizeClasses' linear drift (within sampling noise)
    frac = masses * counts / (masses * counts).sum()
    f0, f1 = drift_fractions(d, frac, s)
    total = float((masses * counts).sum())
    sc = SizeClasses(tuple(d), tuple(f0), tuple(f1), drift_mass_kg=total)
    cum = np.cumsum(masses[out])
    for lo, hi in ((0.0, 0.25), (0.375, 0.625), (0.75, 1.0)):
        sel = (cum > lo * total) & (cum <= hi * total)
        got = np.bincount(out[sel], weights=masses[out[sel]], minlength=8) / masses[out[sel]].sum()
        want = sc.fractions_at(0.5 * (lo + hi) * total)
        assert np.abs(got - want).max() < 0.03, (lo, got, want)
    mid = len(out) // 2
    assert d[out[:mid]].mean() < d[out[mid:]].mean()


def test_rolling_alphas_range_and_only_for_area_torque():
    case = loads_case(MIO.read_text(), str(MIO))
    mats = np.array([0] * 500 + [1] * 500)
    rng = np.random.default_rng(3)
    a = rolling_alphas(case, mats, rng)
    coke, sinter = case.materials["coke"], case.materials["sinter"]
    for sel, m in ((mats == 0, coke), (mats == 1, sinter)):
        lo, hi = m.rolling_alpha_mean * (1 - m.rolling_alpha_spread), m.rolling_alpha_mean * (1 + m.rolling_alpha_spread)
        assert a[sel].min() >= lo and a[sel].max() <= hi and a[sel].std() > 0.0
    hertz = loads_case(MIO.read_text().replace('rolling = "area_torque"', 'rolling = "constant_torque"'), str(MIO))
    before = rng.bit_generator.state
    assert not rolling_alphas(hertz, mats, rng).any()
    assert rng.bit_generator.state == before      # nothing drawn: other cases' streams are unchanged


def test_the_shipped_scenes_pass_check(capsys):
    for path in (MIO, QUICK, YU):
        assert cli.main(["check", str(path)]) == 0
        assert "ok" in capsys.readouterr().out


# --- refusals of the new keys ---------------------------------------------------------------

def _edit(text: str, table: str, key: str, value: str | None) -> str:
    """Set `key = value` in [table] (value None: remove the key)."""
    head = re.search(r"^\[" + re.escape(table) + r"\]\s*$", text, re.M)
    assert head, table
    nxt = re.compile(r"^\[", re.M).search(text, head.end())
    a, b = head.end(), (nxt.start() if nxt else len(text))
    sec = text[a:b]
    pat = re.compile(r"^" + re.escape(key) + r"\s*=.*$", re.M)
    if pat.search(sec):
        sec = pat.sub("" if value is None else f"{key} = {value}", sec, count=1)
    elif value is not None:
        sec = f"\n{key} = {value}" + sec
    return text[:a] + sec + text[b:]


MIO_TEXT = MIO.read_text()
CASES = [  # (table, key, value, ok, dotted key named in the refusal)
    ("dem", "contact", '"hooke"', False, "dem.contact"),
    ("dem", "rolling", '"sds"', False, "dem.rolling"),
    ("dem", "normal_stiffness_n_m", "1.0", True, ""),
    ("dem", "normal_stiffness_n_m", "0.99", False, "dem.normal_stiffness_n_m"),
    ("dem", "normal_stiffness_n_m", "1e10", True, ""),
    ("dem", "normal_stiffness_n_m", "1.01e10", False, "dem.normal_stiffness_n_m"),
    ("dem", "normal_stiffness_n_m", None, False, "dem.normal_stiffness_n_m"),         # linear needs it
    ("materials.sinter", "rolling_alpha_mean", "100", True, ""),
    ("materials.sinter", "rolling_alpha_mean", "100.5", False, "materials.sinter.rolling_alpha_mean"),
    ("materials.sinter", "rolling_alpha_mean", "-0.01", False, "materials.sinter.rolling_alpha_mean"),
    ("materials.sinter", "rolling_alpha_mean", "0", False, "materials.sinter.rolling_alpha_mean"),  # area_torque needs > 0
    ("materials.coke", "rolling_alpha_spread", "0", True, ""),
    ("materials.coke", "rolling_alpha_spread", "1", True, ""),
    ("materials.coke", "rolling_alpha_spread", "1.01", False, "materials.coke.rolling_alpha_spread"),
    ("materials.coke", "rolling_alpha_spread", "-0.01", False, "materials.coke.rolling_alpha_spread"),
    ("materials.sinter", "size_drift", "0", True, ""),
    ("materials.sinter", "size_drift", "1", True, ""),
    ("materials.sinter", "size_drift", "1.01", False, "materials.sinter.size_drift"),
    ("materials.sinter", "size_drift", "-0.01", False, "materials.sinter.size_drift"),
    ("output", "division_width_m", "0.001", True, ""),
    ("output", "division_width_m", "0.00099", False, "output.division_width_m"),
    ("output", "division_width_m", "1.86", False, "output.division_width_m"),          # wider than the throat
    ("output", "division_count", "1", True, ""),
    ("output", "division_count", "0", False, "output.division_count"),
    ("output", "division_count", "8", False, "output.division_count"),                 # 8 x 0.262 m > R = 1.85 m
    ("output", "division_count", "7.5", False, "output.division_count"),
]


@pytest.mark.parametrize("table,key,value,ok,named", CASES,
                         ids=[f"{t}.{k}={v}" for t, k, v, _o, _n in CASES])
def test_new_keys_ranges(table, key, value, ok, named, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "case.toml"
    path.write_text(_edit(MIO_TEXT, table, key, value))
    rc = cli.main(["check", str(path)])
    err = capsys.readouterr().err
    if ok:
        assert rc == 0, err
    else:
        assert rc == 2, err
        assert named in err and str(path) in err and "Traceback" not in err, err


def test_stiffness_only_with_the_linear_contact(tmp_path, capsys):
    text = _edit(MIO_TEXT, "dem", "contact", '"hertz-mindlin"')
    path = tmp_path / "case.toml"
    path.write_text(text)
    assert cli.main(["check", str(path)]) == 2
    assert "dem.normal_stiffness_n_m" in capsys.readouterr().err
    path.write_text(_edit(text, "dem", "normal_stiffness_n_m", None))
    assert cli.main(["check", str(path)]) == 0


@pytest.mark.parametrize("radius_m, ok", [(0.1051, True), (0.105, False), (0.3, True)])
def test_walls_chute_refuses_a_spout_narrower_than_the_largest_parcel(radius_m, ok, tmp_path, capsys):
    """dem.chute = 'walls' inserts the stream in a cylinder of dem.spout_radius_m; mio-1to3's
    largest parcel is coke, 7 x 30 mm = 0.21 m, so the radius must exceed 0.105 m.  The
    refusal comes at `bfsim check` (build_model, from the charger's own parcel classes),
    before any work; it used to stop the run at dump 1."""
    text = _edit(_edit(MIO_TEXT, "dem", "chute", '"walls"'), "dem", "spout_radius_m", str(radius_m))
    path = tmp_path / "case.toml"
    path.write_text(text)
    rc = cli.main(["check", str(path)])
    err = capsys.readouterr().err
    if ok:
        assert rc == 0, err
    else:
        assert rc == 2 and "dem.spout_radius_m" in err and "'coke'" in err and "0.21 m" in err, err


#: cases/yu/ (docs/cases.md, yu-1to10): each variant is the shipped scene with these keys of the
#: pellets and of [dem] changed, and nothing else
YU_VARIANTS = {
    "yu-1to10-pellets-cg7": ({"coarse_grain": 7.0}, {"support_diameter_ratio": None}),
    "yu-1to10-mur02": ({"coarse_grain": 7.0, "rolling_friction": 0.2}, {"support_diameter_ratio": None}),
    "yu-1to10-pellets-cg4": ({}, {"support_diameter_ratio": None, "overlap_guard": 0.9}),
    "yu-1to10-mur02-cg4": ({"rolling_friction": 0.2}, {}),
}


def test_yu_variant_folder_holds_the_documented_suspects():
    assert sorted(p.stem for p in (ROOT / "cases" / "yu").glob("*.toml")) == sorted(YU_VARIANTS)


@pytest.mark.parametrize("stem", sorted(YU_VARIANTS))
def test_yu_variants_change_only_their_keys(stem):
    """A variant is the shipped scene with its listed pellet and [dem] keys changed (each to a
    value other than the shipped one), its own name and output folder; nothing else differs."""
    import dataclasses
    pellet_keys, dem_keys = YU_VARIANTS[stem]
    base = loads_case(YU.read_text(), str(YU))
    path = ROOT / "cases" / "yu" / f"{stem}.toml"
    var = loads_case(path.read_text(), str(path))
    assert var.case.name == stem and var.output.dir == f"results/yu/{stem}"
    for key, value in pellet_keys.items():
        assert getattr(var.materials["pellets"], key) == value != getattr(base.materials["pellets"], key)
    for key, value in dem_keys.items():
        assert getattr(var.dem, key) == value != getattr(base.dem, key)
    expected = dataclasses.replace(
        base, case=dataclasses.replace(base.case, name=stem),
        output=dataclasses.replace(base.output, dir=f"results/yu/{stem}"),
        materials={**base.materials, "pellets": dataclasses.replace(base.materials["pellets"], **pellet_keys)},
        dem=dataclasses.replace(base.dem, **dem_keys), path=var.path, text=var.text)
    assert var == expected


def test_yu_support_is_the_7x_scenes():
    """The shipped yu-1to10 (4x pellets) holds the 7x scene's 23.8 mm support
    (dem.support_diameter_ratio); yu-1to10-pellets-cg4's support follows the finer parcels
    (13.6 mm) and yu-1to10-pellets-cg7's is its default, 23.8 mm again.  The diameters are the
    charger's own (DemCharger.support_diameter_m), as a run builds them."""
    from coupling.model import build_model

    def support_mm(path):
        return 1e3 * build_model(loads_case(path.read_text(), str(path))).charger.support_diameter_m

    yu = ROOT / "cases" / "yu"
    assert support_mm(yu / "yu-1to10-pellets-cg7.toml") == pytest.approx(7 * 3.4)
    assert support_mm(YU) == pytest.approx(7 * 3.4, rel=1e-6)
    assert support_mm(yu / "yu-1to10-pellets-cg4.toml") == pytest.approx(4 * 3.4)
