"""The analysis scripts of docs/ on hand-made inputs: tata_spread.py (seed 003's radial-spread
claim), tata_resolution.py, tata_rpm.py (seed 003 at several chute speeds), tata_rings.py (narrower rings), tata_geometry.py (rib dimensions), tata_roll.py (rolling models), tata_evenness.py (evenness over the plane), mio_variants.py, yu_rings.py
(seed 001's ring coverage), yu_cover.py (its top view), tata_seed_pairs.py (single scenes, seed by seed, ring by ring and pooled by scene),
make_dem_runs_figure.py, coke_collapse.py, dem_packing.py, sector_surface.py, sector_stream.py and centre_flow.py (the DEM runs against the profile model and each other), transition.py (a charging change from another run's bed), flight_drag_effect.py (what the drag-free flight costs), dem_drag_contact.py (where the DEM's drag moves a dump), dem_scatter.py (bfsim scatter against other seeds), bits_by_target.py (which library choice changes a run's bits), lo_lc_bins.py (the Lo/Lc scatter above the floor)."""

import importlib.util
import json
from pathlib import Path

import h5py
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "docs" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


tata_spread = _load("tata_spread")
yu_rings = _load("yu_rings")
yu_cover = _load("yu_cover")

CASE = """
[charge]
mass_t = 10.0
rate_t_s = 1.0
angles_deg = [40.0, 35.0, 30.0]
weight_percent = [50, 0, 50]
[chute]
tilt_rate_deg_s = 10.0
"""


def _write_scene(d, n, rng, chute_toml, left_kg=0.0, cpu_s=1.0):
    """A scene folder for the tata tables: case.toml (CASE with the chute), n unit-mass crossings
    spread at random over the throat, and the summary's left_kg and cpu_s."""
    d.mkdir(parents=True)
    (d / "case.toml").write_text(CASE.replace("[chute]\n", "[chute]\n" + chute_toml))
    r, phi = rng.uniform(0.5, 4.0, n), rng.uniform(0.0, 2.0 * np.pi, n)
    with h5py.File(d / "delivery.h5", "w") as f:
        g = f.create_group("records")
        g["x_m"], g["y_m"], g["mass_kg"] = r * np.cos(phi), r * np.sin(phi), np.ones(n)
        g["time_s"] = rng.uniform(0.0, 10.0, n)
    offset_m = float(np.hypot((r * np.cos(phi)).mean(), (r * np.sin(phi)).mean()))   # unit masses
    (d / "summary.json").write_text(json.dumps({"mass": {"left_kg": left_kg}, "cpu_s": cpu_s,
                                                "delivery": {"centroid_offset_m": offset_m}}))


def test_hold_windows_follow_the_charging_table():
    """10 s of charge, 50 % each at 40° and 30° (35° at 0 % is passed through), a 1 s move."""
    import tomllib
    w = tata_spread.hold_windows(tomllib.loads(CASE))
    assert [a for a, _, _ in w] == [40.0, 30.0]
    assert w[0][1:] == pytest.approx((0.0, 5.0)) and w[1][1:] == pytest.approx((6.0, 10.0))


def test_spread_is_the_mass_weighted_radial_sd_inside_each_hold(tmp_path):
    (tmp_path / "case.toml").write_text(CASE)
    # (time s, radius m, mass kg): the first and last two lie outside the 1 s margins and must not count
    rows = [(0.5, 9.0, 5.0), (1.5, 3.0, 1.0), (3.9, 3.4, 1.0), (5.5, 0.1, 5.0),
            (7.1, 2.0, 1.0), (8.0, 2.0, 1.0), (8.9, 2.6, 2.0), (9.5, 0.2, 5.0)]
    t, r, m = (np.array(c) for c in zip(*rows))
    phi = np.linspace(0.0, 5.0, len(t))
    with h5py.File(tmp_path / "delivery.h5", "w") as f:
        g = f.create_group("records")
        g["x_m"], g["y_m"], g["mass_kg"], g["time_s"] = r * np.cos(phi), r * np.sin(phi), m, t
    s = tata_spread.spread(tmp_path)
    h1, h2 = s["holds"]
    assert (h1["r_mean_m"], h1["r_sd_m"], h1["mass_kg"]) == pytest.approx((3.2, 0.2, 2.0))
    assert (h2["r_mean_m"], h2["r_sd_m"], h2["mass_kg"]) == pytest.approx((2.3, 0.3, 4.0))
    assert s["mean_sd_m"] == pytest.approx((0.2 * 2.0 + 0.3 * 4.0) / 6.0)


def test_yu_coverage_is_mass_per_annulus_and_the_outer_shares():
    """Three divisions of 0.1 m (R = 0.3 m): the outer third (inner edge >= 0.2 m) and the outer
    half (inner edge >= 0.15 m) are both the last division."""
    edges = [0.0, 0.1, 0.2, 0.3]
    z = [0.0, 0.0, 0.0]
    dumps = [{"division_edges_m": edges, "division_coke_kg": z, "division_ore_kg": z},
             {"division_edges_m": edges, "division_coke_kg": [np.pi * 0.01, 0.0, 0.0], "division_ore_kg": z},
             {"division_edges_m": edges, "division_coke_kg": z, "division_ore_kg": [1.0, 1.0, 2.0]},
             {"division_edges_m": edges, "division_coke_kg": z, "division_ore_kg": [0.0, 3.0, 1.0]}]
    c = yu_rings.coverage({"dumps": dumps})
    assert c["coke_after_2"] == pytest.approx([1.0, 0.0, 0.0])
    assert c["ore_after_3"] == pytest.approx([1.0 / (np.pi * 0.01), 1.0 / (np.pi * 0.03), 2.0 / (np.pi * 0.05)])
    assert c["outer_third_after_3"] == pytest.approx(0.5) and c["outer_half_after_3"] == pytest.approx(0.5)
    assert c["outer_third_after_4"] == pytest.approx(0.25) and c["outer_half_after_4"] == pytest.approx(0.25)


def test_resolution_tables_take_each_scene_from_the_first_folder_holding_it(tmp_path):
    tata_resolution = _load("tata_resolution")
    rng = np.random.default_rng(0)

    def write(folder, name, n):
        d = tmp_path / folder / name
        d.mkdir(parents=True)
        r, phi = rng.uniform(0.5, 4.0, n), rng.uniform(0.0, 2.0 * np.pi, n)
        with h5py.File(d / "delivery.h5", "w") as f:
            g = f.create_group("records")
            g["x_m"], g["y_m"], g["mass_kg"] = r * np.cos(phi), r * np.sin(phi), np.ones(n)

    for c in ("straight", "hybrid", "rockbox"):
        write("fine", f"tata-d4-{c}", 4000)
        write("coarse", f"tata-d4-{c}", 40)          # far noisier: must not be the one used
    write("coarse", "tata-ledge-1", 4000)
    text = tata_resolution.main(tmp_path / "fine", tmp_path / "coarse")
    assert f"`{tmp_path / 'fine'}`, `{tmp_path / 'coarse'}`" in text      # both used: D4 from fine, ledge from coarse
    fine_only = tata_resolution.main(tmp_path / "fine")
    d4 = [line for line in text.splitlines() if line.startswith("| D4 |")]
    assert d4 and d4 == [line for line in fine_only.splitlines() if line.startswith("| D4 |")]
    ledge_rows = [line for line in text.splitlines() if line.startswith("| 36 |")]
    assert ledge_rows and not [line for line in fine_only.splitlines() if line.startswith("| 36 |")]  # needs the ledge


def test_rpm_table_counts_revolutions_per_angle_and_takes_the_first_folder(tmp_path):
    """docs/tata_rpm.py: 60 s of charge at 12 % and 13 % (0 % left out) is 7.2 s and 7.8 s, at
    6 rpm 0.72 and 0.78 revolutions; a (chute, rpm) found in two folders comes from the first; another
    series is collected only when asked for, and its other contact laws (-sds) not at all."""
    tata_rpm = _load("tata_rpm")
    case = {"charge": {"mass_t": 42.0, "rate_t_s": 0.7, "weight_percent": [12, 13, 0]}, "chute": {"rpm": 6.0}}
    assert tata_rpm.revolutions(case) == pytest.approx([0.72, 0.78])
    rng = np.random.default_rng(1)

    def write(folder, name, rpm, n):
        d = tmp_path / folder / name
        d.mkdir(parents=True)
        (d / "case.toml").write_text(f"[charge]\nmass_t = 42.0\nrate_t_s = 0.7\nweight_percent = [12, 13, 0]\n"
                                     f"[chute]\nrpm = {rpm}\n")
        r, phi = rng.uniform(0.5, 4.0, n), rng.uniform(0.0, 2.0 * np.pi, n)
        with h5py.File(d / "delivery.h5", "w") as f:
            g = f.create_group("records")
            g["x_m"], g["y_m"], g["mass_kg"] = r * np.cos(phi), r * np.sin(phi), np.ones(n)
        (d / "summary.json").write_text(json.dumps({"delivery": {"mean_cov": n, "mean_cov_counting": 0.0,
                                                                 "ring_cov": [0.1], "ring_cov_counting": [0.0],
                                                                 "centroid_offset_m": 0.01}, "cpu_s": 1.0}))

    write("a", "tata-d2-straight-6rpm", 6.0, 100)
    write("b", "tata-d2-straight", 6.0, 200)        # the same (chute, rpm): not used
    write("b", "tata-d2-straight-8rpm", 8.0, 300)
    write("b", "tata-ledge-1", 8.0, 300)            # not D2: not used
    rows = tata_rpm.collect([tmp_path / "a", tmp_path / "b"])
    assert [(r["scene"], r["rpm"], r["mean_cov"]) for r in rows] == [("tata-d2-straight-6rpm", 6.0, 100),
                                                                     ("tata-d2-straight-8rpm", 8.0, 300)]
    assert rows[0]["gap"] == pytest.approx(0.28) and rows[1]["gap"] == pytest.approx(0.04)
    assert rows[0]["excess"] == pytest.approx(0.1)
    write("c", "tata-d1-rockbox-6rpm", 6.0, 400)    # another series: only with --series d1
    write("c", "tata-d1-rockbox", 8.0, 500)
    write("c", "tata-d1-rockbox-sds", 8.0, 600)     # another contact law, not another speed: not used
    assert [r["scene"] for r in tata_rpm.collect([tmp_path / "c"])] == []
    assert [(r["scene"], r["rpm"]) for r in tata_rpm.collect([tmp_path / "c"], "d1")] == [
        ("tata-d1-rockbox-6rpm", 6.0), ("tata-d1-rockbox", 8.0)]
    assert "| tata-d1-rockbox-6rpm | 6 |" in tata_rpm.main([tmp_path / "c"], None, "d1")


def test_narrow_rings_resolve_two_half_rings_that_a_wide_ring_sums(tmp_path):
    """docs/tata_rings.py: half a revolution at r = 2.10 m and the other half at 2.30 m.  The
    wide ring [2.05, 2.46) m of 10 rings sums them into a uniform ring (excess CoV ~ 0); the two
    rings of 20 split there (2.255 m), each of them half empty: CoV = 1 with 36 sectors."""
    tata_rings = _load("tata_rings")
    rng = np.random.default_rng(2)
    n = 36000
    phi = rng.uniform(0.0, 2.0 * np.pi, n)
    r = np.where(phi < np.pi, 2.10, 2.30)
    x, y, m = r * np.cos(phi), r * np.sin(phi), np.ones(n)
    wide_cov, wide_excess = tata_rings.measures(x, y, m, 10, 36)
    assert wide_excess < 0.03 and wide_cov < 0.05           # the counting floor of 36,000 parcels: 0.031
    narrow_cov, narrow_excess = tata_rings.measures(x, y, m, 20, 36)
    assert narrow_cov == pytest.approx(1.0, abs=0.02) and narrow_excess == pytest.approx(1.0, abs=0.02)
    norm = tata_rings.ring_normalised(x, y, m, 20, 36)     # ring 10 is [2.05, 2.255) m: the first half turn
    assert norm[10, 18:] == pytest.approx(np.zeros(18)) and norm[10, :18] == pytest.approx(2.0, abs=0.2)   # 1,000 parcels a sector: 3 % counting SD
    assert np.isnan(norm[0]).all()

    def write(folder, name, split):
        d = tmp_path / folder / name
        d.mkdir(parents=True)
        rr = np.where(phi < split * np.pi, 2.10, 2.30)         # split = 1: half rings; 2: all at 2.10 m
        with h5py.File(d / "delivery.h5", "w") as f:
            g = f.create_group("records")
            g["x_m"], g["y_m"], g["mass_kg"] = rr * np.cos(phi), rr * np.sin(phi), m
    for chute, split in (("straight", 1.0), ("hybrid", 1.5), ("rockbox", 2.0)):
        write("a", f"tata-d2-{chute}", split)
    write("s", "tata-d2-hybrid", 1.0)       # a second seed of the hybrid as bad as the straight chute
    text = tata_rings.main([tmp_path / "a"])
    row = [line for line in text.splitlines() if line.startswith("| D2 | 20 (0.205 m) | 36 |")]
    assert row and row[0].endswith("| yes | yes |")
    text = tata_rings.main([tmp_path / "a"], [tmp_path / "s"])
    row = [line for line in text.splitlines() if line.startswith("| D2 | 20 (0.205 m) | 36 |")]
    assert row and "(2)" in row[0] and row[0].endswith("| no | no |")
    assert tata_rings.verdict([[0.3], [0.2, 0.25], [0.1]]) == "yes"
    assert tata_rings.verdict([[0.3], [0.2, 0.31], [0.1]]) == "no"
    assert tata_rings.verdict([[0.3, 0.4], [0.2], [0.25]]) == "straight highest"
    png = tata_rings.figure([tmp_path / "a"], tmp_path / "rings.png")
    assert png.stat().st_size > 10000


def test_geometry_table_pairs_each_variant_with_its_rock_box(tmp_path):
    """docs/tata_geometry.py: a hybrid-only variant is set against the shipped rock box of the
    same seed, a variant whose two scenes are not both there for a seed leaves that seed out,
    and the verdict needs non-overlapping seed ranges (or, with one seed, a difference larger
    than the seed scatter)."""
    tata_geometry = _load("tata_geometry")
    rng = np.random.default_rng(3)

    chute = {"length_m": 3.5, "width_m": 1.0, "side_height_m": 0.4, "pivot_z_m": 4.5, "rib_height_m": 0.2,
             "rib_spacing_m": 0.4}
    # the smooth run below the lowest rib: ribs at 0.4 m steps up to 2/3 (2.0 m), 1/2 (1.6 m), the tip (3.2 m)
    assert tata_geometry.smooth_run_m({**chute, "liner": "hybrid"}) == pytest.approx(1.5)
    assert tata_geometry.smooth_run_m({**chute, "liner": "hybrid", "rib_fraction": 0.5}) == pytest.approx(1.9)
    assert tata_geometry.smooth_run_m({**chute, "liner": "rockbox"}) == pytest.approx(0.3)
    assert tata_geometry.smooth_run_m({**chute, "liner": "straight"}) == pytest.approx(3.5)
    chute_toml = "".join(f"{k} = {v}\n" for k, v in chute.items()) + 'liner = "hybrid"\n'

    def write(d, n, left):
        _write_scene(d, n, rng, chute_toml, left_kg=left)

    for seed in ("a", "b"):
        write(tmp_path / f"base-{seed}" / "tata-d1-hybrid", 3000, 1.0)
        write(tmp_path / f"base-{seed}" / "tata-d1-rockbox", 3000, 2.0)
    write(tmp_path / "geom-a" / "tata-d1-hybrid-frac50", 3000, 3.0)
    write(tmp_path / "geom-a" / "tata-d1-hybrid-rib30cm", 3000, 4.0)   # its rock box is missing: left out
    pairs = [(tmp_path / f"geom-{s}", tmp_path / f"base-{s}") for s in ("a", "b")]
    rows = tata_geometry.collect(pairs)
    assert [(v["series"], v["suffix"], len(v["hybrid"])) for v in rows] == [("d1", "", 2), ("d1", "frac50", 1)]
    assert [x["left_kg"] for x in rows[1]["hybrid"] + rows[1]["rockbox"]] == [3.0, 2.0]
    assert rows[1]["rockbox_shipped"] and not rows[0]["rockbox_shipped"]
    text = tata_geometry.main(pairs)
    assert "(rock box as shipped)" in text and "0.3 m high" not in text
    tata_geometry.figure(pairs, [tmp_path / "base-a"], tmp_path / "g.png")
    assert (tmp_path / "g.png").stat().st_size > 0
    s = tata_geometry.SEED_SCATTER
    assert tata_geometry.verdict([0.15 + 1.01 * s], [0.15]) == "rock box more uniform"
    assert tata_geometry.verdict([0.15 + 0.99 * s], [0.15]) == "tied"
    assert tata_geometry.verdict([0.15 - 1.01 * s], [0.15]) == "hybrid more uniform"
    assert tata_geometry.verdict([0.15, 0.16], [0.13, 0.149]) == "rock box more uniform"
    assert tata_geometry.verdict([0.15, 0.16], [0.13, 0.151]).startswith("tied")
    assert tata_geometry.verdict([0.12, 0.13], [0.131, 0.14]) == "hybrid more uniform"
    # one seed on one side: the means (not the first seeds) against the seed scatter
    assert tata_geometry.verdict([0.15, 0.15 + 2.2 * s], [0.15]) == "rock box more uniform"
    assert tata_geometry.verdict([0.15 + 2.2 * s, 0.15], [0.15]) == "rock box more uniform"


def test_roll_table_orders_the_chutes_per_rolling_model(tmp_path):
    """docs/tata_roll.py: the SDS scenes (tata-d1-<chute>-sds), the twisting scenes
    (tata-d1-<chute>-twist), the 6 rpm scenes (tata-d1-<chute>-6rpm) and the constant-torque scenes (tata-d1-<chute>) are collected per
    law from every seed's group of folders that has them; the straight chute is "the least uniform" only where its lowest seed lies
    above every ribbed seed, and rock box against hybrid is tata_geometry's verdict."""
    tata_roll = _load("tata_roll")
    chute = 'length_m = 3.5\nwidth_m = 1.0\nside_height_m = 0.4\npivot_z_m = 4.5\nliner = "straight"\n'

    def write(d, n, s=5):
        # n crossings of one random field each (seed s): fewer crossings, larger CoV
        _write_scene(d, n, np.random.default_rng(s), chute)

    for k, seed in enumerate(("a", "b")):
        write(tmp_path / f"base-{seed}" / "tata-d1-straight", 300)     # few crossings: the least uniform
        write(tmp_path / f"base-{seed}" / "tata-d1-hybrid", 20000, k)  # the same crossings as the rock box: tied
        write(tmp_path / f"base-{seed}" / "tata-d1-rockbox", 20000, k)
        write(tmp_path / f"roll-{seed}" / "tata-d1-hybrid-sds", 1000)  # the SDS hybrid worse than its rock box
        write(tmp_path / f"roll-{seed}" / "tata-d1-rockbox-sds", 40000)
    write(tmp_path / "roll-a" / "tata-d1-straight-sds", 40000)        # one seed, more uniform than the hybrid
    write(tmp_path / "twist-b" / "tata-d1-hybrid-twist", 20000)       # one seed only, in a third folder
    write(tmp_path / "twist-a" / "tata-d1-rockbox-6rpm", 20000)       # another chute speed, any folder of the group
    pairs = [(tmp_path / f"roll-{s}", tmp_path / f"twist-{s}", tmp_path / f"base-{s}") for s in ("a", "b")]
    runs = tata_roll.collect(pairs)
    assert sorted(runs) == [("d1", ""), ("d1", "-6rpm"), ("d1", "-sds"), ("d1", "-twist")]
    assert {c: len(v) for c, v in runs[("d1", "-6rpm")].items()} == {"rockbox": 1}
    assert {c: len(v) for c, v in runs[("d1", "-twist")].items()} == {"hybrid": 1}
    assert {c: len(v) for c, v in runs[("d1", "-sds")].items()} == {"straight": 1, "hybrid": 2, "rockbox": 2}
    assert tata_roll.order(runs[("d1", "")]).startswith("straight the least uniform; tied")
    assert tata_roll.order(runs[("d1", "-sds")]).startswith("straight not the least uniform; rock box more uniform; "
                                                           "hybrid − rock box +")
    d, se = tata_roll.mean_difference([1.0, 2.0, 3.0], [0.0, 1.0])
    assert d == pytest.approx(1.5) and se == pytest.approx((1.0 / 3 + 0.5 / 2) ** 0.5)
    assert tata_roll.mean_difference([1.0], [0.0, 1.0]) == (0.5, None)
    text = tata_roll.main(pairs)
    assert text.count("| D1 |") == 8 and "SDS" in text and "twisting μ_tw = 0.3 | hybrid | 1 |" in text
    assert "chute at 6 rpm (seed 003: 8) | rockbox | 1 |" in text
    assert tata_roll.main(pairs, ("-6rpm",)).count("| D1 |") == 1          # --variants 6rpm
    assert "`" + str(tmp_path / "roll-a") + "` + `" + str(tmp_path / "twist-a") + "` + `" in text


def test_roll_centroid_order_needs_non_overlapping_seed_ranges():
    """docs/tata_roll.py centroid_order: the straight chute's offset is "the largest" only above
    every ribbed seed; rock box against hybrid only with two seeds each, by their ranges."""
    tata_roll = _load("tata_roll")

    def runs(**offsets):
        return {c: [{"offset_m": v} for v in vals] for c, vals in offsets.items()}

    assert tata_roll.centroid_order(runs(straight=[0.07], hybrid=[0.036, 0.054], rockbox=[0.029, 0.034])) == (
        "centroid offset: straight the largest, rock box the smaller")
    assert tata_roll.centroid_order(runs(straight=[0.05], hybrid=[0.036, 0.054], rockbox=[0.03, 0.04])) == (
        "centroid offset: straight not the largest, hybrid and rock box overlap")
    assert tata_roll.centroid_order(runs(hybrid=[0.01, 0.02], rockbox=[0.03, 0.04])) == (
        "centroid offset: hybrid the smaller")
    assert tata_roll.centroid_order(runs(hybrid=[0.01], rockbox=[0.03, 0.04])) == ""


def test_roll_piles_give_mean_and_sample_sd_per_rolling_model(tmp_path):
    """docs/tata_roll.py piles(): the repose angles of each rolling model's pile folders, their
    mean and sample standard deviation; a model with no folder is left out."""
    tata_roll = _load("tata_roll")
    for k, angle in enumerate((24.0, 26.0, 28.0)):
        d = tmp_path / f"s{k}" / "pile-coke-ct"
        d.mkdir(parents=True)
        (d / "summary.json").write_text(json.dumps({"angle_of_repose_deg": angle}))
    text = tata_roll.piles([tmp_path / f"s{k}" for k in range(4)])
    assert "| constant torque | 3 | 24.0, 26.0, 28.0 | 26.0 ± 2.0 |" in text and "SDS" not in text
    assert tata_roll.piles([tmp_path / "none"]) == ""


def test_evenness_table_splits_radial_from_circumferential_and_groups_the_seeds(tmp_path):
    """docs/tata_evenness.py: a chute that puts everything in one ring evenly around it has only a
    radial part; parcels spread evenly over the disc at random have only counting noise, which the
    excess column takes out; seed folders (-s<N>) of one scene are collected together."""
    tata_evenness = _load("tata_evenness")
    from charging.dem.sampling import area_evenness, delivery_map

    def write(d, x, y):
        d.mkdir(parents=True)
        with h5py.File(d / "delivery.h5", "w") as f:
            g = f.create_group("records")
            g["x_m"], g["y_m"], g["mass_kg"] = x, y, np.ones(len(x))
            g["time_s"] = np.linspace(0.0, 10.0, len(x))     # the straight ring: one turn in 10 s

    phi = (np.arange(3600) + 0.5) * 2 * np.pi / 3600          # 100 per sector, exactly even around
    ring = (2.1 + 0.3 * (np.arange(3600) % 7) / 7, phi)       # inside ring 5 (2.05-2.46 m)
    rng = np.random.default_rng(3)
    for k, s in enumerate(("", "-s100")):
        write(tmp_path / f"base{s}" / "tata-d5-straight", ring[0] * np.cos(ring[1]), ring[0] * np.sin(ring[1]))
        for chute in ("hybrid", "rockbox"):
            r = 4.1 * np.sqrt(rng.uniform(0.0, 1.0, 20000))  # even in area
            a = rng.uniform(0.0, 2 * np.pi, 20000)
            write(tmp_path / f"base{s}" / f"tata-d5-{chute}", r * np.cos(a), r * np.sin(a))
    write(tmp_path / "twist" / "tata-d5-hybrid-twist", np.ones(10), np.zeros(10))
    runs = tata_evenness.collect([(tmp_path / "base", tmp_path / "twist"), (tmp_path / "base-s100",)])
    assert sorted(runs) == [("d5", "base", ""), ("d5", "twist", "-twist")]
    assert {c: len(v) for c, v in runs[("d5", "base", "")].items()} == {"straight": 2, "hybrid": 2, "rockbox": 2}
    st = runs[("d5", "base", "")]["straight"][0]
    area = np.pi * np.diff(np.linspace(0, 4.1, 11) ** 2)
    f = area[5] / area.sum()
    assert st["radial"] == pytest.approx(np.sqrt((1 - f) / f), rel=1e-12) and st["circumferential"] < 1e-12
    hy = runs[("d5", "base", "")]["hybrid"][0]
    assert hy["radial"] < 0.1 and 0.05 < hy["circumferential"] < 0.2    # counting noise of 20,000 parcels
    assert hy["circ_excess"] < 0.5 * hy["circumferential"]
    x, y = np.ones(10), np.zeros(10)
    e = tata_evenness.evenness(x, y, np.ones(10))
    assert e["area_cov"] == pytest.approx(area_evenness(delivery_map(x, y, np.ones(10), np.linspace(0, 4.1, 11), 36),
                                                        np.linspace(0, 4.1, 11))["area_cov"], rel=1e-12)
    assert tata_evenness.verdict([3.0], [2.0, 2.1], [1.0, 1.9]) == "yes"
    assert tata_evenness.verdict([3.0], [2.0, 2.1], [1.0, 2.05]) == "straight highest"
    assert tata_evenness.verdict([2.0], [2.0, 2.1], [1.0]) == "no"
    text = tata_evenness.main([(tmp_path / "base", tmp_path / "twist"), (tmp_path / "base-s100",)])
    assert "| D5 | base | straight | 2 |" in text and "| D5 | twist | hybrid | 1 |" in text
    assert st["ring_share"][5] == 1.0 and st["ring_excess"][5] < 1e-12          # the per-ring table's inputs
    assert "| D5 | base | straight | 2 | 0.000 0.000 0.000 0.000 0.000 0.000 0.000 0.000 0.000 0.000 | " \
           "0.00 0.00 0.00 0.00 0.00 1.00 0.00 0.00 0.00 0.00 |" in text
    line = next(s for s in text.splitlines() if s.startswith("| D5 | base | straight"))
    assert line.split(" | ")[-1].split(" / ")[0] in ("yes", "straight highest")     # one ring is far from even
    # the time windows of one ring: each half of the ring's turn is a half ring, the whole turn even
    (m0, e0), (m1, e1) = tata_evenness.ring_windows(tmp_path / "base" / "tata-d5-straight", 6, [0.0, 5.0])
    assert m0 + m1 == 3600 and abs(m0 - 1800) <= 1
    # half the sectors empty: CoV 1, less the counting floor of 1,800 parcels, sqrt(35/1800)
    assert e0 == pytest.approx(np.sqrt(1 - 35 / 1800), abs=1e-3) and e1 == pytest.approx(np.sqrt(1 - 35 / 1800), abs=1e-3)
    table = tata_evenness.windows_table([(tmp_path / "base",), (tmp_path / "base-s100",)], 6, [0.0, 5.0], "d5")
    assert "| base | straight | 2 | 1800 / 0.990 | 1800 / 0.990 |" in table and "from 5 s" in table


def test_mio_variants_table_lists_each_run_per_division(tmp_path):
    """docs/mio_variants.py: one row per quantity and run from the last dump of each summary."""
    mio_variants = _load("mio_variants")
    for label, scale in (("a", 1.0), ("b", 2.0)):
        d = tmp_path / label
        d.mkdir()
        last = {"d_norm_divisions": [1.1 * scale, 0.9], "division_ore_d_mean_mm": [14.0, 12.0],
                "division_ore_kg": [1000.0 * scale, 2000.0], "division_coke_kg": [10.0, 20.0],
                "o_c_divisions": [None, 3.0], "wall_s": 10.0,
                "dem": {"particle_steps": 2e6, "max_overlap_ratio": 0.4 * scale}}
        (d / "summary.json").write_text(json.dumps({"seed": 7, "dumps": [{"wall_s": 5.0, "dem": {}}, last],
                                                    "conservation": {"parcel_mass_rel_error": 0.0}}))
    text = mio_variants.table([("one", tmp_path / "a"), ("two", tmp_path / "b")])
    assert "| d_norm, one | 1.100 | 0.900 |" in text and "| d_norm, two | 2.200 | 0.900 |" in text
    assert "| sinter in the division (kg), two | 2,000 | 2,000 |" in text and "| O/C, one | – | 3.00 |" in text
    assert "* two: seed 7, dumps' wall time 15 s, 2 M particle-steps, parcel mass balance 0.0e+00, largest overlap / R 0.80" in text


def test_yu_top_view_sees_the_highest_sphere_against_a_brute_force_reference():
    """docs/yu_cover.py top_view: on random overlapping spheres, the label seen on each sight
    line is that of the sphere whose top above the line is the highest (every sphere tried)."""
    rng = np.random.default_rng(7)
    n = 60
    pos = np.column_stack([rng.uniform(-0.1, 0.1, n), rng.uniform(-0.1, 0.1, n), rng.uniform(0, 0.05, n)])
    rad = rng.uniform(0.005, 0.03, n)
    x, y, seen = yu_cover.top_view(pos, rad, np.arange(n), 0.12, 0.003)
    for xi, yi, s in zip(x, y, seen):
        d2 = (pos[:, 0] - xi) ** 2 + (pos[:, 1] - yi) ** 2
        h = np.where(d2 < rad ** 2, pos[:, 2] + np.sqrt(np.maximum(rad ** 2 - d2, 0.0)), -np.inf)
        assert s == (int(np.argmax(h)) if np.isfinite(h.max()) else -1)
    assert (seen == -1).any() and len(set(seen[seen >= 0])) > 20


def test_yu_cover_of_a_ring_on_a_bed_is_its_width():
    """A bed of label-0 spheres (r = 9 mm on a 12 mm lattice) over the whole disc with a ring of
    label-3 spheres lying on it at r >= 0.30 m (R = 0.45 m): the divisions outside 0.30 m are
    covered, those inside are not (the ring's edge spheres reach 9 mm into the 0.25-0.30 m
    division), and the covered width is a third of the radius."""
    d, R = 0.012, 0.45
    ax = np.arange(-R, R + d, d)
    gx, gy = [a.ravel() for a in np.meshgrid(ax, ax)]
    keep = np.hypot(gx, gy) < R + d
    bed = np.column_stack([gx[keep], gy[keep], np.zeros(keep.sum())])
    ring = bed[np.hypot(bed[:, 0], bed[:, 1]) >= 0.30] + [0.0, 0.0, d]
    pos = np.vstack([bed, ring])
    lab = np.r_[np.zeros(len(bed), int), np.full(len(ring), 3)]
    x, y, seen = yu_cover.top_view(pos, np.full(len(pos), 0.75 * d), lab, R, 0.003)
    assert (seen >= 0).all()
    edges = np.linspace(0.0, R, 10)
    shares = yu_cover.covered_shares(x, y, seen >= 3, edges)
    assert np.all(shares[:5] == 0.0) and 0.0 < shares[5] < 0.3 and np.all(shares[6:] > 0.99), shares
    assert yu_cover.covered_width(shares, edges) == pytest.approx(1.0 / 3.0)
    # the run from the wall stops at the first division under one half; an uncovered wall: 0
    assert yu_cover.covered_width(np.array([1.0, 1.0, 0.2]), np.array([0.0, 0.1, 0.2, 0.3])) == 0.0
    assert yu_cover.covered_width(np.array([0.2, 0.6, 0.5]), np.array([0.0, 0.1, 0.2, 0.3])) == pytest.approx(2 / 3)
    assert yu_cover.covered_width(np.array([0.6, 0.4, 0.5]), np.array([0.0, 0.1, 0.2, 0.3])) == pytest.approx(1 / 3)


def test_yu_cover_reads_the_frames_after_dumps_3_and_4(tmp_path, capsys):
    """docs/yu_cover.py on a run folder: summary.json's division edges and the particle frames
    of dumps 3 and 4 (a wall ring of dump 3, then dump 4 widening it to 0.20 m)."""
    import pyvista as pv
    d, R = 0.012, 0.45
    ax = np.arange(-R, R + d, d)
    gx, gy = [a.ravel() for a in np.meshgrid(ax, ax)]
    keep = np.hypot(gx, gy) < R + d
    bed = np.column_stack([gx[keep], gy[keep], np.zeros(keep.sum())])
    r = np.hypot(bed[:, 0], bed[:, 1])
    (tmp_path / "vtk").mkdir()
    edges = np.linspace(0.0, R, 10)
    (tmp_path / "summary.json").write_text(json.dumps({"dumps": [{"division_edges_m": edges.tolist()}]}))
    for k, r_in in ((3, 0.30), (4, 0.20)):
        ring = bed[r >= r_in] + [0.0, 0.0, d]
        m = pv.PolyData(np.vstack([bed, ring]))
        m.point_data["radius_m"] = np.full(m.n_points, 0.75 * d)
        m.point_data["dump_id"] = np.r_[np.zeros(len(bed), np.int32), np.full(len(ring), k, np.int32)]
        m.save(tmp_path / "vtk" / f"particles_{k:05d}.vtp")
    c = yu_cover.cover(tmp_path)
    assert c["widths_after_3"][0.5] == pytest.approx(1 / 3) and c["widths_after_4"][0.5] == pytest.approx(0.25 / 0.45)
    yu_cover.main([tmp_path])
    out = capsys.readouterr().out
    assert "| after dump 3 |" in out and "0.33 (seed 001: 0.33)" in out and "0.56 (seed 001: 0.50)" in out


def _write_ring_scene(d, name, seed, span, offset_m):
    """A single delivery scene in folder d: 3600 unit masses evenly over an arc of `span` rad at
    r = 2.1 m, and a summary.json with its name, seed and recorded centroid offset."""
    d.mkdir()
    (d / "case.toml").write_text(CASE)
    phi = (np.arange(3600) + 0.5) * span / 3600
    with h5py.File(d / "delivery.h5", "w") as f:
        g = f.create_group("records")
        g["x_m"], g["y_m"], g["mass_kg"] = 2.1 * np.cos(phi), 2.1 * np.sin(phi), np.ones(3600)
        g["time_s"] = np.linspace(0.0, 10.0, 3600)
    (d / "summary.json").write_text(json.dumps({"name": name, "seed": seed,
                                                "delivery": {"centroid_offset_m": offset_m}}))
    return d


def test_seed_pair_rows_give_each_scene_its_own_figures(tmp_path):
    """docs/tata_seed_pairs.py: a single scene folder gives one row.  Unit masses evenly round a
    full ring at r = 2.1 m have CoV 0 at every sector count and no radial spread; the same number
    evenly round half the ring fills half the sectors equally, so CoV = std/mean = 1 (population
    std) at 36, 12 and 6 sectors.  Seed and name come from the scene's summary.json."""
    tata_seed_pairs = _load("tata_seed_pairs")
    full = _write_ring_scene(tmp_path / "full", "tata-d1-rockbox", 7, 2.0 * np.pi, 0.25)
    half = _write_ring_scene(tmp_path / "half", "tata-d1-hybrid", 8, np.pi, 0.25)
    rows = tata_seed_pairs.main([full, half]).splitlines()[2:]
    cells = [[c.strip() for c in r.strip("|").split("|")] for r in rows]
    assert cells[0][:5] == ["tata-d1-rockbox", "7", "0.0000 (0.0000)", "0.0000 (0.0000)", "0.0000 (0.0000)"]
    assert cells[0][7:] == ["0.000", "0.2500"]             # radial spread at one radius; the recorded offset
    assert cells[1][:5] == ["tata-d1-hybrid", "8", "1.0000 (1.0000)", "1.0000 (1.0000)", "1.0000 (1.0000)"]

    # two rings of unequal mass tell the columns apart: 3600 parcels round r = 1.0 m (CoV 0) and
    # 360 round half of r = 3.0 m (CoV 1): mean ring CoV 0.5, mass-weighted 360/3960; excess CoV
    # takes off the counting floor sqrt((36 - 1)/360) of the half ring (tata_rings docstring)
    d = tmp_path / "mixed"
    d.mkdir()
    (d / "case.toml").write_text(CASE)
    phi = np.concatenate([(np.arange(3600) + 0.5) * 2.0 * np.pi / 3600, (np.arange(360) + 0.5) * np.pi / 360])
    r = np.concatenate([np.full(3600, 1.0), np.full(360, 3.0)])
    with h5py.File(d / "delivery.h5", "w") as f:
        g = f.create_group("records")
        g["x_m"], g["y_m"], g["mass_kg"] = r * np.cos(phi), r * np.sin(phi), np.ones(r.size)
        g["time_s"] = np.linspace(0.0, 10.0, r.size)
    (d / "summary.json").write_text(json.dumps({"name": "mixed", "seed": 9, "delivery": {"centroid_offset_m": 0.0}}))
    mixed = [c.strip() for c in tata_seed_pairs.main([d]).splitlines()[2].strip("|").split("|")]
    w = 360 / 3960
    assert mixed[2:5] == [f"{w:.4f} (0.5000)"] * 3
    assert mixed[5] == f"{w:.4f}"                                   # 20 rings × 36
    assert mixed[6] == f"{w * np.sqrt(1.0 - 35 / 360):.4f}"         # excess CoV, 10 × 36


def test_seed_pair_ring_table_gives_each_rings_cov_and_mass_share(tmp_path):
    """docs/tata_seed_pairs.py --rings: 3600 unit masses round r = 2.1 m (ring 2.05–2.46 m of
    10 to 4.1 m) and 1200 round half of r = 3.0 m (ring 2.87–3.28 m): CoV 0 and 1, mass shares
    75 % and 25 %; the rings without mass show a dash."""
    tata_seed_pairs = _load("tata_seed_pairs")
    d = tmp_path / "two-rings"
    d.mkdir()
    phi = np.concatenate([(np.arange(3600) + 0.5) * 2.0 * np.pi / 3600, (np.arange(1200) + 0.5) * np.pi / 1200])
    r = np.concatenate([np.full(3600, 2.1), np.full(1200, 3.0)])
    with h5py.File(d / "delivery.h5", "w") as f:
        g = f.create_group("records")
        g["x_m"], g["y_m"], g["mass_kg"] = r * np.cos(phi), r * np.sin(phi), np.ones(r.size)
    (d / "summary.json").write_text(json.dumps({"name": "two-rings", "seed": 5}))
    lines = tata_seed_pairs.rings_table([d, d]).splitlines()
    assert lines[0].startswith("| ring [m] | two-rings 5: CoV (mass share) | two-rings 5:")
    rows = {ln.split("|")[1].strip(): [c.strip() for c in ln.strip("|").split("|")[1:]] for ln in lines[2:]}
    assert len(rows) == 10
    assert rows["2.05–2.46"] == ["0.000 (75.0 %)"] * 2
    assert rows["2.87–3.28"] == ["1.000 (25.0 %)"] * 2
    assert rows["0.00–0.41"] == ["— (0 %)"] * 2


def test_seed_pairs_by_scene_pools_the_seeds_of_each_name(tmp_path):
    """docs/tata_seed_pairs.py --by-scene: two seeds of a full ring at r = 2.1 m (CoV 0) with
    recorded centroid offsets 0.25 and 0.35 m, two seeds of a half ring (CoV 1) with 0.10 m each.
    By hand: CoV means 0 and 1, difference −1 ± 0; offsets 0.30 (0.25–0.35) and 0.10, difference
    +0.20 ± sqrt(0.005/2 + 0/2) = 0.05 (sample variance of 0.25, 0.35 is 0.005)."""
    tata_seed_pairs = _load("tata_seed_pairs")

    def write(name, seed, span, offset_m):
        return _write_ring_scene(tmp_path / f"{name}-{seed}", name, seed, span, offset_m)

    dirs = [write("hybrid", 1, 2 * np.pi, 0.25), write("rockbox", 2, np.pi, 0.10),
            write("hybrid", 3, 2 * np.pi, 0.35), write("rockbox", 4, np.pi, 0.10)]
    lines = tata_seed_pairs.by_scene(dirs).splitlines()
    assert lines[0] == ("| measure | hybrid (n = 2): mean (range) | rockbox (n = 2): mean (range) "
                        "| hybrid − rockbox ± standard error |")
    rows = {ln.split("|")[1].strip(): [c.strip() for c in ln.strip("|").split("|")[1:]] for ln in lines[2:]}
    assert len(rows) == len(tata_seed_pairs.COLUMNS)
    assert rows["mass-weighted CoV, 10 × 36"] == ["0.0000 (0.0000–0.0000)", "1.0000 (1.0000–1.0000)",
                                                  "-1.0000 ± 0.0000"]
    assert rows["centroid offset [m]"] == ["0.3000 (0.2500–0.3500)", "0.1000 (0.1000–0.1000)",
                                           "+0.2000 ± 0.0500"]
    # one seed of a name: no standard error, and with three names no difference column
    assert tata_seed_pairs.by_scene(dirs[:3]).splitlines()[-1].endswith("| +0.2000 |")
    assert not any("±" in ln for ln in tata_seed_pairs.by_scene(dirs[:3]).splitlines()[2:])
    three = write("straight", 5, np.pi, 0.5)
    assert "−" not in tata_seed_pairs.by_scene(dirs + [three]).splitlines()[0]


def test_dem_runs_figure_measures_each_run_against_the_profile_model_and_the_last(tmp_path, capsys):
    """docs/make_dem_runs_figure.py: two 'runs' that are the profile model's own run of the case,
    the second 0.1 m higher everywhere, are 0 and 0.1 m from the profile model and 0.1 m apart."""
    import shutil
    case = ROOT / "cases" / "demo.toml"
    text = case.read_text().replace("cycles = 10", "cycles = 1")
    (tmp_path / "c.toml").write_text(text)
    mod = _load("make_dem_runs_figure")
    prof = _load("make_dem_profile_figure")
    s = prof.profile_for_dumps(text, 2, tmp_path / "made")
    shutil.copytree(tmp_path / "made" / "profile", tmp_path / "a")
    for d in s["dumps"]:
        d["surface"]["z_m"] = [z + 0.1 for z in d["surface"]["z_m"]]
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "summary.json").write_text(json.dumps(s))
    assert mod.main(["--case", str(tmp_path / "c.toml"), "--runs", str(tmp_path / "a"), str(tmp_path / "b"),
                     "--out", str(tmp_path / "f.png"), "--work", str(tmp_path / "w")]) == 0
    out = capsys.readouterr().out
    assert out.count("a: from the profile model 0.000 m") == 2
    assert out.count("from b 0.100 m") == 2 and out.count("b: from the profile model 0.100 m") == 2
    assert (tmp_path / "f.png").stat().st_size > 1000


def _dem_checkpoint(path, pid, dump_id, xyz, mass):
    with h5py.File(path, "w") as f:
        g = f.create_group("particles")
        g["pid"], g["dump_id"] = np.asarray(pid, np.int64), np.asarray(dump_id, np.int32)
        g["position_m"], g["mass_kg"] = np.asarray(xyz, float), np.asarray(mass, float)


def test_coke_collapse_switch_replaces_or_adds_the_key():
    """docs/coke_collapse.py: model.coke_collapse as the loaded case reads it, whether the text
    had the key, had [model] without it, or had no [model]."""
    from cases import loads_case
    mod = _load("coke_collapse")
    text = (ROOT / "cases" / "demo.toml").read_text()
    assert "coke_collapse = true" in text
    without_key = text.replace("coke_collapse = true\n", "")
    assert "coke_collapse" not in without_key
    start = text.index("\n[model]")
    end = text.index("\n[", start + 1)
    without_table = text[:start] + text[end:]
    assert "[model]" not in without_table
    for t in (text, without_key, without_table):
        for on in (True, False):
            assert loads_case(mod.with_collapse(t, on)).model.coke_collapse is on


def test_coke_moves_takes_the_descents_radial_part_out(tmp_path):
    """docs/coke_collapse.py, coke_moves on two hand-made checkpoints of the demo throat
    (R = 5.4 m, wall flaring below z = -3 m at 82 deg).  Parcels of coke dump 1: A moves 0.5 m
    inward (the ore's push) into r < 1.1 m; B moves 0.1 m inward (under the 0.2 m threshold);
    C is pushed 0.25 m inward and descends from the throat into the shaft, where the flaring
    wall (xi = r / r_w(z) kept) makes its r grow: its r ends 0.04 m further out, yet it moved
    in; D leaves (not matched).  The ore parcel E of dump 2 is not coke."""
    from cases import load_case
    from charging.geometry import Throat
    mod = _load("coke_collapse")
    throat = Throat.from_case(load_case(ROOT / "cases" / "demo.toml").furnace)
    z_low = -6.0
    r_c = 3.75 * throat.wall_radius(z_low) / throat.radius_m
    assert r_c > 4.0
    _dem_checkpoint(tmp_path / "a.h5", [1, 2, 3, 4], [1, 1, 1, 1],
                    [[1.4, 0, -2.0], [0, 3.0, -2.0], [4.0, 0, -2.0], [0, -2.0, -2.0]], [10.0, 20.0, 30.0, 40.0])
    _dem_checkpoint(tmp_path / "b.h5", [1, 2, 3, 5], [1, 1, 1, 2],
                    [[0.9, 0, -2.5], [0, 2.9, -2.5], [r_c, 0, z_low], [0, 0.5, -2.0]], [10.0, 20.0, 30.0, 50.0])
    c = mod.coke_moves(tmp_path / "a.h5", tmp_path / "b.h5", 1, throat, 0.2, 1.1)
    assert c["matched"] == 3
    assert c["moved_in"] == 2 and c["moved_in_kg"] == 40.0 and c["moved_in_to_centre"] == 1
    assert c["centre_before_kg"] == 0.0 and c["centre_after_kg"] == 10.0
    assert c["dr_p1_m"] == pytest.approx(-0.5 + 0.02 * 0.25, abs=1e-9)   # numpy's linear percentile of (-0.5, -0.25, -0.1)


def test_coke_collapse_script_prints_both_profile_runs_and_scales_a_sector_to_the_furnace(tmp_path, capsys):
    """docs/coke_collapse.py end to end: a 'DEM run' of the 180-degree demo-dem (its case_file)
    whose summary is the profile model's own run of one demo cycle and whose checkpoints are
    the hand-made pair above: the mixed layer's line, the moved coke doubled to the furnace
    (2 x 40 kg), and the gas rows of the two profile runs, which differ."""
    import shutil
    mod = _load("coke_collapse")
    prof = _load("make_dem_profile_figure")
    text = (ROOT / "cases" / "demo.toml").read_text().replace("cycles = 10", "cycles = 1")
    (tmp_path / "c.toml").write_text(text)
    s = prof.profile_for_dumps(text, 2, tmp_path / "made")
    run = tmp_path / "dem"
    shutil.copytree(tmp_path / "made" / "profile", run)
    s["case_file"] = str(ROOT / "cases" / "demo-dem.toml")
    (run / "summary.json").write_text(json.dumps(s))
    (run / "checkpoints").mkdir(exist_ok=True)
    r_c = 3.75 * (5.4 + 3.0 / np.tan(np.radians(82.0))) / 5.4
    _dem_checkpoint(run / "checkpoints" / "dem_00001.h5", [1, 2, 3], [1, 1, 1],
                    [[1.4, 0, -2.0], [0, 3.0, -2.0], [4.0, 0, -2.0]], [10.0, 20.0, 30.0])
    _dem_checkpoint(run / "checkpoints" / "dem_00002.h5", [1, 2, 3], [1, 1, 1],
                    [[0.9, 0, -2.5], [0, 2.9, -2.5], [r_c, 0, -6.0]], [10.0, 20.0, 30.0])
    assert mod.main(["--case", str(tmp_path / "c.toml"), "--runs", str(run), "--work", str(tmp_path / "w")]) == 0
    out = capsys.readouterr().out
    assert "profile model's mixed layer:" in out
    assert "dem: 2 of 3 coke parcels moved inward (80 kg; 1 of them now inside 1.1 m); coke inside 1.1 m 0 -> 20 kg" in out
    rows = [line for line in out.splitlines() if "coke collapse o" in line]
    assert len(rows) == 2 and rows[0].split()[4:] != rows[1].split()[4:]


def test_dem_packing_blend_is_the_grid_mixing_rule():
    """docs/dem_packing.py case_porosity: a cell of 0.3 m3 of ore bed at 0.40 and 0.7 m3 of coke
    bed at 0.50 holds 0.18 + 0.35 m3 of solid, so eps = 0.47, at f = 0.18 / 0.53."""
    mod = _load("dem_packing")
    assert mod.case_porosity(np.array([0.18 / 0.53]), 0.40, 0.50)[0] == pytest.approx(0.47, abs=1e-12)
    assert mod.case_porosity(np.array([0.0, 1.0]), 0.40, 0.50).tolist() == pytest.approx([0.50, 0.40])


def _profile_gas_run(tmp_path):
    """(run folder, summary) of the profile model's one demo cycle without coke collapse (so no
    mixed layer: every cell's porosity is the case's blend), its gas solved after dump 2, made
    as docs/make_dem_profile_figure.py makes it, with the summary's case_file set."""
    prof = _load("make_dem_profile_figure")
    collapse = _load("coke_collapse")
    text = collapse.with_collapse((ROOT / "cases" / "demo.toml").read_text().replace("cycles = 10", "cycles = 1"), False)
    (tmp_path / "c.toml").write_text(text)
    s = prof.profile_for_dumps(text, 2, tmp_path / "made")
    run = tmp_path / "made" / "profile"
    s["case_file"] = str(tmp_path / "c.toml")
    (run / "summary.json").write_text(json.dumps(s))
    return run, s


def test_dem_packing_gives_back_the_profile_models_gas_where_the_parcels_are_its_cells(tmp_path):
    """docs/dem_packing.py on the profile model's run of one demo cycle (no mixed layer, so
    every cell's porosity is the case's blend), with all burden cells of the gas dump marked as
    parcel cells: the case-porosity solve is the stored one; made 0.05 denser, the stored solve
    moves off and the case-porosity solve gives it back.  (The stored solve is within 0.1 % of
    the run's, not equal: the profile path solves the layer stack in series inside a cell, the
    DEM path and this script the cell's blend.)"""
    import h5py as h5
    mod = _load("dem_packing")
    run, s = _profile_gas_run(tmp_path)
    dp = s["cycles"][0]["pressure_drop_pa"]
    with h5.File(run / "run.h5", "a") as f:
        c = f["dumps/00002/cells"]
        burden = c["burden_fraction"][:] > 0
        c["from_particles"] = burden.astype(np.int8)
    (row,) = mod.packing_runs(run)
    base = row["solves"]["stored"]["pressure_drop_pa"]
    assert row["dump"] == 2 and row["record"]["pressure_drop_pa"] == pytest.approx(dp)
    assert base == pytest.approx(dp, rel=1e-3)
    assert row["solves"]["case porosity"]["pressure_drop_pa"] == pytest.approx(base, rel=1e-9)
    with h5.File(run / "run.h5", "a") as f:
        c = f["dumps/00002/cells"]
        eps = c["porosity"][:]
        c["porosity"][...] = np.where(burden, eps - 0.05, eps)
    (row,) = mod.packing_runs(run)
    assert row["solves"]["stored"]["pressure_drop_pa"] > 1.2 * base
    assert row["solves"]["case porosity"]["pressure_drop_pa"] == pytest.approx(base, rel=1e-9)
    assert row["solves"]["case porosity where denser"]["pressure_drop_pa"] == pytest.approx(base, rel=1e-9)


def test_sector_surface_reads_half_a_bed_as_the_full_bed_with_30_degree_cells(tmp_path, capsys):
    """docs/sector_surface.py on hand-made checkpoints: a rough bed of spheres (tops spread
    normally, sd 0.05 m, about 0.35 m above the base) over the 5.4 m throat as the 'full run'
    (demo-dem-360's case) and its half as the '180-degree sector run' (demo-dem's case).  With
    30-degree cells the half holds the full bed's volume (within 2 %); with 12 cells over the
    half its maximum reads lower, and so does its volume."""
    mod = _load("sector_surface")
    rng = np.random.default_rng(5)
    n = 20 * 24 * 12
    r = np.sqrt(rng.uniform(0.0, 5.4**2, n))
    th = rng.uniform(0.0, 2.0 * np.pi, n)
    pos = np.column_stack([r * np.cos(th), r * np.sin(th), -1.2 + rng.normal(0.0, 0.05, n)])
    for name, case, keep in (("full", "demo-dem-360.toml", np.ones(n, bool)), ("sector", "demo-dem.toml", th < np.pi)):
        d = tmp_path / name / "checkpoints"
        d.mkdir(parents=True)
        with h5py.File(d / "dem_00001.h5", "w") as f:
            f["particles/position_m"], f["particles/radius_m"] = pos[keep], np.full(int(keep.sum()), 0.05)
        (tmp_path / name / "summary.json").write_text(json.dumps({"case_file": str(ROOT / "cases" / case),
                                                                  "dumps": [{}]}))
    full = mod.estimates(tmp_path / "full" / "checkpoints" / "dem_00001.h5", 360.0, 5.4, 24)
    half = mod.estimates(tmp_path / "sector" / "checkpoints" / "dem_00001.h5", 180.0, 5.4, 24)
    v = {k: mod.volume_above_m3(full["r_m"], e[rule], -1.5, 5.4)
         for k, e, rule in (("full", full, "30-deg cells"), ("half30", half, "30-deg cells"), ("half12", half, "12 cells"))}
    area = np.pi * 5.4**2
    assert 0.35 * area < v["full"] < 0.55 * area     # the tops' maxima: above the mean top (-1.15 m), within 4 sd of it
    assert v["half30"] == pytest.approx(v["full"], rel=0.02)
    assert v["half12"] < 0.97 * v["full"]
    assert mod.main(["--sector-run", str(tmp_path / "sector"), "--full-run", str(tmp_path / "full")]) == 0
    assert "dump 1:" in capsys.readouterr().out


def test_sector_stream_compares_runs_with_the_mean_of_the_full_runs(tmp_path, capsys):
    """docs/sector_stream.py on hand-made checkpoints: two 'full-furnace' beds A and B, each
    repeated over both halves of the furnace (so a half read as a 180-degree sector reads as the
    whole), and a 'sector run' that is A's half with every parcel at r = 0.9-4.05 m raised by
    0.1 m (whole surface bins).  Against the mean of A and B the two full runs scatter equally
    and oppositely, and the sector run reads A's difference + 0.1 m at r = 1-3.9 m and A's own
    outside 4 m; the descent column is the next dump's wait."""
    mod = _load("sector_stream")
    rng = np.random.default_rng(7)
    n = 20 * 24 * 6

    def half_bed():
        r = np.sqrt(rng.uniform(0.0, 5.4**2, n))
        th = rng.uniform(0.0, np.pi, n)
        return r, th, -1.2 + rng.normal(0.0, 0.05, n)

    def write(name, case, r, th, z):
        d = tmp_path / name / "checkpoints"
        d.mkdir(parents=True)
        with h5py.File(d / "dem_00001.h5", "w") as f:
            f["particles/position_m"] = np.column_stack([r * np.cos(th), r * np.sin(th), z])
            f["particles/radius_m"] = np.full(len(r), 0.05)
        (tmp_path / name / "summary.json").write_text(json.dumps({
            "case_file": str(ROOT / "cases" / case), "dumps": [{"wait_s": 0.0}, {"wait_s": 300.0}],
            "cycles": [{"pressure_drop_pa": 3000.0, "centre_flow_index": 1.5, "wall_flow_index": 0.9}]}))

    a, b = half_bed(), half_bed()
    for name, (r, th, z) in (("A", a), ("B", b)):
        write(name, "demo-dem-360.toml", np.tile(r, 2), np.concatenate([th, th + np.pi]), np.tile(z, 2))
    r, th, z = a
    write("S", "demo-dem.toml", r, th, z + np.where((r >= 0.9) & (r < 4.05), 0.1, 0.0))
    full = [mod.read_run(tmp_path / k) for k in ("A", "B")]
    rows = {row["run"]: row for row in mod.compare(full, [mod.read_run(tmp_path / "S")], 24, 1.0, 3.9, 4.0, -1.5)}
    assert rows["A"]["mid_mean_m"] == pytest.approx(-rows["B"]["mid_mean_m"], abs=1e-12)
    assert abs(rows["A"]["mid_mean_m"]) > 1e-4                     # the two beds differ
    assert rows["S"]["mid_mean_m"] == pytest.approx(rows["A"]["mid_mean_m"] + 0.1, abs=1e-9)
    assert rows["S"]["out_mean_m"] == pytest.approx(rows["A"]["out_mean_m"], abs=1e-9)
    assert rows["S"]["next_wait_s"] == 300.0 and not rows["S"]["full"] and rows["A"]["full"]
    assert mod.main(["--full-runs", str(tmp_path / "A"), str(tmp_path / "B"), "--runs", str(tmp_path / "S")]) == 0
    out = capsys.readouterr().out
    assert "dump 1  S" in out and "3,000, 1.50 / 0.90" in out


def test_centre_flow_splices_find_the_field_that_moves_the_centre_flow_index(tmp_path):
    """docs/centre_flow.py on two copies of the profile model's run of one demo cycle, the
    second with its porosity 0.06 lower in the columns r < 0.2 R (the centre zone).  Each
    stored solve gives its run's recorded figures back; the denser centre lowers the centre
    flow index; splicing the second run's porosity alone into the first inside 0.2 R gives the
    second run's figures, its diameter alone the first's; spliced only out to 0.1 R it is in
    between.  A third copy under a lower surface: its surface spliced into the first is that
    run (the same cells: the same pressure drop, another centre flow index)."""
    import h5py as h5
    import shutil
    mod = _load("centre_flow")
    ref, s = _profile_gas_run(tmp_path)
    run = tmp_path / "dense"
    shutil.copytree(ref, run)
    with h5.File(run / "run.h5", "a") as f:
        c = f["dumps/00002/cells"]
        rc = 0.5 * (c["r_edges_m"][1:] + c["r_edges_m"][:-1])
        inner = rc < 0.2 * c["r_edges_m"][-1]
        c["porosity"][...] = np.where(inner[:, None] & (c["burden_fraction"][:] > 0), c["porosity"][:] - 0.06, c["porosity"][:])
    res = mod.solves(ref, run)
    rows = res["solves"]
    assert res["dump"] == 2
    a, b = rows["reference as stored"], rows["run as stored"]
    assert a["pressure_drop_pa"] == pytest.approx(s["cycles"][0]["pressure_drop_pa"], rel=1e-3)
    # not equal: the profile path solves a cell's layer stack in series, the script the cell's blend
    assert a["centre_flow_index"] == pytest.approx(res["recorded"]["reference"]["centre_flow_index"], rel=3e-3)
    assert b["centre_flow_index"] < a["centre_flow_index"] - 0.05
    assert rows["reference, the run's surface"] == pytest.approx(a, rel=1e-12)    # the copy kept the surface
    edges = [k for k in rows if k.startswith("run's porosity r < ")]
    r02 = [k for k in edges if float(k.split("< ")[1].split()[0]) >= 0.2 * 5.4 * 0.999][0]
    r01 = edges[0]
    assert rows[r02] == pytest.approx(b, rel=1e-9)
    assert rows[r02.replace("porosity", "Sauter diameter")] == pytest.approx(a, rel=1e-9)
    assert b["centre_flow_index"] < rows[r01]["centre_flow_index"] < a["centre_flow_index"]
    # a copy with the same cells under a surface 0.3 m lower: the surface splice is that run
    low = tmp_path / "low"
    shutil.copytree(ref, low)
    with h5.File(low / "run.h5", "a") as f:
        f["dumps/00002/tops_z_m"][-1] -= 0.3
    moved = mod.solves(ref, low)["solves"]
    spliced = moved["reference, the run's surface"]
    assert spliced == pytest.approx(moved["run as stored"], rel=1e-12)
    assert spliced["pressure_drop_pa"] == pytest.approx(a["pressure_drop_pa"], rel=1e-12)     # the same cells
    assert abs(spliced["centre_flow_index"] - a["centre_flow_index"]) > 1e-3                  # another probe
    # by depth: at the case's 0.5 m the stored solves again; 1 m deeper the index is another
    depth = mod.by_depth([ref, run], [0.5, 1.5])
    assert depth[0.5] == pytest.approx({str(ref): a["centre_flow_index"], str(run): b["centre_flow_index"]}, rel=1e-12)
    assert abs(depth[1.5][str(ref)] - a["centre_flow_index"]) > 1e-3


def test_transition_compares_the_two_starts(tmp_path, capsys):
    """docs/transition.py on 4 cycles of the demo: the table has a row per collapse setting and
    mass, the from-run start's first step is a change from the base run's last cycle, and the
    figure is written."""
    mod = _load("transition")
    fig = tmp_path / "t.png"
    assert mod.main(["--masses", "108", "--work", str(tmp_path / "w"), "--base-cycles", "3", "--cycles", "4",
                     "--figure", str(fig)]) == 0
    out = capsys.readouterr().out
    rows = [ln for ln in out.splitlines() if ln.startswith("| on |") or ln.startswith("| off |")]
    assert len(rows) == 2 and fig.stat().st_size > 10_000
    moved = json.loads((tmp_path / "w" / "from-108-on" / "summary.json").read_text())
    assert moved["from_run"]["cycles"] == 3 and moved["cycles"][0]["change_from_previous"]["stock_line_m"] > 0


def test_flight_drag_effect_measures_both_ways(capsys):
    """docs/flight_drag_effect.py on 2 cycles of the demo: a row per notch, material and gas
    velocity, the shift 0 for no material, and the run pair's figures printed."""
    mod = _load("flight_drag_effect")
    assert mod.main(["--cycles", "2"]) == 0
    out = capsys.readouterr().out
    rows = [ln for ln in out.splitlines() if ln.startswith("| ") and "°" in ln]
    assert len(rows) == 3 * 3 * 3
    sphere, lump = ([float(ln.split("|")[k]) for ln in rows] for k in (-3, -2))
    assert all(abs(x) > 0.0 for x in sphere) and max(abs(x) for x in lump) < 300.0
    assert sum(abs(x) for x in lump) > sum(abs(x) for x in sphere)      # a lump drags more
    assert "after 2 cycles, drag (sphere) on against off" in out and "drag (haider_levenspiel) on" in out


def test_dem_drag_contact_notes_each_parcels_release_first_contact_and_leaves_the_run_as_it_was():
    """docs/dem_drag_contact.py's watch on an engine: a sphere dropped 0.98 m onto a floor beside a
    resting one (older: not watched) is seen released in its first block, last free in the block
    before t = sqrt(2h/g) and touching in the block after; the watched run ends where the same run
    unwatched ends, to the bit."""
    from charging.dem import ContactRegistry, Engine, Material, PairModel, Particles, Plane
    mod = _load("dem_drag_contact")
    mat, wall = Material("coke", 1.0e7, 0.25, 1050.0), Material("wall", 1.0e7, 0.25, 7800.0)
    model = PairModel("hertz", "tsuji", "mindlin", "none", restitution=0.3, friction=0.5)
    reg = ContactRegistry([mat, wall], pairs={("coke", "coke"): model, ("coke", "wall"): model})
    floor = [Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), material="wall")]
    ends = []
    for watched in (True, False):
        eng = Engine(Particles.create([[0.0, 0.0, 0.0199]], 0.02, 1050.0), reg, walls=floor, dt_s=1e-5,
                     overlap_guard=0.5)
        log = mod.ContactLog(eng) if watched else log
        eng.add_particles(Particles.create([[0.5, 0.0, 1.0]], 0.02, 1050.0))
        eng.run(46003)
        ends.append(eng.particles.by_pid("position_m"))
    assert np.array_equal(*ends)
    rows = log.rows(np.array([1]))
    t_hit = np.sqrt(2.0 * 0.98 / 9.81)
    block = mod.BLOCK_STEPS * 1e-5
    assert rows["release"][0, 0] == pytest.approx(block) and rows["release"][0, 3] < 1.0
    assert rows["release"][0, 7:] == pytest.approx([0.02, 1050.0 * np.pi / 6.0 * 0.04**3])
    assert t_hit - block < rows["free"][0, 0] <= t_hit < rows["contact"][0, 0] <= t_hit + block
    assert rows["contact"][0, 3] < 0.02 < rows["free"][0, 3]
    assert log.pid0 == 1 and np.isnan(log.release[1:]).all()      # the resting sphere is not watched


def test_dem_drag_contact_shifts_are_mass_weighted_per_class():
    """The report's shifts on hand-made runs: every parcel 10 mm further out at its first contact
    and 20 mm at rest in the second run gives 10 and 20 mm in each class and for the dump, and
    its run-out 10 mm shorter; its impact at 8 m/s against 10."""
    mod = _load("dem_drag_contact")
    n = 6
    rel = np.zeros((n, 9))
    rel[:, 1], rel[:, 7], rel[:, 8] = 2.0, [0.01, 0.01, 0.01, 0.02, 0.02, 0.02], [1, 2, 3, 8, 16, 24]
    con = np.zeros((n, 7))
    con[:, 1] = np.linspace(3.0, 4.0, n)
    rest = np.zeros((n, 3))
    rest[:, 0] = np.linspace(2.5, 3.5, n)
    free = np.zeros((n, 7))
    free[:, 6] = -10.0
    off = {"pid": np.arange(n), "release": rel, "free": free, "contact": con, "rest_m": rest,
           "coarse_grain": np.full(n, 2.0)}
    on = dict(off, contact=con + [0, 0.01, 0, 0, 0, 0, 0], rest_m=rest + [0.02, 0, 0], free=free * 0.8)
    rows = mod.shifts(off, on)
    assert [r["class_mm"] for r in rows] == [10.0, 20.0, "all"]
    for r in rows:
        assert r["contact_shift_mm"] == pytest.approx(10.0) and r["rest_shift_mm"] == pytest.approx(20.0)
        assert r["rest_moved_median_mm"] == pytest.approx(20.0)
        assert (r["impact_speed_off_m_s"], r["impact_speed_other_m_s"]) == pytest.approx((10.0, 8.0))
        assert (r["runout_off_m"], r["runout_other_m"]) == pytest.approx((-0.5, -0.49))
    assert rows[0]["rest_r_off_m"] == pytest.approx(np.average(rest[:3, 0], weights=[1, 2, 3]))


def test_dem_drag_contact_flight_share_is_zero_in_a_gas_of_no_density_and_the_ode_check_reads_the_flight():
    """The flight's own share in a gas of almost no density (the ODE's flight against the parabola
    in closed form, to the same height): 0 to 1e-6 m; in the demo's gas a 10 mm sinter lump lands
    inward.  The ODE check of a parcel whose last free state is the ODE's own flight reads 0."""
    from charging.dem.gas_drag import drag_table
    from charging.flight_drag import FlightDrag, flight
    mod = _load("dem_drag_contact")
    rad, rho = 0.06, 3300.0
    mass = rho * 4.0 / 3.0 * np.pi * rad**3
    release = np.array([[80.0, 3.0, 0.4, 2.0, 5.0, 2.0, -3.0, rad, mass]])
    contact = np.array([[80.4, 0, 0, -0.6, 0, 0, 0]])
    off = {"release": release, "contact": contact, "coarse_grain": np.array([12.0]), "sphericity": np.array([0.65])}
    for rho_g, mu, expect in ((1e-9, 1e-12, "zero"), (2.1, 2.2e-5, "inward")):
        on = dict(off, drag_table=drag_table(1, {0: (12.0, 0.65)}, rho_g, mu, 0.85))
        shift = mod.flight_shift_m(off, on, 0)
        assert abs(shift) < 1e-6 if expect == "zero" else shift < -0.01
    r0, z, ur, ut, vz = mod._released(off, 0)
    fl = flight(r0, z, ur, ut, vz, FlightDrag(0.01, rho, 2.1, 2.2e-5, 0.85, 0.65), z - 50.0, 1e3)
    st = fl.state(0.3)
    on = dict(off, drag_table=drag_table(1, {0: (12.0, 0.65)}, 2.1, 2.2e-5, 0.85),
              free=np.array([[80.3, st[0], st[1], st[2], *st[3:]]]))
    # the release state is in the furnace's frame, the ODE's in the release's radial plane: a radius
    assert mod.ode_check(on)["max_abs_mm"] < 1e-6


def test_dem_scatter_compares_the_samples_with_other_seeds(tmp_path):
    """docs/dem_scatter.py: the other seeds' stock-line differences against the sampled run
    (hand-made summaries), refused for a sample of another cycle or a run of the same seed."""
    mod = _load("dem_scatter")

    def run(name, seed, z_last):
        d = tmp_path / name
        d.mkdir()
        dumps = [{"surface": {"radii_m": [0.0, 1.0], "z_m": [1.0, 1.0]}, "mass_kg": 5.0,
                  "dem": {"parcel_mass_removed_kg": 0.0}},
                 {"surface": {"radii_m": [0.0, 1.0], "z_m": z_last}, "mass_kg": 5.0,
                  "dem": {"parcel_mass_removed_kg": 0.0}}]
        (d / "summary.json").write_text(json.dumps({"case": "c", "seed": seed, "radii_m": [0.0, 1.0], "dumps": dumps,
                                                    "cycles": [{"lo_lc": [None, 1.0]}]}))
        return d

    base = run("a", 1, [1.5, 1.2])
    other = run("b", 2, [1.4, 1.25])
    same = run("c", 1, [1.5, 1.2])
    sample = {"stock_line_m": 0.03, "lo_lc": 0.1, "bed_gain": 0.0, "pressure_drop_rel": None,
              "stock_line_diff_m": [0.03, 0.0], "stream": 1, "nudge_m": 0.0}
    f = tmp_path / "s.json"
    f.write_text(json.dumps({"cycle": 1, "run": str(base), "vary": "stream", "lead": 0, "radii_m": [0.0, 1.0],
                             "samples": [sample]}))
    p = mod.panel(f"t|1|{f}|{other}")
    assert p["seeds"][0]["stock_line_diff_m"] == pytest.approx([-0.1, 0.05])
    assert p["seeds"][0]["stock_line_m"] == pytest.approx(0.1) and p["sets"][0]["label"] == "stream, lead 0"
    with pytest.raises(SystemExit, match="not another seed"):
        mod.panel(f"t|1|{f}|{same}")
    with pytest.raises(SystemExit, match="measures cycle 1, not 2"):
        mod.panel(f"t|2|{f}|{other}")
    mod.figure([p], tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 0


def test_lo_lc_floor_takes_the_ratios_again_at_each_floor(tmp_path):
    """docs/lo_lc_floor.py on two hand-made runs of demo-dem-quick (coke parcels of 0.15 m): a
    station with 10 mm of coke sets the figures at the 1 mm floor and drops out at half a parcel."""
    mod = _load("lo_lc_floor")

    def run(name, seed, cokes):
        d = tmp_path / name
        d.mkdir()
        cycles = [{"ore_thickness_m": [0.2, 0.3], "coke_thickness_m": c} for c in cokes]
        (d / "summary.json").write_text(json.dumps({"seed": seed, "case_file": str(ROOT / "cases" / "demo-dem-quick.toml"),
                                                    "cycles": cycles}))
        return d

    a = run("a", 1, [[0.01, 0.15], [0.1, 0.15]])      # Lo/Lc [20, 2], [2, 2]
    b = run("b", 2, [[0.1, 0.1], [0.1, 0.2]])         # Lo/Lc [2, 3], [2, 1.5]
    runs = [mod._read(a), mod._read(b)]
    assert runs[0]["d_m"] == pytest.approx(0.15)
    low, half = mod.by_factor(runs, 0.0), mod.by_factor(runs, 0.5)
    assert low["floor_m"] == 1e-3 and half["floor_m"] == pytest.approx(0.075)
    assert low["periodic"]["largest"] == pytest.approx(18.0) and low["seeds"]["largest"] == pytest.approx(18.0)
    assert half["periodic"]["largest"] == pytest.approx(1.5) and half["periodic"]["median"] == pytest.approx(0.75)
    assert half["seeds"]["largest"] == pytest.approx(1.0) and half["stations"] == pytest.approx(7 / 8)
    thin = mod.pairs(runs)["bins"][0]                 # the thinner coke under a quarter parcel
    assert thin["n"] == 2 and thin["largest"] == pytest.approx(18.0)
    assert mod.main([str(a), str(b), "--figure", str(tmp_path / "f.png"), "--json", str(tmp_path / "f.json")]) == 0
    assert json.loads((tmp_path / "f.json").read_text())["by_factor"][2]["factor"] == 0.5


def test_bits_by_target_counts_the_figures_that_differ():
    """docs/bits_by_target.py's comparison on two hand-made summaries: wall times and provenance
    are not figures; a changed surface height and a changed count are, and the largest
    stock-line change is the surface's."""
    mod = _load("bits_by_target")

    def summary(z, steps, wall):
        return {"case_file": "x.toml", "threads": 1, "environment": {"numpy": "2"},
                "dumps": [{"wall_s": wall, "surface": {"z_m": z}, "dem": {"wall_s": wall, "steps": steps}}],
                "cycles": [{"wall_s": wall, "lo_lc": [None, 2.0]}]}

    a = summary([0.0, 0.5], 10, 1.0)
    same = mod.compare(a, summary([0.0, 0.5], 10, 7.0) | {"threads": 2, "environment": {"numpy": "3"}})
    assert same == {"bits_equal": True, "figures": 5, "figures_differ": 0, "first_differ": None,
                    "stock_line_max_dz_m": 0.0}
    other = mod.compare(a, summary([0.0, 0.5 + 2e-3], 11, 1.0))
    assert not other["bits_equal"] and other["figures_differ"] == 2
    assert other["first_differ"] == "dumps[0].dem.steps" and other["stock_line_max_dz_m"] == pytest.approx(2e-3)


def test_lo_lc_bins_reads_each_cycles_layers_off_the_checkpoints_parcels(tmp_path):
    """docs/lo_lc_bins.py on two hand-made runs of demo-dem-quick (two dumps a cycle): lattice
    layers of spheres, coke 0.1 m and ore 0.2 m in one run, coke 0.125 m and ore 0.2 m in the
    other.  Every cell agrees, so each bin's Lo/Lc is 2 and 1.6 and its standard error 0; and
    the recorded mode reads summary.json's lo_lc and lo_lc_se."""
    mod = _load("lo_lc_bins")
    g = np.arange(-0.95, 1.0, 0.1)
    x, y = [a.ravel() for a in np.meshgrid(g, g)]
    x, y = x[np.hypot(x, y) < 1.0], y[np.hypot(x, y) < 1.0]

    def run(name, seed, coke_m, se):
        d = tmp_path / name
        (d / "checkpoints").mkdir(parents=True)
        layers = [(0, 0.0), (1, coke_m), (2, coke_m + 0.2)]
        with h5py.File(d / "checkpoints" / "dem_00002.h5", "w") as f:
            f["particles/position_m"] = np.concatenate([np.column_stack([x, y, np.full(len(x), z)]) for _, z in layers])
            f["particles/radius_m"] = np.full(3 * len(x), 0.05)
            f["particles/dump_id"] = np.concatenate([np.full(len(x), k) for k, _ in layers])
        (d / "summary.json").write_text(json.dumps({
            "seed": seed, "case_file": str(ROOT / "cases" / "demo-dem-quick.toml"),
            "cycles": [{"lo_lc": [None, 0.2 / coke_m], "lo_lc_se": [None, se]}]}))
        return d

    a, b = run("a", 1, 0.1, 0.3), run("b", 2, 0.125, 0.4)
    ra = mod.run_bins(a, 5, 0.5)
    np.testing.assert_allclose(ra["lo_lc"][0], 2.0, atol=1e-12)
    np.testing.assert_allclose(ra["se"][0], 0.0, atol=1e-12)
    row = mod.between_seeds([ra, mod.run_bins(b, 5, 0.5)])
    assert row["pairs"] == 5 and row["median_abs_diff"] == pytest.approx(0.4)
    assert row["median_from_se"] == pytest.approx(0.0, abs=1e-9) and row["bins_with_lo_lc"] == 1.0
    rec = mod.recorded([a, b])
    assert rec["pairs"] == 1 and rec["median_abs_diff"] == pytest.approx(0.4)
    assert rec["median_from_se"] == pytest.approx(0.674 * 0.5)
    assert mod.main([str(a), str(b), "--bins", "5", "--recorded", "--json", str(tmp_path / "x.json")]) == 0
    assert json.loads((tmp_path / "x.json").read_text())["by_bins"][0]["bins"] == 5
