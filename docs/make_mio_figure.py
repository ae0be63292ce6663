"""Surface z(r), O/C and d_norm per radial division of a mio-1to3 run (docs/cases.md).

    .venv/bin/python docs/make_mio_figure.py [--run results/mio-1to3] [--profile]
                     [--out docs/figures/mio_1to3.png]

Reads `summary.json` of a finished `bfsim run cases/mio-1to3.toml` (the DEM path) and,
with --profile, also runs the same case on the fast path (model.charging = "profile",
a few seconds) for comparison.  Plots the stock line after each dump (and the initial
one), and after the ore dump the O/C and d_norm of the seven divisions of 262 mm; prints
the Markdown table of docs/cases.md.  Seed 002's measured profiles are not in our sources
(shared/seeds/README.md holds its inputs only), so nothing of the paper is drawn: the
figure is the model's prediction for the rig.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def profile_summary(case_path: Path) -> dict:
    from cases import loads_case
    from coupling.model import build_model
    from coupling.simulation import Simulation
    text = case_path.read_text().replace('charging = "dem"', 'charging = "profile"', 1)
    case = loads_case(text, str(case_path))
    sim = Simulation(build_model(case))
    for _ in case.program.dumps:
        sim.step()
    return sim.summary()


def table(dem: dict, prof: dict | None) -> str:
    last = dem["dumps"][-1]
    e = np.array(last["division_edges_m"])
    head = "| division | r (m) | O/C (DEM) | d_norm (DEM) | mean sinter d (mm, DEM) |"
    sep = "|---|---|---|---|---|"
    if prof:
        head += " O/C (profile path) |"
        sep += "---|"
    rows = [head, sep]
    fmt = lambda v, f="{:.2f}": "–" if v is None else f.format(v)
    for k in range(len(e) - 1):
        row = (f"| {k + 1} | {e[k]:.3f}–{e[k + 1]:.3f} | {fmt(last['o_c_divisions'][k])} | "
               f"{fmt(last['d_norm_divisions'][k], '{:.3f}')} | {fmt(last['division_ore_d_mean_mm'][k], '{:.1f}')} |")
        if prof:
            row += f" {fmt(prof['dumps'][-1]['o_c_divisions'][k])} |"
        rows.append(row)
    return "\n".join(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", default=str(ROOT / "results" / "mio-1to3"))
    ap.add_argument("--case", default=str(ROOT / "cases" / "mio-1to3.toml"))
    ap.add_argument("--profile", action="store_true", help="also run the fast path of the same case")
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures" / "mio_1to3.png"))
    a = ap.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from coupling.atomic import atomic_write
    dem = json.loads((Path(a.run) / "summary.json").read_text())
    prof = profile_summary(Path(a.case)) if a.profile else None
    last = dem["dumps"][-1]
    e = np.array(last["division_edges_m"])
    mid = 0.5 * (e[1:] + e[:-1])
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2))
    from cases import load_case
    case = load_case(a.case)
    ib = case.initial_burden
    ax[0].plot(ib.surface_r_m, ib.surface_z_m, "k:", label="initial surface")
    for d in dem["dumps"]:
        ax[0].plot(d["surface"]["radii_m"], d["surface"]["z_m"], "-o", ms=3,
                   label=f"DEM after dump {d['dump']} ({d['material']})")
    if prof:
        for d in prof["dumps"]:
            ax[0].plot(d["surface"]["radii_m"], d["surface"]["z_m"], "--", lw=1,
                       label=f"profile path after dump {d['dump']}")
    ax[0].set_xlabel("r (m)")
    ax[0].set_ylabel("z (m)")
    ax[0].set_title("burden surface z(r)")
    ax[0].legend(fontsize=7)
    w = e[1] - e[0]
    oc = np.array([np.nan if v is None else v for v in last["o_c_divisions"]])
    ax[1].bar(mid, oc, width=0.8 * w, color="tab:red", label="DEM (parcels)")
    if prof:
        poc = np.array([np.nan if v is None else v for v in prof["dumps"][-1]["o_c_divisions"]])
        ax[1].plot(mid, poc, "ks--", label="profile path (layers)")
    ax[1].set_xlabel("r (m), divisions of 262 mm")
    ax[1].set_yscale("log")
    ax[1].set_ylabel("O/C (ore/coke mass, log scale)")
    ax[1].set_title("O/C per division after the ore dump")
    ax[1].legend(fontsize=8)
    dn = np.array([np.nan if v is None else v for v in last["d_norm_divisions"]])
    ax[2].bar(mid, dn, width=0.8 * w, color="tab:gray")
    ax[2].axhline(1.0, color="k", lw=0.8)
    ax[2].set_ylim(min(0.8, np.nanmin(dn) - 0.05), max(1.2, np.nanmax(dn) + 0.05))
    ax[2].set_xlabel("r (m), divisions of 262 mm")
    ax[2].set_ylabel("d_norm (mean sinter d / mean over divisions)")
    ax[2].set_title("sinter size per division")
    fig.suptitle(f"{dem['case']}: seed {dem['seed']}, {dem['charging_model']} path")
    fig.tight_layout()
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(out, lambda p: fig.savefig(p, dpi=110, format="png"))
    print(f"wrote {out}")
    print(table(dem, prof))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
