"""PNG plots of the throat burden, radial profiles and stock lines (matplotlib, Agg).

Each function writes one PNG atomically (temp file + ``os.replace``) and returns its path.
Figures are built with the object API on an Agg canvas, so no GUI or pyplot state is used.
"""

from __future__ import annotations

import os
import secrets
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

if "matplotlib.pyplot" not in sys.modules:  # never switch (and close figures of) a running pyplot
    matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

__all__ = ["material_colors", "plot_burden_section", "plot_curves", "plot_cycle_curves", "plot_periodic_approach",
           "plot_stock_lines", "plot_trajectories"]

DPI = 120
_COKE = ["#262626", "#595959", "#0d0d0d", "#808080"]
_ORE = ["#8b3a1e", "#a0522d", "#6e2a14", "#b5653d"]
_MIXED = ["#ff8c00", "#ffa940", "#d97400"]
_ORE_KEYS = ("ore", "sinter", "pellet", "o_")
_WALL_STYLE = dict(color="#3a5fcd", lw=2.0)


def _family(name: str) -> str:
    n = name.lower()
    if "mixed" in n:
        return "mixed"
    if any(k in n for k in _ORE_KEYS):
        return "ore"
    if "coke" in n or n.startswith("c_"):
        return "coke"
    return "other"


def material_colors(names: Sequence[str]) -> dict[str, str | tuple]:
    """Colour per distinct name, in first-appearance order: coke (or ``c_*``) dark greys,
    ore-like (``ore``/``sinter``/``pellet``/``o_``) reddish browns, ``mixed`` orange,
    anything else from tab10 (viridis beyond 10)."""
    distinct = list(dict.fromkeys(names))
    shades = {"coke": _COKE, "ore": _ORE, "mixed": _MIXED}
    used = {"coke": 0, "ore": 0, "mixed": 0}
    others = [n for n in distinct if _family(n) == "other"]
    cmap = matplotlib.colormaps["tab10" if len(others) <= 10 else "viridis"]
    out: dict[str, str | tuple] = {}
    for n in distinct:
        fam = _family(n)
        if fam == "other":
            j = others.index(n)
            out[n] = cmap(j if len(others) <= 10 else j / max(len(others) - 1, 1))
        else:
            out[n] = shades[fam][used[fam] % len(shades[fam])]
            used[fam] += 1
    return out


def _new_axes(figsize=(8.0, 5.0)):
    fig = Figure(figsize=figsize, dpi=DPI)
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot()


def save_png(fig: Figure, path: str | os.PathLike) -> Path:
    """Save ``fig`` atomically as PNG (``.png`` appended if missing) and release it."""
    path = Path(path)
    if path.suffix.lower() != ".png":
        path = path.with_name(path.name + ".png")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{secrets.token_hex(4)}.png")
    try:
        fig.savefig(tmp, format="png", dpi=DPI, bbox_inches="tight")
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    finally:
        fig.clear()
    return path


def _draw_wall(ax, wall_r_m, wall_z_m, mirror: bool) -> None:
    wr = np.asarray(wall_r_m, dtype=float)
    wz = np.asarray(wall_z_m, dtype=float)
    ax.plot(wr, wz, label="wall", **_WALL_STYLE)
    if mirror:
        ax.plot(-wr, wz, **_WALL_STYLE)


def plot_burden_section(
    path: str | os.PathLike,
    layers: Sequence[Mapping],
    wall_r_m,
    wall_z_m,
    title: str = "",
    mirror: bool = True,
) -> Path:
    """Vertical section of the burden: each layer dict {"r_m", "z_top_m", "z_bottom_m",
    "material", "dump"} (bottom first) is filled between its bottom and top curves,
    coloured by material; the wall (wall_r_m, wall_z_m) is drawn as a line; ``mirror``
    also draws the -r side. NaN in a layer's curves leaves a gap."""
    fig, ax = _new_axes((8.0, 6.0))
    colors = material_colors([str(L["material"]) for L in layers])
    for L in layers:
        r = np.asarray(L["r_m"], dtype=float)
        top = np.asarray(L["z_top_m"], dtype=float)
        bot = np.asarray(L["z_bottom_m"], dtype=float)
        c = colors[str(L["material"])]
        sides = (r, -r) if mirror else (r,)
        for rs in sides:
            ax.fill_between(rs, bot, top, color=c, linewidth=0, zorder=1)
            ax.plot(rs, top, color="white", lw=0.4, alpha=0.6, zorder=2)  # layer boundaries
    _draw_wall(ax, wall_r_m, wall_z_m, mirror)
    if mirror:
        ax.axvline(0.0, color="0.5", lw=0.6, ls="-.", zorder=0)
    handles = [Patch(facecolor=c, label=m) for m, c in colors.items()]
    handles.append(Line2D([], [], label="wall", **_WALL_STYLE))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("radius r (m)")
    ax.set_ylabel("height z (m)")
    if title:
        ax.set_title(title)
    return save_png(fig, path)


def plot_curves(
    path: str | os.PathLike,
    radii_m,
    curves: Mapping[str, np.ndarray],
    ylabel: str,
    title: str = "",
    ref: float | None = None,
    errors: Mapping[str, np.ndarray] | None = None,
) -> Path:
    """Overlaid radial profiles (one line per label) over ``radii_m``; NaN values are gaps;
    ``ref`` draws a dashed horizontal reference line; ``errors`` (by label, NaN: none) draws
    ±1 error bars on a curve's points. ``ylabel`` should carry its unit."""
    fig, ax = _new_axes()
    r = np.asarray(radii_m, dtype=float)
    for label, y in curves.items():
        y = np.asarray(y, dtype=float)
        if y.shape != r.shape:
            raise ValueError(f"curve {label!r}: shape {y.shape}, radii {r.shape}")
        line, = ax.plot(r, y, lw=1.5, marker="o", ms=2.5, label=str(label))  # markers keep isolated points
        e = None if errors is None else errors.get(label)
        if e is not None and np.isfinite(np.asarray(e, float)).any():
            ax.errorbar(r, y, yerr=np.nan_to_num(np.asarray(e, float)), fmt="none", ecolor=line.get_color(),
                        elinewidth=0.8, capsize=2.0, alpha=0.7)
    if ref is not None:
        ax.axhline(float(ref), color="k", ls="--", lw=1.0, label=f"reference {ref:g}")
    if r.size > 1:
        ax.set_xlim(float(r.min()), float(r.max()))
    if curves and not any(np.isfinite(np.asarray(y, float)).any() for y in curves.values()):
        ax.text(0.5, 0.5, "no station has a value", transform=ax.transAxes, ha="center", va="center")
    ax.set_xlabel("radius r (m)")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title)
    if curves or ref is not None:
        ax.legend(loc="best", fontsize="small")
    return save_png(fig, path)


def plot_cycle_curves(
    path: str | os.PathLike,
    radii_m,
    cycles: Sequence[int],
    values,
    ylabel: str,
    title: str = "",
) -> Path:
    """Radial profiles of many cycles (``values``: one row per cycle over ``radii_m``; NaN a
    gap): every cycle a thin line coloured by its number on a colour bar, the last one bold
    black in the legend.  For a run of more cycles than a legend can name (plot_curves), so
    that the approach to the periodic state is seen and the figure's cost is one LineCollection
    however many cycles."""
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize
    r = np.asarray(radii_m, dtype=float)
    y = np.asarray(values, dtype=float)
    c = np.asarray(cycles, dtype=float)
    if y.ndim != 2 or y.shape != (len(c), len(r)):
        raise ValueError(f"values of shape {y.shape}: expected ({len(c)}, {len(r)}), a row per cycle")
    fig, ax = _new_axes()
    norm = Normalize(c.min(), max(c.max(), c.min() + 1))
    lines = LineCollection([np.column_stack([r, row]) for row in y], cmap="viridis", norm=norm, lw=0.7, alpha=0.8)
    lines.set_array(c)
    ax.add_collection(lines)
    ax.plot(r, y[-1], color="k", lw=2.0, marker="o", ms=3, label=f"cycle {int(c[-1])} (last)")
    finite = y[np.isfinite(y)]
    if finite.size:
        pad = 0.05 * max(float(np.ptp(finite)), 1e-9)
        ax.set_ylim(float(finite.min()) - pad, float(finite.max()) + pad)
    ax.set_xlim(float(r.min()), float(r.max()))
    fig.colorbar(lines, ax=ax, label="cycle", ticks=MaxNLocator(integer=True))   # cycles are whole numbers
    ax.set_xlabel("radius r (m)")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title)
    ax.legend(loc="best", fontsize="small")
    return save_png(fig, path)


PERIODIC_FLOOR = 1e-6   # plot_periodic_approach: changes below this share of their tolerance are drawn on it


def plot_periodic_approach(
    path: str | os.PathLike,
    cycles: Sequence[int],
    changes: dict[str, Sequence[float | None]],
    tolerances: dict[str, float],
    from_cycle: int | None = None,
    title: str = "",
) -> Path:
    """Each cycle's change against the cycle before over its tolerance (coupling.periodic:
    ``changes[name][i]`` for ``cycles[i]``, None where a cycle has none), on a log scale with
    the line at 1 where a change is within its tolerance, and the first periodic cycle
    marked.  The measures have their own units; over their tolerances they share one axis.
    A change under PERIODIC_FLOOR of its tolerance (a repeat to rounding) is drawn on the floor."""
    fig, ax = _new_axes()
    c = np.asarray(cycles, dtype=float)
    for name, vals in changes.items():
        if len(vals) != len(c):
            raise ValueError(f"{name}: {len(vals)} changes for {len(c)} cycles")
        y = np.array([np.nan if v is None else abs(float(v)) / tolerances[name] for v in vals])
        if np.isfinite(y).any():
            ax.semilogy(c, np.maximum(y, PERIODIC_FLOOR), marker="o", ms=3, lw=1.2,
                        label=f"{name} (tolerance {tolerances[name]:g})")
    ax.axhline(1.0, color="k", lw=1.0, ls="--", label="within tolerance below")
    if from_cycle is not None:
        ax.axvline(from_cycle, color="0.35", lw=1.2, ls=":", label=f"periodic from cycle {from_cycle}")
    ax.set_ylim(bottom=0.5 * PERIODIC_FLOOR)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("cycle")
    ax.set_ylabel("|change from the cycle before| / tolerance (-)")
    ax.grid(True, which="major", alpha=0.3)
    if title:
        ax.set_title(title)
    ax.legend(loc="best", fontsize="small")
    return save_png(fig, path)


def _finish_section(fig, ax, path, title: str) -> Path:
    """An (r, z) view true to scale, its labels, grid, title and legend, saved."""
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("radius r (m)")
    ax.set_ylabel("height z (m)")
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False, fontsize="small")
    return save_png(fig, path)


def plot_stock_lines(
    path: str | os.PathLike,
    lines: Sequence[tuple[np.ndarray, np.ndarray, str]],
    wall_r_m,
    wall_z_m,
    title: str = "",
) -> Path:
    """Burden top surfaces as thin lines (r_m, z_m, label), one colour and one legend entry
    per label (material names get the material palette), with the wall line."""
    fig, ax = _new_axes((8.0, 6.0))
    colors = material_colors([str(lab) for _, _, lab in lines])
    seen: set[str] = set()
    for r, z, lab in lines:
        lab = str(lab)
        ax.plot(np.asarray(r, float), np.asarray(z, float), color=colors[lab], lw=0.8,
                label=None if lab in seen else lab)
        seen.add(lab)
    _draw_wall(ax, wall_r_m, wall_z_m, mirror=False)
    # the view: the surfaces and the throat above them, not the whole domain's wall (whose depth
    # shrank the surfaces to a corner); true to scale, the axes sized to it
    z_all = np.concatenate([np.asarray(z, float).ravel() for _, z, _ in lines] or [np.zeros(1)])
    z_all = z_all[np.isfinite(z_all)]
    wr, wz = np.asarray(wall_r_m, float), np.asarray(wall_z_m, float)
    pad = 0.1 * float(wr.min())        # margins in proportion to the throat: a lab rig as a furnace
    z_lo = float(z_all.min()) - pad if z_all.size else float(wz.min())
    z_hi = max(float(wz.max()), float(z_all.max()) if z_all.size else float(wz.max())) + 0.6 * pad
    z_lo = max(z_lo, float(wz.min()) - 0.2 * pad)
    order = np.argsort(wz)
    in_view = (wz >= z_lo) & (wz <= z_hi)
    r_hi = max(float(wr[in_view].max()) if in_view.any() else 0.0, float(np.interp(z_lo, wz[order], wr[order])))
    ax.set_xlim(0.0, 1.04 * r_hi)
    ax.set_ylim(z_lo, z_hi)
    return _finish_section(fig, ax, path, title)


def plot_trajectories(
    path: str | os.PathLike,
    streams: Sequence[dict],
    surface_r_m,
    surface_z_m,
    wall_r_m,
    wall_z_m,
    title: str = "",
) -> Path:
    """The chute at each notch of the program (grey, pivot to tip) and the centre stream line
    from its tip to the stock line (one colour per material, its notch written at the landing),
    over the stock line (black) and the wall: the ``stream_paths`` of charging/profile.py."""
    fig, ax = _new_axes((8.0, 6.0))
    colors = material_colors([st["material"] for st in streams])
    seen: set[str] = set()
    for st in streams:
        ax.plot(st["chute_r_m"], st["chute_z_m"], color="0.6", lw=1.6, solid_capstyle="round")
        mat = st["material"]
        ax.plot(st["r_m"], st["z_m"], color=colors[mat], lw=1.0, label=None if mat in seen else mat)
        seen.add(mat)
        ax.annotate(str(st["notch"]), (st["r_m"][-1], st["z_m"][-1]), textcoords="offset points",
                    xytext=(0, 4 if mat == streams[0]["material"] else -10), ha="center", fontsize=7,
                    color=colors[mat])
    ax.plot(surface_r_m, surface_z_m, color="k", lw=1.0, label="stock line")
    _draw_wall(ax, wall_r_m, wall_z_m, mirror=False)
    z_top = max(max(max(st["chute_z_m"]) for st in streams), float(np.max(wall_z_m)))
    z_low = float(np.min(surface_z_m))
    pad = 0.05 * (z_top - z_low)
    ax.set_ylim(z_low - 2 * pad, z_top + pad)
    wr, wz = np.asarray(wall_r_m, float), np.asarray(wall_z_m, float)
    ax.set_xlim(0.0, 1.04 * float(wr[wz >= z_low - 2 * pad].max() if (wz >= z_low - 2 * pad).any() else wr.max()))
    return _finish_section(fig, ax, path, title)

