"""Stock lines of the profile model and of the DEM charged from the same case (docs/validation.md).

    .venv/bin/python docs/make_dem_profile_figure.py [--case cases/demo-dem-quick.toml]
                     [--dem-run results/demo-dem] [--cycles N] [--out docs/figures/dem_vs_profile_<name>.png]

Runs the case twice (model.charging = "profile" and "dem", `--cycles` cycles, into
results/<name>-vs/), or reads the DEM run from `--dem-run` (a finished or stopped `bfsim
run` folder) and runs only the profile model for the same dumps.  Plots the stock line after
every dump of both and prints, per dump, the largest height difference over the radial
stations and where it is.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def run(text: str, out: Path, name: str) -> dict:
    from cases import loads_case
    from coupling.cli import run_case
    case = loads_case(text, str(out / f"{name}.toml"))
    return run_case(case, out / name, force=True, quiet=True)


def profile_for_dumps(text: str, n_dumps: int, work: Path) -> dict:
    """The profile model's run of a DEM case (its text) for the cycles that hold `n_dumps` dumps,
    into `work`/profile; its summary."""
    import re
    from cases import loads_case
    cycles = max(1, -(-n_dumps // len(loads_case(text).program.dumps)))
    text = re.sub(r"(?m)^cycles\s*=.*$", f"cycles = {cycles}", text, count=1)
    return run(text.replace('charging = "dem"', 'charging = "profile"'), work, "profile")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(ROOT / "cases" / "demo-dem-quick.toml"))
    ap.add_argument("--dem-run", help="folder of a DEM run of the case (read instead of running it)")
    ap.add_argument("--cycles", type=int, default=None)
    ap.add_argument("--out")
    a = ap.parse_args(argv)
    text = Path(a.case).read_text()
    if a.cycles is not None:
        import re
        text = re.sub(r"(?m)^cycles\s*=.*$", f"cycles = {a.cycles}", text, count=1)
    from cases import loads_case
    name = loads_case(text).case.name
    work = ROOT / "results" / f"{name}-vs"
    if a.dem_run:
        dem = json.loads((Path(a.dem_run) / "summary.json").read_text())
        prof = profile_for_dumps(text, len(dem["dumps"]), work)
    else:
        dem = run(text, work, "dem")
        prof = run(text.replace('charging = "dem"', 'charging = "profile"'), work, "profile")
    r = np.asarray(dem["radii_m"])
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    worst = (0.0, None, None)
    lines = []
    for k, (d, p) in enumerate(zip(dem["dumps"], prof["dumps"])):
        zd, zp = np.asarray(d["surface"]["z_m"]), np.asarray(p["surface"]["z_m"])
        diff = zd - zp
        i = int(np.argmax(np.abs(diff)))
        lines.append(f"dump {k + 1} ({d['material']}): largest |z_DEM - z_profile| = {abs(diff[i]):.3f} m at "
                     f"r = {r[i]:.2f} m (DEM {'higher' if diff[i] > 0 else 'lower'}); RMS {np.sqrt(np.mean(diff**2)):.3f} m")
        if abs(diff[i]) > worst[0]:
            worst = (abs(diff[i]), k + 1, r[i])
        c = f"C{k % 10}"
        ax.plot(r, zp, color=c, ls="--", lw=1.2)
        ax.plot(r, zd, color=c, lw=1.6, marker="o", ms=3, label=f"dump {k + 1} {d['material']}")
    ax.plot([], [], "k--", label="profile model")
    ax.plot([], [], "k-", label="DEM")
    ax.set_xlabel("radius r [m]")
    ax.set_ylabel("stock line z [m]")
    ax.set_title(f"{name}: stock lines after each dump, DEM (solid) and profile model (dashed)", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    out = Path(a.out) if a.out else ROOT / "docs" / "figures" / f"dem_vs_profile_{name}.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    print("\n".join(lines))
    print(f"largest difference over all dumps: {worst[0]:.3f} m (dump {worst[1]}, r = {worst[2]:.2f} m)")
    print(f"figure: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
