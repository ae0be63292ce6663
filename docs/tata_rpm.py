"""Does seed 003's asymmetry need rings that do not close?  A series' scenes at several chute speeds.

    .venv/bin/python docs/tata_rpm.py [RESULTS_DIR ...] [--series d2] [--out PNG]
        # default: results/tata-rpm results/tata-fine  ->  docs/figures/tata_d2_rpm.png
    .venv/bin/python docs/tata_rpm.py --series d1     # results/tata-rpm results/tata-cg2 -> tata_d1_rpm.png

D2 (seed 003 Table 4) puts 12 or 13 % of a 60 s charge at each of eight angles: 7.2–7.8 s,
against one revolution of 7.5 s at seed 003's 8 rpm, so each angle's ring is laid about once
round and closes.  cases/tata/rpm/ runs the same 5× scenes (cases/tata/fine/) at 6 and 10 rpm,
where each angle gets 0.72–0.78 and 1.20–1.30 revolutions; it also holds D1 and D5 at 2×
(cases/tata/cg2/) at 6 rpm.  For every `<scene>/` under the folders whose name starts with
`tata-<series>-` (`summary.json`, `case.toml`, `delivery.h5`, as
`bfsim run` writes them) this prints the revolutions per angle (its share of the charge time
× rpm / 60, the move to it included) and their distance from a whole number (the part of a
ring laid twice or not at all), and the symmetry figure: mean ring CoV, its counting floor and
the CoV in excess of it, mass-weighted ring CoV at 36 and 12 sectors (docs/tata_resolution.py)
and the offset of the mass centroid from the axis.  It draws the delivered-mass maps, rows
straight, hybrid, rock-box chute, columns the chute speeds.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import re
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

CHUTES = ("straight", "hybrid", "rockbox")


def _sibling(name):
    spec = importlib.util.spec_from_file_location(name, Path(__file__).with_name(f"{name}.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


tata_resolution = _sibling("tata_resolution")
make_tata_figure = _sibling("make_tata_figure")


def revolutions(case: dict) -> list[float]:
    """Revolutions of the chute during each angle's share of the charge time (0 % angles left out)."""
    ch = case["charge"]
    total_s = ch["mass_t"] / ch["rate_t_s"]
    return [w / 100.0 * total_s * case["chute"]["rpm"] / 60.0 for w in ch["weight_percent"] if w > 0]


def scene_row(d: Path, chute: str, case: dict) -> dict:
    s = json.loads((d / "summary.json").read_text())
    dl = s["delivery"]
    revs = revolutions(case)
    fig = tata_resolution.figures(d / "delivery.h5")
    return {"scene": d.name, "dir": d, "chute": chute, "rpm": float(case["chute"]["rpm"]),
            "revs": revs, "gap": max(abs(r - round(r)) for r in revs),
            "mean_cov": dl["mean_cov"], "counting": dl["mean_cov_counting"],
            "excess": make_tata_figure.excess_cov(dl), "mw36": fig[36][1], "mw12": fig[12][1],
            "offset_m": dl["centroid_offset_m"], "cpu_s": s.get("cpu_s", float("nan"))}


def collect(folders, series: str = "d2") -> list[dict]:
    """One row per (chute, rpm), from the first folder that holds a scene of the series for it."""
    rows, seen = [], set()
    for folder in folders:
        for d in sorted(Path(folder).glob(f"tata-{series}-*")):
            m = re.fullmatch(rf"tata-{series}-({'|'.join(CHUTES)})(-\d+rpm)?", d.name)  # not -sds, -twist, ...
            chute = m.group(1) if m else None
            if chute is None or not (d / "delivery.h5").exists():
                continue
            case = tomllib.loads((d / "case.toml").read_text())
            key = (chute, float(case["chute"]["rpm"]))
            if key in seen:        # found in an earlier folder: its crossings are not read
                continue
            seen.add(key)
            rows.append(scene_row(d, chute, case))
    return sorted(rows, key=lambda r: (CHUTES.index(r["chute"]), r["rpm"]))


def table(rows) -> str:
    lines = ["| scene | rpm | revolutions per angle | largest gap to a whole revolution | mean ring CoV "
             "(counting floor) | excess CoV | mass-weighted CoV, 36 / 12 sectors | centroid offset [m] | CPU [s] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['scene']} | {r['rpm']:g} | {min(r['revs']):.2f}–{max(r['revs']):.2f} | {r['gap']:.2f} | "
                     f"{r['mean_cov']:.3f} ({r['counting']:.3f}) | {r['excess']:.3f} | {r['mw36']:.3f} / {r['mw12']:.3f} | "
                     f"{r['offset_m']:.3f} | {r['cpu_s']:.0f} |")
    return "\n".join(lines)


def figure(rows, out: Path, series: str = "d2") -> None:
    speeds = sorted({r["rpm"] for r in rows})
    fig, axes = plt.subplots(3, len(speeds), figsize=(3.3 * len(speeds) + 1.0, 9.6), dpi=110, squeeze=False)
    fig.subplots_adjust(left=0.06, right=0.86, bottom=0.04, top=0.9, wspace=0.3, hspace=0.35)
    im = None
    for i, chute in enumerate(CHUTES):
        for j, rpm in enumerate(speeds):
            ax = axes[i, j]
            r = next((x for x in rows if x["chute"] == chute and x["rpm"] == rpm), None)
            if r is None:
                ax.set_axis_off()
                ax.set_title(f"{series.upper()} {chute}, {rpm:g} rpm: not run", fontsize=8)
                continue
            im, _s = make_tata_figure.draw_map(ax, r["dir"])
            ax.plot([0.0], [0.0], "r+", ms=6)
            ax.set_title(f"{series.upper()} {chute}, {rpm:g} rpm ({min(r['revs']):.2f}-{max(r['revs']):.2f} rev per angle)\n"
                         f"mean CoV {r['mean_cov']:.2f}, mass-wtd {r['mw36']:.2f}, offset {r['offset_m']:.3f} m",
                         fontsize=7)
    if im is not None:
        cax = fig.add_axes([0.89, 0.2, 0.012, 0.6])
        fig.colorbar(im, cax=cax, label="delivered mass per area / the scene's mean over the throat")
    what = "pellets (5x parcels)" if series in ("d2", "d4") else "coke (2x parcels)"
    fig.suptitle(f"seed 003 {series.upper()} {what} at {len(speeds)} chute speeds: mass through the sampling plane "
                 "(x, y in m)", fontsize=9)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)


def main(folders, out: Path | None, series: str = "d2") -> str:
    rows = collect(folders, series)
    text = (f"Scenes from {', '.join(f'`{f}`' for f in folders)} (`docs/tata_rpm.py`; each (chute, rpm) from the "
            "first folder that holds it).\n\n" + table(rows))
    if out is not None and rows:
        figure(rows, out, series)
    return text


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description="seed 003 at several chute speeds")
    ap.add_argument("folders", nargs="*", type=Path,
                    help="results folders (default results/tata-rpm and results/tata-fine for d2, results/tata-cg2 else)")
    ap.add_argument("--series", default="d2", choices=("d1", "d5", "d2", "d4"))
    ap.add_argument("--out", type=Path, help="figure (default docs/figures/tata_<series>_rpm.png)")
    a = ap.parse_args()
    base = "tata-fine" if a.series in ("d2", "d4") else "tata-cg2"
    print(main(a.folders or [ROOT / "results" / "tata-rpm", ROOT / "results" / base],
               a.out or ROOT / "docs" / "figures" / f"tata_{a.series}_rpm.png", a.series))
