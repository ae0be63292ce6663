"""coupling.records: the caveat on a DEM sector's centre flow index; the coke floor of Lo/Lc and O/C."""

import numpy as np
import pytest

from cases import load_case, loads_case
from coupling.records import (MIN_COKE_M, coke_parcel_diameter_m, cycle_record, cycle_thickness, lo_lc_at_floor,
                              lo_lc_min_coke_m, sector_centre_warning, stations)
from gasflow.solution import CENTRE_RADIUS_FRACTION

from .conftest import ROOT
from .helpers import demo_case, flare_throat, layered_burden


def test_a_full_furnace_has_no_caveat():
    assert sector_centre_warning(0.0, 1.85) is None


def test_the_caveat_says_how_much_of_the_centre_zone_the_pole_fill_covers():
    zone = CENTRE_RADIUS_FRACTION * 1.85                     # mio-1to3: 0.37 m
    whole = sector_centre_warning(0.43, 1.85)                # its 180-degree sector's fill
    assert f"r < {zone:.2f} m" in whole and "all of that" in whole and "filled_below_m = 0.43 m" in whole
    part = sector_centre_warning(0.61, 5.4)                  # demo-dem: a 1.08 m zone
    assert "r < 1.08 m" in part and "r < 0.61 m of that" in part and "dem.sector_deg = 360" in part


# ---- the floor of Lo/Lc and O/C: coke at least min_coke_m thick ---------------------------


def test_the_coke_parcel_diameter_is_the_coarse_grained_mass_mean_of_the_coke():
    # demo-dem: coke 30/45/60 mm at 0.3/0.4/0.3 by mass, coarse_grain 6 -> 6 x 45 mm
    assert coke_parcel_diameter_m(load_case(ROOT / "cases" / "demo-dem.toml")) == pytest.approx(0.27)
    # demo-dem-quick: 30/45 mm at 0.5/0.5, coarse_grain 4 -> 4 x 37.5 mm
    quick = load_case(ROOT / "cases" / "demo-dem-quick.toml")
    assert coke_parcel_diameter_m(quick) == pytest.approx(0.15)
    assert lo_lc_min_coke_m(quick) == pytest.approx(quick.dem.lo_lc_min_coke_parcels * 0.15)


def test_the_fast_path_keeps_its_1_mm_floor_and_a_zero_factor_gives_it_on_the_dem_path():
    assert lo_lc_min_coke_m(demo_case()) == MIN_COKE_M
    text = (ROOT / "cases" / "demo-dem-quick.toml").read_text().replace("[dem]\n", "[dem]\nlo_lc_min_coke_parcels = 0\n", 1)
    assert lo_lc_min_coke_m(loads_case(text, "quick.toml")) == MIN_COKE_M


def test_a_floor_drops_exactly_the_stations_with_thinner_coke_and_keeps_the_rest_as_they_were():
    b = layered_burden(flare_throat())
    radii = stations(b, 21)
    coke = cycle_thickness(b, 1, radii)["coke_m"]
    floor = float(np.median(coke))                  # half the stations either side
    base, floored = cycle_record(b, 1, radii), cycle_record(b, 1, radii, floor)
    assert 0 < np.sum(coke < floor) < len(coke)
    for key in ("lo_lc", "o_c"):
        for c, a, f in zip(coke, base[key], floored[key]):
            assert a is not None
            assert f == (None if c < floor else a)


def test_lo_lc_taken_again_at_a_floor_is_what_the_record_gives_at_it():
    b = layered_burden(flare_throat())
    radii = stations(b, 21)
    floor = float(np.median(cycle_thickness(b, 1, radii)["coke_m"]))
    at_1mm, at_floor = cycle_record(b, 1, radii), cycle_record(b, 1, radii, floor)
    assert lo_lc_at_floor(at_1mm, floor) == at_floor["lo_lc"]          # exactly: the thicknesses are kept
    assert lo_lc_at_floor(at_floor, MIN_COKE_M) == at_1mm["lo_lc"]
