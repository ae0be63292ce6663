"""coupling.lo_lc_error: the delta method's standard error of Lo/Lc against many draws of cells."""

import numpy as np
import pytest


def test_the_standard_error_of_lo_lc_is_the_spread_of_the_ratio_over_many_draws_of_the_cells():
    """The delta method's standard error of a ratio of two means (lo_lc_error.lo_lc_standard_error)
    against the law it approximates: 20,000 draws of a bin's 12 cells from a bivariate normal
    (ore 0.30 ± 0.04 m, coke 0.15 ± 0.02 m, correlation -0.3); the standard deviation of their
    ratios of means against the mean of the formula's figure over the draws."""
    from coupling.lo_lc_error import lo_lc_standard_error
    rng = np.random.default_rng(11)
    mean, sd, rho = np.array([0.30, 0.15]), np.array([0.04, 0.02]), -0.3
    cov = np.array([[sd[0] ** 2, rho * sd[0] * sd[1]], [rho * sd[0] * sd[1], sd[1] ** 2]])
    cells = rng.multivariate_normal(mean, cov, size=(20000, 12))
    ore, coke = cells[..., 0], cells[..., 1]
    ratios = ore.mean(axis=1) / coke.mean(axis=1)
    se = lo_lc_standard_error(ore, coke, 1e-3)
    assert np.mean(se) == pytest.approx(np.std(ratios, ddof=1), rel=0.03)
    # the textbook value at the true moments: sqrt((s_o² − 2R s_oc + R² s_c²) / n) / c̄
    r = mean[0] / mean[1]
    exact = np.sqrt((cov[0, 0] - 2 * r * cov[0, 1] + r * r * cov[1, 1]) / 12) / mean[1]
    assert np.std(ratios, ddof=1) == pytest.approx(exact, rel=0.03)


def test_the_standard_error_is_nan_without_two_cells_or_below_the_floor_and_zero_where_the_cells_agree():
    from coupling.lo_lc_error import lo_lc_standard_error
    nan = np.nan
    ore = np.array([[0.2, 0.2, 0.2], [0.2, nan, nan], [0.2, 0.3, 0.1], [0.0, 0.0, 0.0]])
    coke = np.array([[0.1, 0.1, 0.1], [0.1, 0.1, 0.1], [0.01, 0.02, 0.03], [0.1, 0.2, 0.3]])
    se = lo_lc_standard_error(ore, coke, 0.05)
    assert se[0] == 0.0 and np.isnan(se[1]) and np.isnan(se[2])
    assert se[3] == 0.0                       # no ore in any cell: Lo/Lc is 0 in every one


def test_a_stations_standard_error_is_the_spread_of_its_interpolated_ratio_over_many_draws():
    """station_standard_error between two bins (0.25 m wide, centres 0.125 and 0.375 m) against
    20,000 draws of both bins' 12 cells: at r = 0.1875 m the station's thicknesses are 3/4 of the
    inner bin's means and 1/4 of the outer's; the standard deviation of its ratio over the draws
    against the mean of the formula's figure.  At a bin's centre and beyond the end bins it is
    that bin's own; with no bin, NaN."""
    from coupling.lo_lc_error import bin_moments, lo_lc_standard_error, station_standard_error
    rng = np.random.default_rng(5)
    n = 20000
    ore = np.stack([rng.normal(0.30, 0.05, (n, 12)), rng.normal(0.20, 0.03, (n, 12))], axis=1)    # (draw, bin, cell)
    coke = np.stack([rng.normal(0.15, 0.02, (n, 12)), rng.normal(0.12, 0.02, (n, 12))], axis=1)
    ob, cb = ore.mean(axis=2), coke.mean(axis=2)
    ratio = (0.75 * ob[:, 0] + 0.25 * ob[:, 1]) / (0.75 * cb[:, 0] + 0.25 * cb[:, 1])
    radii = np.array([0.0, 0.125, 0.1875, 0.6])
    got = np.array([station_standard_error(bin_moments(o, c, 1e-3), 0.5, radii) for o, c in zip(ore[:2000], coke[:2000])])
    assert np.mean(got[:, 2]) == pytest.approx(np.std(ratio, ddof=1), rel=0.04)
    own = np.array([lo_lc_standard_error(o, c, 1e-3) for o, c in zip(ore[:50], coke[:50])])
    np.testing.assert_allclose(got[:50, 0], own[:, 0], rtol=1e-12)         # inside the first centre: flat
    np.testing.assert_allclose(got[:50, 1], own[:, 0], rtol=1e-12)         # at it
    np.testing.assert_allclose(got[:50, 3], own[:, 1], rtol=1e-12)         # beyond the last
    assert np.mean(got[:, 2]) < np.mean(own[:, 0])                          # two bins' cells: less than one's
    assert np.isnan(station_standard_error(np.full((3, 5), np.nan), 1.0, np.array([0.5]))).all()
