"""The profile path's heap segregation (material key `heap_segregation`) against the DEM.

    .venv/bin/python docs/heap_segregation_fit.py \
        mio=cases/mio-1to3.toml:results/mio-1to3:sinter \
        yu=cases/yu-1to10.toml:results/yu-1to10:pellets \
        [--s 0,0.1,...,1] [--out docs/figures/heap_segregation_fit.png]

Each scene is a case file, the output folder of its finished DEM run (`bfsim run CASE`), and
the material to segregate (an ore: its d_norm per division; a coke: the coke's,
`coke_d_norm_divisions`; a scene may be given once per material).  For every s the same case runs on the fast path
(model.charging = "profile", heap_segregation = s on that material; seconds each), and its
d_norm per radial division after the last dump is compared with the DEM's: the RMS of the
difference weighted by the DEM's ore mass in each division.  Prints the table of
docs/physics.md ("Radial size segregation on the fast path"): the error at s = 0 (no
segregation), the best s per scene, and each scene's error at the other scenes' best s (the
test of one coefficient for several scenes); draws d_norm against radius for each scene (the
DEM, the profile without segregation and at the scene's best s).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def profile_divisions(case_path: Path, material: str, s: float) -> dict:
    """The last dump's record of the case on the profile path with heap_segregation = s."""
    from cases import loads_case
    from coupling.model import build_model
    from coupling.simulation import Simulation
    from coupling.tradeoff import with_keys
    text = case_path.read_text().replace('charging = "dem"', 'charging = "profile"', 1)
    text = with_keys(text, str(case_path), {f"materials.{material}.heap_segregation": s})
    case = loads_case(text, str(case_path))
    sim = Simulation(build_model(case))
    rec = None
    for _ in range(len(case.program.dumps) * case.case.cycles):
        rec = sim.step()
    return rec


def as_ore(dump: dict, kind: str) -> dict:
    """The dump record with the coke's d_norm and mass in the ore's keys, for a coke scene."""
    if kind != "coke":
        return dump
    return dict(dump, d_norm_divisions=dump["coke_d_norm_divisions"], division_ore_kg=dump["division_coke_kg"])


def error(dem: dict, prof: dict) -> float:
    """RMS of d_norm(profile) − d_norm(DEM) over the divisions where both hold the material,
    weighted by the DEM's mass of it there (the trade-off's `d_norm_divisions_rms`)."""
    from coupling.tradeoff import d_norm_rms
    return d_norm_rms(prof, dem)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenes", nargs="+", help="name=CASE.toml:DEM_RUN_FOLDER:MATERIAL")
    ap.add_argument("--s", default=",".join(f"{v:.1f}" for v in np.linspace(0, 1, 11)))
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures" / "heap_segregation_fit.png"))
    args = ap.parse_args(argv)
    grid = [float(v) for v in args.s.split(",")]
    scenes = {}
    for item in args.scenes:
        name, spec = item.split("=", 1)
        case, run, material = spec.rsplit(":", 2)
        from cases import load_case
        kind = load_case(case).materials[material].kind
        dem = as_ore(json.loads((Path(run) / "summary.json").read_text())["dumps"][-1], kind)
        profs = {s: as_ore(profile_divisions(Path(case), material, s), kind) for s in grid}
        errs = {s: error(dem, p) for s, p in profs.items()}
        scenes[name] = dict(dem=dem, profs=profs, errs=errs, best=min(errs, key=errs.get), material=material)
    print("| scene | s | RMS d_norm error (DEM ore mass weighted) |")
    print("|---|---|---|")
    for name, sc in scenes.items():
        for s in grid:
            mark = " (best)" if s == sc["best"] else ""
            print(f"| {name} | {s:.2f}{mark} | {sc['errs'][s]:.4f} |")
    print()
    for name, sc in scenes.items():
        others = {o: scenes[o]["best"] for o in scenes if o != name}
        cross = "; ".join(f"at {o}'s best s = {s:.2f}: {sc['errs'][s]:.4f}" for o, s in others.items())
        print(f"{name}: s = 0 {sc['errs'][0.0]:.4f}, best s = {sc['best']:.2f} {sc['errs'][sc['best']]:.4f}"
              + (f"; {cross}" if cross else ""))
        e = np.array(sc["dem"]["division_edges_m"])
        print("  division centres (m):", " ".join(f"{v:.3f}" for v in 0.5 * (e[1:] + e[:-1])))
        fmt = lambda row: " ".join("–" if v is None else f"{v:.3f}" for v in row)
        print("  d_norm DEM:         ", fmt(sc["dem"]["d_norm_divisions"]))
        for s in sorted({0.0, sc["best"], *others.values()}):
            print(f"  d_norm profile s={s:.2f}:", fmt(sc["profs"][s]["d_norm_divisions"]))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cols = min(len(scenes), 2)
    rows = -(-len(scenes) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.6 * cols, 4.0 * rows), squeeze=False)
    for ax in axes.ravel()[len(scenes):]:
        ax.set_visible(False)
    for ax, (name, sc) in zip(axes.ravel(), scenes.items()):
        e = np.array(sc["dem"]["division_edges_m"])
        rc = 0.5 * (e[1:] + e[:-1])
        val = lambda row: np.array([np.nan if v is None else v for v in row])
        ax.plot(rc, val(sc["dem"]["d_norm_divisions"]), "ko-", label="DEM")
        ax.plot(rc, val(sc["profs"][0.0]["d_norm_divisions"]), "-", color="0.6", label="profile, s = 0")
        b = sc["best"]
        ax.plot(rc, val(sc["profs"][b]["d_norm_divisions"]), "s-", color="C0", label=f"profile, best s = {b:.2f}")
        ax.axhline(1.0, color="0.85", lw=0.8, zorder=0)
        ax.set_xlabel("division centre r (m)")
        ax.set_ylabel(f"d_norm of the {sc['material']}")
        ax.set_title(f"{name}: mean {sc['material']} size per division / mean")
        ax.legend(fontsize=8)
    fig.tight_layout()
    from coupling.plots import save_png
    print("wrote", save_png(fig, args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
