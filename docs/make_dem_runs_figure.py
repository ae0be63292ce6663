"""Stock lines of several DEM runs of one scene beside the profile model, one panel per dump
(docs/validation.md, "Is the centre the sector's pole?").

    .venv/bin/python docs/make_dem_runs_figure.py --case cases/demo-dem.toml \\
        --runs results/demo-dem results/demo-dem-360 [--out docs/figures/dem_runs_<name>.png]

The runs are `bfsim run` folders (finished or stopped) of variants of the case; the profile
model is run for the dumps the shortest of them holds.  Prints, per dump, the largest height
difference of every run from the profile model and of every run from the last one given, with
where it is, and what each run's record says of its filled axis region (`filled_below_m`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def largest(diff: np.ndarray, r: np.ndarray) -> str:
    i = int(np.argmax(np.abs(diff)))
    return f"{abs(diff[i]):.3f} m at r = {r[i]:.2f} m ({'higher' if diff[i] > 0 else 'lower'}), RMS {np.sqrt(np.mean(diff**2)):.3f} m"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", required=True)
    ap.add_argument("--runs", nargs="+", required=True, help="bfsim run folders; the last is the one compared against")
    ap.add_argument("--out")
    ap.add_argument("--work", help="folder of the profile model's run (default results/<case name>-runs)")
    a = ap.parse_args(argv)
    from cases import loads_case
    sys.path.insert(0, str(ROOT / "docs"))
    from make_dem_profile_figure import profile_for_dumps
    runs = [json.loads((Path(p) / "summary.json").read_text()) for p in a.runs]
    labels = [Path(p).name for p in a.runs]
    n = min(len(s["dumps"]) for s in runs)
    text = Path(a.case).read_text()
    case = loads_case(text)
    prof = profile_for_dumps(text, n, Path(a.work) if a.work else ROOT / "results" / f"{case.case.name}-runs")
    r = np.asarray(runs[0]["radii_m"])
    if any(not np.allclose(s["radii_m"], r) for s in runs + [prof]):
        raise SystemExit("the runs report the stock line at different radii")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cols = min(n, 3)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 2.9 * rows), sharex=True, squeeze=False)
    for k in range(n):
        ax = axes[k // cols][k % cols]
        zp = np.asarray(prof["dumps"][k]["surface"]["z_m"])
        ax.plot(r, zp, "k--", lw=1.2, label="profile model")
        last = np.asarray(runs[-1]["dumps"][k]["surface"]["z_m"])
        print(f"dump {k + 1} ({prof['dumps'][k]['material']}):")
        for j, (s, lab) in enumerate(zip(runs, labels)):
            d = s["dumps"][k]
            z = np.asarray(d["surface"]["z_m"])
            filled = d["surface"].get("filled_below_m")
            ax.plot(r, z, color=f"C{j}", lw=1.0 + 0.6 * j, marker="o", ms=2.5, label=lab)
            if filled:
                ax.axvspan(0.0, filled, color=f"C{j}", alpha=0.12, lw=0)
            line = f"  {lab}: from the profile model {largest(z - zp, r)}"
            if j < len(runs) - 1:
                line += f"; from {labels[-1]} {largest(z - last, r)}"
            print(line + (f"; filled below r = {filled:.2f} m" if filled is not None else ""))
        ax.set_title(f"dump {k + 1}: {prof['dumps'][k]['material']}", fontsize=9)
        if k % cols == 0:
            ax.set_ylabel("stock line z [m]")
        if k // cols == rows - 1:
            ax.set_xlabel("radius r [m]")
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].axis("off")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"{case.case.name}: stock lines after each dump (shaded: a run's filled axis region)", fontsize=9)
    fig.tight_layout()
    out = Path(a.out) if a.out else ROOT / "docs" / "figures" / f"dem_runs_{case.case.name}.png"
    fig.savefig(out, dpi=120)
    print(f"figure: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
