"""What leaving out the heap segregation costs the gas solve: `heap_segregation` on and off
(docs/physics.md, "Radial size segregation on the fast path").

    .venv/bin/python docs/heap_segregation_effect.py [--case cases/demo.toml] [--cycles 20]
                     [--s 0.4] [--s-coke 0.8] [--out docs/figures/heap_segregation_gas.png]

The case runs --cycles cycles with its gas solve: without segregation, with the ore at s
(the index fitted to the sinter of seed 002's furnace's DEM, docs/heap_segregation_fit.py), and
with the coke at --s-coke too (0.8: the index fitted to that DEM's coke).  Prints the last cycle's pressure drop, centre and wall flow indices and
the gas velocity at the probe per station, and the cells' Sauter diameter range; draws the
probe's gas velocity against radius and the cells' Sauter diameter of the ore run.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def run(case, cycles: int, s_ore: float, s_coke: float):
    from coupling.model import build_model
    from coupling.simulation import Simulation
    mats = {k: dataclasses.replace(m, heap_segregation=s_ore if m.kind == "ore" else s_coke)
            for k, m in case.materials.items()}
    c = dataclasses.replace(case, case=dataclasses.replace(case.case, cycles=cycles), materials=mats)
    sim = Simulation(build_model(c))
    summary = sim.run()
    return summary, sim


def main(argv=None) -> int:
    from cases import load_case
    from coupling.grid import map_burden
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--case", default=str(ROOT / "cases" / "demo.toml"))
    p.add_argument("--cycles", type=int, default=20)
    p.add_argument("--s", type=float, default=0.4)
    p.add_argument("--s-coke", type=float, default=0.8)
    p.add_argument("--out", default=str(ROOT / "docs" / "figures" / "heap_segregation_gas.png"))
    a = p.parse_args(argv)
    case = load_case(a.case)
    variants = {"none": (0.0, 0.0), f"ore s = {a.s:g}": (a.s, 0.0),
                f"ore s = {a.s:g}, coke s = {a.s_coke:g}": (a.s, a.s_coke)}
    res = {name: run(case, a.cycles, *ss) for name, ss in variants.items()}
    ref = res["none"][0]["cycles"][-1]
    radii = res["none"][0]["radii_m"]
    print(f"after {a.cycles} cycles of {Path(a.case).name}, last cycle:")
    print("| segregation | pressure drop (Pa) | vs none | centre flow index | wall flow index | cells' d32 (mm) |")
    print("|---|---|---|---|---|---|")
    cells = {}
    for name, (summary, sim) in res.items():
        c = summary["cycles"][-1]
        stack = {}
        m = map_burden(sim.state.burden, sim.model.grid, stack)
        m["pure"] = stack["fractions"].max(axis=0) > 0.98      # cells of one material (not an interface)
        cells[name] = m
        d = m["sauter_diameter_m"][m["burden_fraction"] > 0.5] * 1e3
        print(f"| {name} | {c['pressure_drop_pa']:.1f} | {100 * (c['pressure_drop_pa'] / ref['pressure_drop_pa'] - 1):+.2f} % "
              f"| {c['centre_flow_index']:.4f} | {c['wall_flow_index']:.4f} | {d.min():.1f}–{d.max():.1f} |")
    print("\ngas velocity at the probe (m/s) per station r (m):")
    print("r:", " ".join(f"{r:.2f}" for r in radii[::2]))
    for name, (summary, _) in res.items():
        print(f"{name}:", " ".join(f"{v:.3f}" for v in summary["cycles"][-1]["gas_velocity_m_s"][::2]))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    for name, (summary, _) in res.items():
        ax.plot(radii, summary["cycles"][-1]["gas_velocity_m_s"], label=name)
    ax.set_xlabel("r (m)")
    ax.set_ylabel("gas velocity at the probe (m/s)")
    ax.set_title(f"{case.case.name}: the last of {a.cycles} cycles")
    ax.legend(fontsize=8)
    name = f"ore s = {a.s:g}"
    g = res[name][1].model.grid
    m = cells[name]
    own = np.array([mat.sauter_diameter_m for mat in res[name][1].model.materials])
    mi = np.maximum(m["material"], 0)
    d = np.where((m["burden_fraction"] > 0.5) & m["pure"], m["sauter_diameter_m"] / own[mi], np.nan)
    pc = bx.pcolormesh(g.r_edges_m, g.z_edges_m, d.T, cmap="RdBu_r", vmin=0.7, vmax=1.3, shading="flat")
    fig.colorbar(pc, ax=bx, label="cell d32 / its material's d32")
    bx.set_xlabel("r (m)")
    bx.set_ylabel("z (m)")
    bx.set_title(f"cells' Sauter diameter against their material's, {name}", fontsize=9)
    fig.tight_layout()
    from coupling.plots import save_png
    print("wrote", save_png(fig, a.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
