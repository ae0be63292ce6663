"""coupling.records.sector_centre_warning: the caveat on a DEM sector's centre flow index."""

from coupling.records import sector_centre_warning
from gasflow.solution import CENTRE_RADIUS_FRACTION


def test_a_full_furnace_has_no_caveat():
    assert sector_centre_warning(0.0, 1.85) is None


def test_the_caveat_says_how_much_of_the_centre_zone_the_pole_fill_covers():
    zone = CENTRE_RADIUS_FRACTION * 1.85                     # mio-1to3: 0.37 m
    whole = sector_centre_warning(0.43, 1.85)                # its 180-degree sector's fill
    assert f"r < {zone:.2f} m" in whole and "all of that" in whole and "filled_below_m = 0.43 m" in whole
    part = sector_centre_warning(0.61, 5.4)                  # demo-dem: a 1.08 m zone
    assert "r < 1.08 m" in part and "r < 0.61 m of that" in part and "dem.sector_deg = 360" in part
