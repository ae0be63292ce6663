"""Smoke tests for coupling.plots: PNGs exist, are readable, and no temp files stay."""

import matplotlib.image as mpimg
import numpy as np
import pytest

from coupling import plots

WALL_R = np.array([2.0, 2.0, 3.0, 3.0])
WALL_Z = np.array([4.0, 2.5, 1.0, 0.0])


def _layers():
    r = np.linspace(0.0, 2.5, 26)
    z = 0.2 * r  # slope of the first stock line
    layers, mats = [], ["coke", "sinter", "coke", "pellet", "mixed", "limestone"]
    for j, m in enumerate(mats):
        top = z + 0.4 + 0.1 * np.sin(3 * r + j)
        if m == "mixed":
            top[:5] = np.nan  # partial layer: gap near the axis
        layers.append({"r_m": r, "z_top_m": top, "z_bottom_m": z, "material": m, "dump": j})
        z = np.where(np.isfinite(top), top, z)
    return layers


def _check_png(path):
    assert path.exists() and path.suffix == ".png" and path.stat().st_size > 1000
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
    assert img[..., :3].std() > 0.01  # not blank
    assert not [p for p in path.parent.iterdir() if ".tmp" in p.name]


@pytest.mark.parametrize("mirror", [True, False])
def test_burden_section(tmp_path, mirror):
    out = plots.plot_burden_section(tmp_path / "burden.png", _layers(), WALL_R, WALL_Z,
                                    title="burden after 6 dumps", mirror=mirror)
    _check_png(out)


def test_material_colors():
    c = plots.material_colors(["coke", "sinter", "coke", "o_pellet", "mixed", "quartz", "c_nut"])
    assert list(c) == ["coke", "sinter", "o_pellet", "mixed", "quartz", "c_nut"]
    assert c["coke"] != c["c_nut"] and c["sinter"] != c["o_pellet"]
    assert c["mixed"].startswith("#ff")


def test_curves_with_gaps_and_ref(tmp_path):
    r = np.linspace(0, 3, 31)
    a = np.sin(r)
    a[10:14] = np.nan
    out = plots.plot_curves(tmp_path / "ore_coke_ratio", r, {"model": a, "measured": np.cos(r)},
                            ylabel="O/C ratio (-)", title="radial O/C", ref=0.5)
    assert out.name == "ore_coke_ratio.png"
    _check_png(out)
    with pytest.raises(ValueError):
        plots.plot_curves(tmp_path / "bad.png", r, {"x": a[:5]}, ylabel="x (-)")


def _spy_axes(monkeypatch) -> dict:
    """What the next figure's axes show, read as it is saved (the save releases the figure):
    {axes label: {"xlim", "ylim", "yticks", "legend", "texts"}}."""
    seen = {}
    save = plots.save_png

    def spy(fig, path):
        fig.canvas.draw()
        for a in fig.axes:
            legend = a.get_legend()
            seen[a.get_label()] = {"xlim": a.get_xlim(), "ylim": a.get_ylim(), "yticks": list(a.get_yticks()),
                                   "legend": [t.get_text() for t in legend.get_texts()] if legend else [],
                                   "texts": [t.get_text() for t in a.texts]}
        return save(fig, path)

    monkeypatch.setattr(plots, "save_png", spy)
    return seen


def test_curves_without_a_value_keep_the_stations_axis_and_say_so(tmp_path, monkeypatch):
    """Lo/Lc at a floor no station's coke reaches (dem.lo_lc_min_coke_parcels = 10): every value
    is None, and the figure still spans the stations and says that none has a value."""
    axes = _spy_axes(monkeypatch)
    r = np.linspace(0, 3, 11)
    plots.plot_curves(tmp_path / "lo_lc", r, {"cycle 1": np.full(11, np.nan)}, "Lo/Lc (-)")
    (ax,) = axes.values()
    assert ax["xlim"] == (0.0, 3.0)
    assert ax["texts"] == ["no station has a value"]


def test_curves_with_error_bars_draw_them_where_given(tmp_path, monkeypatch):
    """plot_curves' errors: ±1 bars on a curve's points where the error is a number (a DEM
    cycle's lo_lc_se), none on a curve without errors; the y range holds the bars."""
    axes = _spy_axes(monkeypatch)
    r = np.linspace(0, 1, 6)
    y = np.array([np.nan, 1.0, 1.2, 1.1, 0.9, 1.0])
    e = np.array([np.nan, 0.5, np.nan, 0.3, 0.2, 0.1])
    plots.plot_curves(tmp_path / "lo_lc", r, {"cycle 1": y, "cycle 2": y + 0.1}, "Lo/Lc (-)",
                      errors={"cycle 1": e})
    (ax,) = axes.values()
    assert ax["ylim"][0] <= 0.5 and ax["ylim"][1] >= 1.5          # the largest bar: 1.0 ± 0.5
    assert ax["legend"] == ["cycle 1", "cycle 2"]


def test_cycle_curves_of_many_cycles(tmp_path):
    """A run of 500 cycles gets one figure of normal size with a colour bar, not a legend of 500."""
    r = np.linspace(0, 3, 11)
    y = np.array([np.sin(r) * (1 + 1 / k) for k in range(1, 501)])
    y[3, 2:4] = np.nan
    out = plots.plot_cycle_curves(tmp_path / "lo_lc", r, list(range(1, 501)), y, "Lo/Lc (-)", title="by cycle")
    _check_png(out)
    assert mpimg.imread(out).shape[0] < 1000     # the legend of 500 made it 3,491 px tall at 160 cycles
    with pytest.raises(ValueError):
        plots.plot_cycle_curves(tmp_path / "bad", r, [1, 2], y[:3], "x (-)")


def test_the_cycle_colour_bar_names_whole_cycles(tmp_path, monkeypatch):
    """22 cycles: the colour bar's ticks are cycle numbers (matplotlib's own choice was 2.5, 5.0, ...)."""
    axes = _spy_axes(monkeypatch)
    r = np.linspace(0, 3, 11)
    plots.plot_cycle_curves(tmp_path / "c", r, list(range(1, 23)), np.outer(np.arange(1, 23), r), "x (-)")
    ticks = [t for t in axes["<colorbar>"]["yticks"] if 1 <= t <= 22]
    assert len(ticks) >= 3 and all(float(t).is_integer() for t in ticks)


def test_the_periodic_approach(tmp_path, monkeypatch):
    """Changes over their tolerances on a log axis down to the floor (a change of 0, a repeat to
    rounding, is drawn there); a measure no cycle has (None: no gas solve) is left out of the
    legend; changes that do not match the cycles are refused."""
    axes = _spy_axes(monkeypatch)
    ch = {"stock_line_m": [0.5, 0.02, 0.0], "bed_gain": [0.4, 2e-4, -1e-15], "pressure_drop_rel": [None] * 3}
    tol = {"stock_line_m": 0.01, "bed_gain": 1e-3, "pressure_drop_rel": 0.005}
    out = plots.plot_periodic_approach(tmp_path / "p", [2, 3, 4], ch, tol, from_cycle=4, title="approach")
    _check_png(out)
    assert axes[""]["ylim"][0] == pytest.approx(0.5 * plots.PERIODIC_FLOOR)
    assert axes[""]["ylim"][1] >= 50.0             # stock line 0.5 m over 0.01 m
    assert [t.split(" ")[0] for t in axes[""]["legend"]] == ["stock_line_m", "bed_gain", "within", "periodic"]
    with pytest.raises(ValueError):
        plots.plot_periodic_approach(tmp_path / "bad", [2, 3], ch, tol)


def test_stock_lines(tmp_path):
    r = np.linspace(0, 2.5, 20)
    lines = [(r, 1.0 + 0.2 * r + 0.3 * j, "coke" if j % 2 else "sinter") for j in range(6)]
    out = plots.plot_stock_lines(tmp_path / "stock.png", lines, WALL_R, WALL_Z, title="stock lines")
    _check_png(out)


def test_the_stock_line_figure_shows_the_surfaces_not_the_whole_wall(tmp_path, monkeypatch):
    """A deep domain (wall to z = -9 m) and surfaces near the top: the view starts at the axis
    and ends at the wall, and reaches from just below the lowest surface to just above the
    throat top (it showed r from -4 to 10 m and the surfaces in a corner)."""
    axes = _spy_axes(monkeypatch)
    wall_r, wall_z = np.array([5.4, 5.4, 6.2]), np.array([1.0, -3.0, -9.0])
    r = np.linspace(0, 5.4, 11)
    lines = [(r, -4.0 + 0.6 * r, "coke"), (r, -3.6 + 0.55 * r, "sinter")]
    plots.plot_stock_lines(tmp_path / "s.png", lines, wall_r, wall_z)
    view = axes[""]
    assert view["xlim"][0] == 0.0 and 5.4 < view["xlim"][1] < 6.0
    assert -4.6 < view["ylim"][0] < -4.0 and 1.0 < view["ylim"][1] < 1.5
