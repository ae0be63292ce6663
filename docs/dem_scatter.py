"""A DEM run's scatter as `bfsim scatter` measures it, against separate seeds of the case
(docs/physics.md, "A DEM run's scatter: bfsim scatter").

    .venv/bin/python docs/dem_scatter.py "TITLE|K|SCATTER.json[,SCATTER.json...]|SEED_RUN[,SEED_RUN...]" [...]
        [--figure docs/figures/dem_scatter.png] [--json docs/figures/dem_scatter.json]

Each panel: the stock-line difference z(r) − z_run(r) after cycle K's last dump of each sample
in the scatter files (coupling/scatter.py; all of one run), and of each other seed's run of the
same case against that run (the same figures, coupling.scatter.compare, from their
summary.json).  The seeds are the independent draws: their runs share the case's initial
state and nothing else.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _cycle_records(summary: dict, k: int) -> tuple[dict, list[dict]]:
    n = len(summary["dumps"]) // len(summary["cycles"])
    return summary["cycles"][k - 1], summary["dumps"][(k - 1) * n:k * n]


def panel(spec: str) -> dict:
    """The figures of one panel (module docstring)."""
    from coupling.scatter import FIGURES, compare
    title, k, files, seeds = spec.split("|")
    k = int(k)
    sets = []
    base_run = None
    for f in files.split(","):
        res = json.loads(Path(f).read_text())
        if res["cycle"] != k:
            raise SystemExit(f"{f}: measures cycle {res['cycle']}, not {k}")
        if base_run is not None and res["run"] != base_run:
            raise SystemExit(f"{f}: is of the run in {res['run']}, not {base_run}")
        base_run = res["run"]
        label = f"{res['vary']}, lead {res['lead']}"
        sets.append({"label": label, "file": f, "radii_m": res["radii_m"],
                     "samples": [{key: s[key] for key in (*FIGURES, "stock_line_diff_m", "stream", "nudge_m")}
                                 for s in res["samples"]]})
    base = json.loads((Path(base_run) / "summary.json").read_text())
    b_cycle, b_dumps = _cycle_records(base, k)
    others = []
    for run in seeds.split(","):
        s = json.loads((Path(run) / "summary.json").read_text())
        if s["case"] != base["case"] or s["seed"] == base["seed"]:
            raise SystemExit(f"{run}: not another seed of {base['case']} (case {s['case']}, seed {s['seed']})")
        cyc, dumps = _cycle_records(s, k)
        c = compare(b_cycle, b_dumps, cyc, dumps)
        others.append({"run": run, "seed": s["seed"], **{key: c[key] for key in (*FIGURES, "stock_line_diff_m")}})
    return {"title": title, "cycle": k, "run": base_run, "seed": base["seed"], "radii_m": base["radii_m"],
            "sets": sets, "seeds": others}


def figure(panels: list[dict], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(panels), figsize=(6.0 * len(panels), 4.2), squeeze=False)
    colours = ["tab:blue", "tab:orange", "tab:green", "tab:purple"]
    for ax, p in zip(axes[0], panels):
        r = np.asarray(p["radii_m"])
        for c, st in zip(colours, p["sets"]):
            first = True
            for s in st["samples"]:
                ax.plot(r, s["stock_line_diff_m"], color=c, lw=1.0, alpha=0.8,
                        label=f"{st['label']} ({len(st['samples'])} samples)" if first else None)
                first = False
        for j, o in enumerate(p["seeds"]):
            ax.plot(r, o["stock_line_diff_m"], color="k", ls="--", lw=1.3,
                    label=f"other seeds ({len(p['seeds'])})" if j == 0 else None)
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_title(f"{p['title']}: cycle {p['cycle']}, against seed {p['seed']}'s run", fontsize=10)
        ax.set_xlabel("r [m]")
        ax.set_ylabel("stock line, sample − run [m]")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("panels", nargs="+", help='"TITLE|K|SCATTER.json[,...]|SEED_RUN[,...]"')
    p.add_argument("--figure", type=Path, default=ROOT / "docs" / "figures" / "dem_scatter.png")
    p.add_argument("--json", type=Path, default=ROOT / "docs" / "figures" / "dem_scatter.json")
    a = p.parse_args(argv)
    panels = [panel(s) for s in a.panels]
    a.json.write_text(json.dumps(panels, indent=1) + "\n")
    figure(panels, a.figure)
    for pn in panels:
        print(pn["title"])
        for st in pn["sets"]:
            print(f"  {st['label']:<16} stock line {[round(s['stock_line_m'], 3) for s in st['samples']]}"
                  f"  dp {[round(s['pressure_drop_rel'] or 0, 4) for s in st['samples']]}")
        print(f"  {'other seeds':<16} stock line {[round(o['stock_line_m'], 3) for o in pn['seeds']]}"
              f"  dp {[round(o['pressure_drop_rel'] or 0, 4) for o in pn['seeds']]}")
    print(f"-> {a.figure}, {a.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
