"""Seed 003's symmetry figure with rings narrow enough to resolve the charging program's angles.

    .venv/bin/python docs/tata_rings.py FOLDER [FOLDER ...] [--figure PNG] [--seeds FOLDER ...]

The shipped scenes bin the crossings on 10 rings of 0.41 m (`delivery.rings`).  Seed 003's
charging tables put adjacent chute angles 3.6–3.7 deg apart, whose streams land 0.25–0.35 m
apart on the plane (docs/cases.md, "Check against the profile model's trajectory"), so a
0.41 m ring holds parts of two angles' rings, and the partial ring of one angle is summed with
its neighbour's.  This script bins the recorded crossings (`<scene>/delivery.h5`) on 10, 20
and 40 rings to 4.1 m (0.41, 0.205, 0.1025 m) and 36 and 12 sectors, and gives per scene

* the mass-weighted ring CoV, Σ_k CoV_k·M_k / Σ_k M_k, and
* the mass-weighted excess CoV, the same with CoV_k replaced by sqrt(max(CoV_k² −
  CoV_counting,k², 0)): the part of a ring's variation that its number of parcels does not
  explain (CoV_counting = sqrt((S − 1)·Σm²)/Σm, charging.dem.delivery.counting_cov).

A scene is taken from the first FOLDER that holds it (the finest run of each); every scene
found under a `--seeds` folder is another seed of it, and a cell then shows the range over the
seeds.  Seed 003's finding (1), rock box lowest and straight highest, is called "yes" only if it
holds for every combination of seeds (the ranges do not overlap); "straight highest" if only
that part does.  The mean ring CoV is left out: with narrow rings it is the counting noise of
the lightly loaded rings (docs/cases.md).
"""

from __future__ import annotations

import sys
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from charging.dem.delivery import counting_cov  # noqa: E402
from charging.dem.sampling import delivery_map, ring_cov  # noqa: E402

RINGS = (10, 20, 40)
SECTORS = (36, 12)
OUTER_M = 4.1
CHUTES = ("straight", "hybrid", "rockbox")
SERIES = ("d1", "d5", "d2", "d4")


def measures(x, y, m, rings: int, sectors: int) -> tuple[float, float]:
    """(mass-weighted CoV, mass-weighted excess CoV) of the crossings on ``rings`` × ``sectors``."""
    edges = np.linspace(0.0, OUTER_M, rings + 1)
    cov = ring_cov(delivery_map(x, y, m, edges, sectors))
    _n, s1, s2 = counting_cov(x, y, m, edges)
    ok = np.isfinite(cov) & (s1 > 0.0)
    floor = np.sqrt((sectors - 1) * s2[ok]) / s1[ok]
    excess = np.sqrt(np.maximum(cov[ok] ** 2 - floor**2, 0.0))
    w = s1[ok] / s1[ok].sum()
    return float(np.sum(cov[ok] * w)), float(np.sum(excess * w))


def records(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x_m, y_m, mass_kg) of a scene's plane crossings (`delivery.h5`)."""
    with h5py.File(path, "r") as f:
        r = f["records"]
        return r["x_m"][()], r["y_m"][()], r["mass_kg"][()]


def scene_measures(path: Path) -> dict:
    x, y, m = records(path)
    return {(nr, ns): measures(x, y, m, nr, ns) for nr in RINGS for ns in SECTORS}


def collect(folders, seed_folders=()) -> tuple[dict, list]:
    """{scene: [measures of each seed]} (the first folder's run first) and the folders used."""
    res, used = {}, []
    for folder in folders:
        for p in sorted(Path(folder).glob("*/delivery.h5")):
            name = p.parent.name.replace("tata-", "")
            if name not in res:
                res[name] = [scene_measures(p)]
                if folder not in used:
                    used.append(folder)
    for folder in seed_folders:
        for p in sorted(Path(folder).glob("*/delivery.h5")):
            name = p.parent.name.replace("tata-", "")
            if name in res:
                res[name].append(scene_measures(p))
                if folder not in used:
                    used.append(folder)
    return res, used


def verdict(lo_to_hi: list[list[float]]) -> str:
    """lo_to_hi: the seeds' values of straight, hybrid, rock box."""
    st, hy, rb = lo_to_hi
    if max(rb) < min(hy) and max(hy) < min(st):
        return "yes"
    if min(st) > max(max(hy), max(rb)):
        return "straight highest" + (", rock box lowest by every seed's mean" if np.mean(rb) < np.mean(hy) else "")
    return "no"


def _cell(vals: list[float]) -> str:
    return f"{vals[0]:.3f}" if len(vals) == 1 else f"{min(vals):.3f}–{max(vals):.3f}"


def main(folders, seed_folders=()) -> str:
    res, used = collect(folders, seed_folders)
    lines = [f"Crossings from {', '.join(f'`{f}`' for f in used)} (`docs/tata_rings.py`).  Each cell: mass-weighted "
             "CoV / mass-weighted excess CoV (a range: over the seeds, their number in brackets).", "",
             "| series | rings (width) | sectors | straight | hybrid | rock box | (1) by mass-weighted CoV | (1) by excess CoV |",
             "|---|---|---|---|---|---|---|---|"]
    for s in SERIES:
        if not all(f"{s}-{c}" in res for c in CHUTES):
            continue
        runs = [res[f"{s}-{c}"] for c in CHUTES]
        for nr in RINGS:
            for ns in SECTORS:
                mw = [[r[(nr, ns)][0] for r in runs[i]] for i in range(3)]
                ex = [[r[(nr, ns)][1] for r in runs[i]] for i in range(3)]
                cells = [f"{_cell(a)} / {_cell(b)}" + (f" ({len(a)})" if len(a) > 1 else "") for a, b in zip(mw, ex)]
                lines.append(f"| {s.upper()} | {nr} ({OUTER_M / nr:.3g} m) | {ns} | " + " | ".join(cells)
                             + f" | {verdict(mw)} | {verdict(ex)} |")
    ledges = sorted(k for k in res if k.startswith("ledge"))
    hybrids = [f"{s}-hybrid" for s in SERIES if f"{s}-hybrid" in res]
    if ledges and hybrids:
        lines += ["", "Finding (2): the ledge scenes against the D sequences on the hybrid chute (every seed of each).", "",
                  "| rings (width) | sectors | ledge " + " / ".join(k.split("-")[1] for k in ledges)
                  + " | D hybrids " + " / ".join(k.split("-")[0].upper() for k in hybrids)
                  + " | every ledge below every D hybrid: mass-weighted CoV; excess CoV |", "|---|---|---|---|---|"]
        for nr in RINGS:
            for ns in SECTORS:
                lv = [[r[(nr, ns)] for r in res[k]] for k in ledges]
                hv = [[r[(nr, ns)] for r in res[k]] for k in hybrids]
                below = [max(v[i] for runs in lv for v in runs) < min(v[i] for runs in hv for v in runs) for i in (0, 1)]
                pair = lambda runs: f"{_cell([v[0] for v in runs])} / {_cell([v[1] for v in runs])}"  # noqa: E731
                lines.append(f"| {nr} ({OUTER_M / nr:.3g} m) | {ns} | " + ", ".join(pair(x) for x in lv) + " | "
                             + ", ".join(pair(x) for x in hv)
                             + f" | {'yes' if below[0] else 'no'}; {'yes' if below[1] else 'no'} |")
    return "\n".join(lines)


def ring_normalised(x, y, m, rings: int, sectors: int) -> np.ndarray:
    """M[k, s] / mean_s M[k, s]: each ring's sector masses over the ring's mean (nan: an empty ring)."""
    dm = delivery_map(x, y, m, np.linspace(0.0, OUTER_M, rings + 1), sectors)
    mean = dm.mean(axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(mean > 0.0, dm / np.where(mean > 0.0, mean, 1.0), np.nan)


def figure(folders, out: Path, series: str = "d2", sectors: int = 12) -> Path:
    """Each chute of ``series`` (from the first folder holding it) on 10 and 20 rings: every
    ring's sector masses over the ring's mean, so a uniform ring is 1 all round and a partial
    ring shows as a dark arc.  Rings with under 5 % of the heaviest ring's mass (a few parcels:
counting noise) are left blank."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(12, 8), subplot_kw={"projection": "polar"})
    theta = np.linspace(-np.pi, np.pi, sectors + 1)
    for j, chute in enumerate(CHUTES):
        path = next((Path(f) / f"tata-{series}-{chute}" / "delivery.h5" for f in folders
                     if (Path(f) / f"tata-{series}-{chute}" / "delivery.h5").exists()), None)
        for i, rings in enumerate((10, 20)):
            ax = axes[i, j]
            ax.set_xticks([])
            ax.set_yticklabels([])
            if path is None:
                ax.set_title(f"{series.upper()} {chute}: not run", fontsize=8)
                continue
            with h5py.File(path, "r") as f:
                r = f["records"]
                x, y, m = r["x_m"][()], r["y_m"][()], r["mass_kg"][()]
            norm = ring_normalised(x, y, m, rings, sectors)
            ring_m = delivery_map(x, y, m, np.linspace(0.0, OUTER_M, rings + 1), sectors).sum(axis=1)
            norm[ring_m < 0.05 * ring_m.max()] = np.nan
            im = ax.pcolormesh(theta, np.linspace(0.0, OUTER_M, rings + 1), norm, cmap="RdBu_r", vmin=0.0, vmax=2.0,
                               shading="flat")
            cov, excess = measures(x, y, m, rings, sectors)
            ax.set_title(f"{series.upper()} {chute}, {rings} rings of {OUTER_M / rings:.3g} m\n"
                         f"mass-weighted CoV {cov:.3f}, excess {excess:.3f}", fontsize=8)
    fig.colorbar(im, ax=axes, shrink=0.6, label="sector mass / the ring's mean")
    fig.suptitle(f"seed 003 {series.upper()} at 8 rpm: each ring's delivery around the throat ({sectors} sectors)",
                 fontsize=10)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


if __name__ == "__main__":
    args = sys.argv[1:]
    fig_out = None
    if "--figure" in args:
        k = args.index("--figure")
        fig_out, args = Path(args[k + 1]), args[:k] + args[k + 2:]
    seeds = args[args.index("--seeds") + 1:] if "--seeds" in args else []
    main_folders = [Path(a) for a in (args[:args.index("--seeds")] if "--seeds" in args else args)]
    main_folders = main_folders or [ROOT / "results" / "tata"]
    print(main(main_folders, [Path(a) for a in seeds]))
    if fig_out is not None:
        print(f"figure: {figure(main_folders, fig_out)}")
