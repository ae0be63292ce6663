"""Figure of seed 003's delivery scenes (docs/cases.md "seed 003 delivery scenes").

A 3 × 5 panel of the delivered-mass maps through the sampling plane: columns D1, D5 (coke),
D2, D4 (pellets), ledge charging; rows straight, hybrid, rock-box chute (the ledge column:
ledge 1, 2, 3 on the hybrid chute).  Each map is the mass per unit area on 0.2 m cells (from the crossings in delivery.h5)
divided by the scene's mean over the throat (delivered mass / (π·4.1²)), so the colours of
all panels compare.  It reads results/tata/<scene>/delivery.h5 as `bfsim run` wrote them:

    for f in cases/tata/*.toml; do nice .venv/bin/bfsim run $f --force; done
    .venv/bin/python docs/make_tata_figure.py        # -> docs/figures/tata_delivery_maps.png
    .venv/bin/python docs/make_tata_figure.py results/tata-fine results/tata-cg2 --out docs/figures/tata_delivery_maps_fine.png
        # several folders: each scene from the first that holds it (the finest runs)

It also prints the table of docs/cases.md (scene, mean ring CoV, its counting-noise floor,
the CoV in excess of it, mass-weighted CoV, centroid offset, masses, parcels, wall and CPU
time) and the two checks of seed 003's finding.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from charging.dem.delivery import xy_map  # noqa: E402

COLS = ["d1", "d5", "d2", "d4", "ledge"]
ROWS = ["straight", "hybrid", "rockbox"]
CELL_M = 0.2   # map cells [m]


def scene(col: str, row: int) -> str:
    return f"tata-ledge-{row + 1}" if col == "ledge" else f"tata-{col}-{ROWS[row]}"


def excess_cov(d: dict) -> float:
    """Mean over the rings with mass of sqrt(max(CoV² − CoV_counting², 0)): the part of the
    circumferential variation that the finite number of parcels does not explain."""
    v = [math.sqrt(max(c * c - n * n, 0.0)) for c, n in zip(d["ring_cov"], d["ring_cov_counting"])
         if c is not None and n is not None]
    return sum(v) / len(v) if v else float("nan")


def first_holding(folders, name: str) -> Path:
    """The scene's folder in the first of the results folders that holds it (else the first)."""
    for f in folders:
        if (f / name / "summary.json").exists():
            return f / name
    return folders[0] / name


def draw_map(ax, where: Path):
    """One panel: the scene's delivered mass per area on CELL_M cells over its mean over the
    throat, with the throat's circle; returns (the mesh, the scene's summary)."""
    s = json.loads((where / "summary.json").read_text())
    R = s["case"]["delivery"]["throat_radius_m"]
    with h5py.File(where / "delivery.h5", "r") as f:
        rec = {k: f[f"records/{k}"][()] for k in ("x_m", "y_m", "mass_kg")}
    dmap, edges = xy_map(rec, R, CELL_M)
    mean = s["mass"]["delivered_kg"] / (math.pi * R * R)
    im = ax.pcolormesh(edges, edges, dmap / mean, cmap="viridis", vmin=0.0, vmax=4.0, shading="flat")
    t = np.linspace(0.0, 2.0 * math.pi, 361)
    ax.plot(R * np.cos(t), R * np.sin(t), color="0.6", lw=0.6)
    ax.set_aspect("equal")
    ax.set_xlim(-R - 0.1, R + 0.1)
    ax.set_ylim(-R - 0.1, R + 0.1)
    ax.tick_params(labelsize=6)
    return im, s


def table(*folders: Path) -> dict:
    rows, out = [], {}
    rows.append("| scene | mean ring CoV | counting floor | excess CoV | mass-weighted CoV | centroid offset [m] "
                "| delivered / inserted [t] | left on chute [kg] | parcels | peak alive | wall [s] | CPU [s] |")
    rows.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for col in COLS:
        for i in range(3):
            name = scene(col, i)
            f = first_holding(folders, name) / "summary.json"
            if not f.exists():
                rows.append(f"| {name} | not run | | | | | | | | | | |")
                continue
            s = json.loads(f.read_text())
            d, m, p = s["delivery"], s["mass"], s["particles"]
            out[name] = dict(mean_cov=d["mean_cov"], excess=excess_cov(d), mw=d["mass_weighted_cov"])
            rows.append(f"| {name} | {d['mean_cov']:.3f} | {d['mean_cov_counting']:.3f} | {excess_cov(d):.3f} | "
                        f"{d['mass_weighted_cov']:.3f} | {d['centroid_offset_m']:.3f} | "
                        f"{m['delivered_kg'] / 1000:.2f} / {m['inserted_kg'] / 1000:.2f} | {m['left_kg']:.0f} | "
                        f"{p['inserted']} | {p['peak_alive']} | {s['wall_s']:.0f} | {s.get('cpu_s', float('nan')):.0f} |")
    print("\n".join(rows))
    print()
    for key in ("mean_cov", "excess", "mw"):
        for col in COLS[:4]:
            v = {c: out.get(f"tata-{col}-{c}", {}).get(key) for c in ROWS}
            if None in v.values():
                continue
            order = sorted(ROWS, key=lambda c: v[c])
            print(f"{key} {col}: most uniform {order[0]}, least {order[-1]} "
                  f"({', '.join(f'{c} {v[c]:.3f}' for c in ROWS)}); finding (1) holds: "
                  f"{order[0] == 'rockbox' and order[-1] == 'straight'}")
        hyb = [out[f"tata-{c}-hybrid"][key] for c in COLS[:4] if f"tata-{c}-hybrid" in out]
        for k in (1, 2, 3):
            n = f"tata-ledge-{k}"
            if n in out and hyb:
                print(f"{key} {n}: {out[n][key]:.3f} against the D hybrids {', '.join(f'{h:.3f}' for h in hyb)}: "
                      f"below all {all(out[n][key] < h for h in hyb)}, below their mean {out[n][key] < sum(hyb) / len(hyb)}")
    return out


def main(*folders: Path, out: Path = ROOT / "docs" / "figures" / "tata_delivery_maps.png"):
    folders = folders or (ROOT / "results" / "tata",)
    fig, axes = plt.subplots(3, 5, figsize=(15.0, 9.6), dpi=110)
    fig.subplots_adjust(left=0.04, right=0.9, bottom=0.04, top=0.9, wspace=0.3, hspace=0.35)
    im = None
    for j, col in enumerate(COLS):
        for i in range(3):
            ax = axes[i, j]
            name = scene(col, i)
            where = first_holding(folders, name)
            h5 = where / "delivery.h5"
            if not h5.exists():
                ax.set_axis_off()
                ax.set_title(f"{name}: not run", fontsize=8)
                continue
            im, s = draw_map(ax, where)
            d = s["delivery"]
            ax.set_title(f"{name}\nmean CoV {d['mean_cov']:.2f} (counting {d['mean_cov_counting']:.2f}), "
                         f"offset {d['centroid_offset_m']:.2f} m", fontsize=7)
    if im is not None:
        cax = fig.add_axes([0.92, 0.2, 0.012, 0.6])
        fig.colorbar(im, cax=cax, label="delivered mass per area / the scene's mean over the throat")
    fig.suptitle("seed 003 delivery scenes: mass through the sampling plane (x, y in m); rows: straight, hybrid, "
                 "rock-box chute; last column: ledge 1-3 (hybrid)", fontsize=9)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    print(out)
    table(*folders)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description="seed 003 delivery maps and table")
    ap.add_argument("folders", nargs="*", type=Path, help="results folders (default results/tata)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "figures" / "tata_delivery_maps.png")
    a = ap.parse_args()
    main(*a.folders, out=a.out)
