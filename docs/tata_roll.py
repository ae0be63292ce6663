"""The coke series at 2x with other rolling and twisting laws, and at another chute speed, against
the shipped scenes (docs/cases.md, "Does the rolling dashpot matter?", "Does twisting resistance
matter?" and "Do D1 and D5 need rings that do not close?").

    .venv/bin/python docs/tata_roll.py [--variants ct,sds,twist,6rpm] [DIR,DIR,... ...]
        # default: results/tata-roll,results/tata-twist,results/tata-rpm,results/tata-cg2, then the
        # -s100 ... -s400 folders of each (other seeds); every variant ("ct": the shipped law)

Each argument is one seed's folders, comma-separated.  A scene is looked up in them by its
folder name: `cases/tata/roll/` (tata-<series>-<chute>-sds/), `cases/tata/twist/`
(tata-<series>-<chute>-twist/), `cases/tata/rpm/` (tata-<series>-<chute>-6rpm/) and the 2x scenes
they were made from (tata-<series>-<chute>/).  It prints one row per series, variant and chute: the measures of
`docs/tata_geometry.py` (mass-weighted ring CoV at 10 rings × 36 and × 12 sectors and at 20 × 36,
excess CoV, the centroid's offset from the axis, radial spread, mass left on the chute, CPU),
each as the range over the seeds that are there.  Per series and variant it states seed 003's
order on the mass-weighted CoV at 36 sectors: the straight chute the least uniform, where its
lowest seed lies above every ribbed seed; rock box against hybrid by `tata_geometry.verdict`
(non-overlapping seed ranges), with the difference of the means and its standard error beside
it; and the same order on the centroid offset (`centroid_order`).  Without arguments it also prints the
angle of repose of the three coke piles (`cases/tata/roll/pile-coke-*.toml`,
`cases/tata/twist/pile-coke-twist.toml`, the file's seed and the copies with seed + 1 ... + 7 in
results/tata-roll-s1 ... -s7 and results/tata-twist-s1 ... -s7).
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "docs"))

import tata_geometry  # noqa: E402  (docs/: the measures and the verdict)

CHUTES = ("straight", "hybrid", "rockbox")
MODELS = (("", "constant torque μ_r = 0.3 (as shipped)"), ("-sds", "SDS: μ_r = 0.6 at R*, k_r, dashpot 1.5"),
          ("-twist", "constant torque μ_r = 0.3 + twisting μ_tw = 0.3"),
          ("-6rpm", "constant torque, chute at 6 rpm (seed 003: 8)"))
MEASURES = (("cov36", ".3f"), ("cov12", ".3f"), ("cov36_20", ".3f"), ("excess36", ".3f"), ("offset_m", ".3f"),
            ("spread_m", ".3f"), ("left_kg", ".0f"), ("cpu_s", ".0f"))


def collect(groups: list[tuple[Path, ...]], variants: tuple[str, ...] | None = None) -> dict:
    """{(series, suffix): {chute: [scene_row per seed that is there]}}; each group is one seed's
    folders, searched in order for the scene's folder; `variants`: only these suffixes ("" the
    shipped law)."""
    out = {}
    for series in ("d1", "d5"):
        for suffix, _words in MODELS:
            if variants is not None and suffix not in variants:
                continue
            runs = {}
            for chute in CHUTES:
                rows = []
                for group in groups:
                    found = [d / f"tata-{series}-{chute}{suffix}" for d in group]
                    found = [d for d in found if (d / "delivery.h5").exists()]
                    if found:
                        rows.append(tata_geometry.scene_row(found[0]))
                if rows:
                    runs[chute] = rows
            if runs:
                out[(series, suffix)] = runs
    return out


def order(runs: dict) -> str:
    """Seed 003's order on the mass-weighted CoV at 36 sectors, from the seeds that are there."""
    words = []
    cov = {c: [x["cov36"] for x in runs[c]] for c in runs}
    ribbed = cov.get("hybrid", []) + cov.get("rockbox", [])
    if "straight" in cov and ribbed:
        words.append("straight the least uniform" if min(cov["straight"]) > max(ribbed)
                     else "straight not the least uniform")
    if "hybrid" in cov and "rockbox" in cov:
        words.append(tata_geometry.verdict(cov["hybrid"], cov["rockbox"]))
        d, se = mean_difference(cov["hybrid"], cov["rockbox"])
        if se is not None:
            words.append(f"hybrid − rock box {d:+.3f} ± {se:.3f} (s.e.)")
    centroid = centroid_order(runs)
    if centroid:
        words.append(centroid)
    return "; ".join(words)


def centroid_order(runs: dict) -> str:
    """Seed 003's order on the symmetry figure's other half, the centroid's offset from the axis:
    the straight chute's the largest where its smallest seed lies above every ribbed seed; rock box
    against hybrid only where both have two or more seeds, by whether their ranges overlap."""
    off = {c: [x["offset_m"] for x in runs[c]] for c in runs}
    ribbed = off.get("hybrid", []) + off.get("rockbox", [])
    words = []
    if "straight" in off and ribbed:
        words.append("straight the largest" if min(off["straight"]) > max(ribbed) else "straight not the largest")
    h, r = off.get("hybrid", []), off.get("rockbox", [])
    if min(len(h), len(r)) >= 2:
        words.append("rock box the smaller" if max(r) < min(h) else "hybrid the smaller" if max(h) < min(r)
                     else "hybrid and rock box overlap")
    return "centroid offset: " + ", ".join(words) if words else ""


def mean_difference(a: list[float], b: list[float]) -> tuple[float, float | None]:
    """Difference of the means and its standard error sqrt(s_a²/n_a + s_b²/n_b) (sample
    variances); the error is None unless both sides have two or more seeds."""
    d = statistics.mean(a) - statistics.mean(b)
    if min(len(a), len(b)) < 2:
        return d, None
    return d, (statistics.variance(a) / len(a) + statistics.variance(b) / len(b)) ** 0.5


def main(groups: list[tuple[Path, ...]], variants: tuple[str, ...] | None = None) -> str:
    suffixes = [s for s, _w in MODELS if variants is None or s in variants]
    held = [tuple(d for d in g if any((d / f"tata-{se}-{c}{s}" / "delivery.h5").exists()
                                     for se in ("d1", "d5") for c in CHUTES for s in suffixes)) for g in groups]
    used = tata_geometry.folders_used([g for g in held if g])      # the folders that hold a scene shown
    lines = [f"Crossings from {used} (`docs/tata_roll.py`, one group of folders per seed); each cell the range over "
             "the seeds.", "",
             "| 2x coke | contact law, chute speed | chute | seeds | mass-weighted CoV, 10 rings × 36 sectors | 10 × 12 | 20 × 36 "
             "| excess CoV, 10 × 36 | centroid offset [m] | radial spread [m] | left on the chute [kg] | CPU [s] "
             "| seed 003's order (10 × 36; centroid) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    words = dict(MODELS)
    for (series, suffix), runs in collect(groups, variants).items():
        verdict = order(runs)
        for k, chute in enumerate(c for c in CHUTES if c in runs):
            rows = runs[chute]
            cells = [tata_geometry.span([x[m] for x in rows], f) for m, f in MEASURES]
            lines.append(f"| {series.upper()} | {words[suffix]} | {chute} | {len(rows)} | " + " | ".join(cells)
                         + f" | {verdict if k == 0 else ''} |")
    return "\n".join(lines)


def piles(dirs: list[Path], laws: tuple[str, ...] = ("ct", "sds", "twist")) -> str:
    """The coke piles' angle of repose (cases/tata/roll/pile-coke-{ct,sds}.toml,
    cases/tata/twist/pile-coke-twist.toml and their seed copies, DIR/pile-coke-<law>/summary.json):
    per contact law the seeds, each angle, the mean and the sample standard deviation."""
    lines = []
    for law, words in (("ct", "constant torque"), ("sds", "SDS"), ("twist", "constant torque + twisting")):
        if law not in laws:
            continue
        runs = [json.loads((d / f"pile-coke-{law}" / "summary.json").read_text()) for d in dirs
                if (d / f"pile-coke-{law}" / "summary.json").exists()]
        if not runs:
            continue
        a = [s["angle_of_repose_deg"] for s in runs]
        sd = f" ± {statistics.stdev(a):.1f}" if len(a) > 1 else ""
        lines.append(f"| {words} | {len(a)} | " + ", ".join(f"{x:.1f}" for x in a) + f" | {statistics.mean(a):.1f}{sd} |")
    if not lines:
        return ""
    return "\n".join(["| coke pile, 95 mm parcels | seeds | angle of repose [°] | mean ± s.d. [°] |",
                      "|---|---|---|---|"] + lines)


def default_pile_dirs() -> list[Path]:
    res = ROOT / "results"
    return [res / f"{v}{s}" for v in ("tata-roll", "tata-twist") for s in [""] + [f"-s{k}" for k in range(1, 8)]]


def default_groups() -> list[tuple[Path, ...]]:
    res = ROOT / "results"
    return [tuple(res / f"{v}{s}" for v in ("tata-roll", "tata-twist", "tata-rpm", "tata-cg2"))
            for s in ("", "-s100", "-s200", "-s300", "-s400")]


if __name__ == "__main__":
    argv = sys.argv[1:]
    variants = None
    if "--variants" in argv:       # e.g. --variants ct,twist: "ct" is the shipped law ("" suffix)
        k = argv.index("--variants")
        variants = tuple("" if v == "ct" else f"-{v}" for v in argv[k + 1].split(","))
        argv = argv[:k] + argv[k + 2:]
    groups = [tuple(Path(d) for d in a.split(",") if d) for a in argv]
    print(main(groups if groups else default_groups(), variants))
    if not groups and (variants is None or {"-sds", "-twist"} & set(variants)):   # the piles of those laws
        print()
        print(piles(default_pile_dirs(), ("ct", "sds", "twist") if variants is None
                    else ("ct",) + tuple(v[1:] for v in variants if v in ("-sds", "-twist"))))
