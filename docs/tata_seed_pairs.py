"""Every symmetry and spread measure of single delivery scenes, for comparing seeds run one by one.

    .venv/bin/python docs/tata_seed_pairs.py SCENE_DIR [SCENE_DIR ...]
    .venv/bin/python docs/tata_seed_pairs.py --rings SCENE_DIR [SCENE_DIR ...]
    .venv/bin/python docs/tata_seed_pairs.py --by-scene SCENE_DIR [SCENE_DIR ...]

The series tables of `docs/tata_resolution.py`, `docs/tata_rings.py` and `docs/tata_spread.py`
need all three chutes of a series in one results folder.  The 1× runs of D1
(`cases/tata/cg1/`, and their second seeds, copies of those files with only `seed` and
`output.dir` changed) are single scenes in their own folders, so this prints, per SCENE_DIR
(holding `delivery.h5`, `case.toml` and `summary.json`), one markdown row with the same
functions:

* mean ring CoV / mass-weighted CoV on 10 rings to 4.1 m, at 36, 12 and 6 sectors
  (`tata_resolution.figures`);
* mass-weighted CoV and the mass-weighted excess CoV over the counting floor on 20 rings × 36
  sectors and 10 × 36 (`tata_rings.scene_measures`);
* the radial spread, the mass-weighted standard deviation of r over the holds
  (`tata_spread.spread`);
* the centroid offset from the axis and the seed, as the run recorded them in `summary.json`.

With ``--rings`` it prints instead the ring-by-ring table behind the mass-weighted and the
mean ring CoV: on 10 rings to 4.1 m × 36 sectors, each ring's CoV and its share of the
scene's mass in the rings, a column per scene (the mass-weighted CoV is Σ CoV_k·share_k, the
mean ring CoV the plain mean of the CoV_k over the rings that hold mass).

With ``--by-scene`` it pools the seeds of each scene name (`summary.json`'s `name`): per
measure the mean and range over the seeds, and with two names their difference and its
standard error (`by_scene`).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from tata_resolution import figures  # noqa: E402
from tata_rings import OUTER_M, delivery_map, records, ring_cov, scene_measures  # noqa: E402
from tata_spread import spread  # noqa: E402


#: the columns of a row after name and seed, in order: (label, format)
COLUMNS = [("mass-weighted CoV, 10 × 36", ".4f"), ("mean ring CoV, 10 × 36", ".4f"),
           ("mass-weighted CoV, 10 × 12", ".4f"), ("mean ring CoV, 10 × 12", ".4f"),
           ("mass-weighted CoV, 10 × 6", ".4f"), ("mean ring CoV, 10 × 6", ".4f"),
           ("mass-weighted CoV, 20 × 36", ".4f"), ("excess CoV, 10 × 36", ".4f"),
           ("radial spread [m]", ".3f"), ("centroid offset [m]", ".4f")]


def measures(scene_dir: Path) -> tuple[dict, list[float]]:
    """(the scene's summary.json, its figures in the order of COLUMNS)."""
    res = figures(scene_dir / "delivery.h5")
    rings = scene_measures(scene_dir / "delivery.h5")
    summary = json.loads((scene_dir / "summary.json").read_text())
    values = [v for ns in (36, 12, 6) for v in (res[ns][1], res[ns][0])]
    values += [rings[(20, 36)][0], rings[(10, 36)][1], spread(scene_dir)["mean_sd_m"],
               summary["delivery"]["centroid_offset_m"]]
    return summary, values


def row(scene_dir: Path) -> str:
    summary, v = measures(scene_dir)
    cells = [f"{v[2 * k]:.4f} ({v[2 * k + 1]:.4f})" for k in range(3)]
    cells += [f"{x:{fmt}}" for x, (_label, fmt) in zip(v[6:], COLUMNS[6:])]
    return f"| {summary['name']} | {summary['seed']} | " + " | ".join(cells) + " |"


def main(dirs: list[Path]) -> str:
    lines = ["| scene | seed | mass-weighted CoV (mean ring CoV), 10 rings × 36 | × 12 | × 6 "
             "| mass-weighted CoV, 20 × 36 | excess CoV, 10 × 36 | radial spread [m] | centroid offset [m] |",
             "|---|---|---|---|---|---|---|---|---|"]
    return "\n".join(lines + [row(d) for d in dirs])


def by_scene(dirs: list[Path]) -> str:
    """The seeds of each scene name pooled, per measure: mean and range (n seeds); with exactly two
    names, the first minus the second and its standard error sqrt(s1²/n1 + s2²/n2) (sample
    variances, Welch; the seeds of one chute are independent of the other's, not paired)."""
    groups: dict[str, list[list[float]]] = {}
    for d in dirs:
        summary, values = measures(d)
        groups.setdefault(summary["name"], []).append(values)
    names = list(groups)
    head = [f"{n} (n = {len(groups[n])}): mean (range)" for n in names]
    two = len(names) == 2
    if two:
        head.append(f"{names[0]} − {names[1]} ± standard error")
    lines = ["| measure | " + " | ".join(head) + " |", "|---|" + "---|" * len(head)]
    for k, (label, fmt) in enumerate(COLUMNS):
        cols = [np.array([v[k] for v in groups[n]]) for n in names]
        cells = [f"{c.mean():{fmt}} ({c.min():{fmt}}–{c.max():{fmt}})" for c in cols]
        if two:
            a, b = cols
            diff = f"{a.mean() - b.mean():+{fmt}}"
            if a.size > 1 and b.size > 1:
                diff += f" ± {np.sqrt(a.var(ddof=1) / a.size + b.var(ddof=1) / b.size):{fmt}}"
            cells.append(diff)
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def ring_profile(scene_dir: Path, rings: int = 10, sectors: int = 36) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ring edges [m], CoV per ring (NaN where empty), share of the rings' mass per ring)."""
    x, y, m = records(scene_dir / "delivery.h5")
    edges = np.linspace(0.0, OUTER_M, rings + 1)
    grid = delivery_map(x, y, m, edges, sectors)
    ring_mass = grid.sum(axis=1)
    return edges, ring_cov(grid), ring_mass / ring_mass.sum()


def rings_table(dirs: list[Path]) -> str:
    profiles = [ring_profile(d) for d in dirs]
    summaries = [json.loads((d / "summary.json").read_text()) for d in dirs]
    names = [f"{s['name']} {s['seed']}" for s in summaries]
    lines = ["| ring [m] | " + " | ".join(f"{n}: CoV (mass share)" for n in names) + " |",
             "|---|" + "---|" * len(dirs)]
    edges = profiles[0][0]
    for k in range(edges.size - 1):
        cells = [f"{cov[k]:.3f} ({100.0 * share[k]:.1f} %)" if np.isfinite(cov[k]) else "— (0 %)"
                 for _e, cov, share in profiles]
        lines.append(f"| {edges[k]:.2f}–{edges[k + 1]:.2f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    args = sys.argv[1:]
    mode = next((a for a in args if a in ("--rings", "--by-scene")), None)
    args = [a for a in args if a != mode]
    if not args:
        sys.exit(__doc__)
    print({"--rings": rings_table, "--by-scene": by_scene, None: main}[mode]([Path(a) for a in args]))
