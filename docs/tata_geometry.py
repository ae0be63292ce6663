"""D1's (and D5's) hybrid against rock-box chute with other rib dimensions (docs/cases.md, "Is D1's tie the
assumed chute's?").

    .venv/bin/python docs/tata_geometry.py [GEOM_DIR BASE_DIR ...]
        # default: results/tata-geom results/tata-cg2, then the -s100 and -s200 folders of each (other seeds)
    .venv/bin/python docs/tata_geometry.py --figure docs/figures/tata_d1_geometry.png   # and the figure

Reads the crossings of `cases/tata/geom/` (GEOM_DIR/tata-<series>-<chute>-<variant>/) and of the
2x scenes they were made from (BASE_DIR/tata-<series>-<chute>/), one (GEOM_DIR, BASE_DIR) pair per seed,
and prints one row per chute geometry: the mass-weighted ring CoV (36 and 12 sectors on the 10
rings; 36 sectors on 20 rings) and the mass-weighted excess CoV (36 sectors, 10 rings) of
`docs/tata_rings.py`, the radial spread of `docs/tata_spread.py`, what the chute still held at
the end (`left_kg`) and the CPU time, each as the range over the seeds, and the length of
smooth steel between the lowest rib and the tip.  A geometry that
changes only the hybrid (its ribbed share) is set against the shipped rock box.  Verdict, on
the mass-weighted CoV at 36 sectors: with two or more seeds of each chute, one chute is more
uniform where the two ranges do not overlap; with one seed, where the difference is larger
than SEED_SCATTER, the largest spread between the seeds of one chute at 2x (docs/cases.md); with one
seed on one side only, where the difference of the means is larger than SEED_SCATTER.
"""

from __future__ import annotations

import json
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "docs"))

import tata_rings  # noqa: E402  (docs/: the ring measures)
import tata_spread  # noqa: E402  (docs/: the radial spread)
from charging.dem.chute import UChute  # noqa: E402
SEED_SCATTER = 0.025       # 2x, three seeds: D5 on the shipped hybrid, 0.154-0.179 (docs/cases.md)

VARIANTS = (  # (series, suffix, words, chutes run)
    ("d1", "", "as shipped: ribs 0.2 m high every 0.4 m, hybrid ribbed on the upper 2/3", ("hybrid", "rockbox")),
    ("d1", "rib10cm", "ribs 0.1 m high", ("hybrid", "rockbox")),
    ("d1", "rib30cm", "ribs 0.3 m high", ("hybrid", "rockbox")),
    ("d1", "pitch80cm", "ribs every 0.8 m", ("hybrid", "rockbox")),
    ("d1", "frac50", "hybrid ribbed on the upper 1/2", ("hybrid",)),
    ("d1", "frac80", "hybrid ribbed on the upper 4/5", ("hybrid",)),
    ("d5", "", "as shipped", ("hybrid", "rockbox")),
    ("d5", "pitch80cm", "ribs every 0.8 m", ("hybrid", "rockbox")),
)


def smooth_run_m(chute: dict) -> float:
    """Length of smooth steel between the lowest rib and the tip (the whole chute if straight),
    from the case's [chute] table and the chute's own rib layout (UChute.rib_positions_m)."""
    keys = ("liner", "rib_height_m", "rib_spacing_m", "rib_fraction", "s_top_m")
    c = UChute(chute["length_m"], chute["width_m"], chute["side_height_m"], chute["pivot_z_m"],
               **{k: chute[k] for k in keys if k in chute})
    ribs = c.rib_positions_m()
    return float(c.length_m - (ribs.max() if len(ribs) else 0.0))


def scene_row(d: Path) -> dict:
    """The measures of one scene folder (delivery.h5, case.toml, summary.json)."""
    m = tata_rings.scene_measures(d / "delivery.h5")
    s = json.loads((d / "summary.json").read_text())
    case = tomllib.loads((d / "case.toml").read_text())
    return {"smooth_m": smooth_run_m(case["chute"]), "cov36": m[(10, 36)][0], "cov12": m[(10, 12)][0], "excess36": m[(10, 36)][1],
            "cov36_20": m[(20, 36)][0], "spread_m": tata_spread.spread(d)["mean_sd_m"],
            "left_kg": s["mass"]["left_kg"], "offset_m": s["delivery"]["centroid_offset_m"],
            "cpu_s": s.get("cpu_s", float("nan"))}


def collect(pairs: list[tuple[Path, Path]]) -> list[dict]:
    """One entry per variant: {series, suffix, words, hybrid: [row per seed], rockbox: [...]},
    for the (GEOM_DIR, BASE_DIR) pairs whose scenes of that variant are both there."""
    out = []
    for series, suffix, words, chutes in VARIANTS:
        runs = {"hybrid": [], "rockbox": []}
        for geom_dir, base_dir in pairs:
            dirs = {c: (geom_dir / f"tata-{series}-{c}-{suffix}") if (suffix and c in chutes)
                    else (base_dir / f"tata-{series}-{c}")
                    for c in runs}
            if all((d / "delivery.h5").exists() for d in dirs.values()):
                for c, d in dirs.items():
                    runs[c].append(scene_row(d))
        if runs["hybrid"]:
            out.append({"series": series, "suffix": suffix, "words": words, **runs,
                        "rockbox_shipped": suffix != "" and "rockbox" not in chutes})
    return out


def verdict(hybrid_covs: list[float], rockbox_covs: list[float]) -> str:
    if min(len(hybrid_covs), len(rockbox_covs)) >= 2:
        if max(rockbox_covs) < min(hybrid_covs):
            return "rock box more uniform"
        if max(hybrid_covs) < min(rockbox_covs):
            return "hybrid more uniform"
        return "tied (the seeds' ranges overlap)"
    d = sum(hybrid_covs) / len(hybrid_covs) - sum(rockbox_covs) / len(rockbox_covs)   # one side has one seed
    if d > SEED_SCATTER:
        return "rock box more uniform"
    if d < -SEED_SCATTER:
        return "hybrid more uniform"
    return "tied"


def span(vals: list[float], fmt: str) -> str:
    lo, hi = min(vals), max(vals)
    return f"{lo:{fmt}}" if f"{lo:{fmt}}" == f"{hi:{fmt}}" else f"{lo:{fmt}}–{hi:{fmt}}"


def folders_used(groups: list[tuple[Path, ...]]) -> str:
    """The folder groups of each seed ((variant, base) pairs here) as the tables name them,
    relative to the repository."""
    def rel(p: Path) -> str:
        return str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(p)
    return ", ".join(" + ".join(f"`{rel(d)}`" for d in group) for group in groups)


def main(pairs: list[tuple[Path, Path]]) -> str:
    used = folders_used(pairs)
    lines = [f"Crossings from {used} (`docs/tata_geometry.py`, one pair of folders per seed).  Each cell: "
             "hybrid / rock box, the range over the seeds.", "",
             "| 2x coke, chute | seeds | smooth run below the last rib [m] | mass-weighted CoV, 10 rings × 36 sectors | 10 × 12 | 20 × 36 | excess CoV, 10 × 36 "
             "| radial spread [m] | left on the chute [kg] | CPU [s] | hybrid − rock box, mean (10 × 36) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for v in collect(pairs):
        h, r = v["hybrid"], v["rockbox"]
        cells = [f"{span([x[k] for x in h], f)} / {span([x[k] for x in r], f)}"
                 for k, f in (("smooth_m", ".1f"), ("cov36", ".3f"), ("cov12", ".3f"), ("cov36_20", ".3f"), ("excess36", ".3f"),
                              ("spread_m", ".3f"), ("left_kg", ".0f"), ("cpu_s", ".0f"))]
        words = v["words"] + (" (rock box as shipped)" if v["rockbox_shipped"] else "")
        hc, rc = [x["cov36"] for x in h], [x["cov36"] for x in r]
        diff = sum(hc) / len(hc) - sum(rc) / len(rc)
        lines.append(f"| {v['series'].upper()}, {words} | {len(h)} | " + " | ".join(cells) + f" | {diff:+.3f}: {verdict(hc, rc)} |")
    return "\n".join(lines)


def figure(pairs: list[tuple[Path, Path]], straight: list[Path], png: Path) -> None:
    """D1's mass-weighted CoV (10 rings × 36 sectors) of every scene and seed, one column of
    hybrid and rock box per rib layout; the straight chute (STRAIGHT_DIRS/tata-d1-straight) as a
    line."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = [v for v in collect(pairs) if v["series"] == "d1"]
    fig, ax = plt.subplots(figsize=(8.6, 4.4))
    for k, v in enumerate(rows):
        for c, dx, col, mk in (("hybrid", -0.12, "tab:orange", "o"), ("rockbox", 0.12, "tab:green", "s")):
            ys = [x["cov36"] for x in v[c]]
            ax.plot([k + dx] * len(ys), ys, mk, color=col, mfc="none" if (c == "rockbox" and v["rockbox_shipped"]) else col,
                    ms=7, label=("hybrid" if c == "hybrid" else "rock box") if k == 0 else None)
    st = [scene_row(d / "tata-d1-straight")["cov36"] for d in straight if (d / "tata-d1-straight" / "delivery.h5").exists()]
    for y in st:
        ax.axhline(y, color="tab:blue", lw=1, ls="--", label="straight (as shipped)" if y == st[0] else None)
    ax.set_xticks(range(len(rows)))
    short = {"": "as shipped\n(0.2 m every 0.4 m)", "rib10cm": "ribs\n0.1 m high", "rib30cm": "ribs\n0.3 m high",
             "pitch80cm": "ribs\nevery 0.8 m", "frac50": "hybrid ribbed\non the upper 1/2",
             "frac80": "hybrid ribbed\non the upper 4/5"}
    ax.set_xticklabels([short.get(v["suffix"], v["suffix"]) for v in rows], fontsize=8)
    ax.set_ylabel("mass-weighted ring CoV, 10 rings × 36 sectors")
    ax.set_title("seed 003 D1 coke at 2×, one point per seed (open: the shipped rock box again)", fontsize=10)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    tmp = png.with_name(f".{png.name}.tmp.png")
    fig.savefig(tmp, dpi=130)
    tmp.replace(png)


def default_pairs() -> list[tuple[Path, Path]]:
    res = ROOT / "results"
    return [(res / f"tata-geom{s}", res / f"tata-cg2{s}") for s in ("", "-s100", "-s200")]


if __name__ == "__main__":
    argv = sys.argv[1:]
    png = None
    if "--figure" in argv:
        i = argv.index("--figure")
        png = Path(argv[i + 1])
        del argv[i:i + 2]
    args = [Path(a) for a in argv]
    if len(args) % 2:
        sys.exit("usage: docs/tata_geometry.py [GEOM_DIR BASE_DIR ...] (pairs, one per seed)")
    pairs = list(zip(args[::2], args[1::2])) if args else default_pairs()
    print(main(pairs))
    if png:
        figure(pairs, [b for _g, b in pairs], png)
