"""D1's (and D5's) hybrid against rock-box chute with other rib dimensions (docs/cases.md, "Is D1's tie the
assumed chute's?").

    .venv/bin/python docs/tata_geometry.py [GEOM_DIR BASE_DIR ...]
        # default: results/tata-geom results/tata-cg2, then the -s100 and -s200 folders of each (other seeds)

Reads the crossings of `cases/tata/geom/` (GEOM_DIR/tata-<series>-<chute>-<variant>/) and of the
2x scenes they were made from (BASE_DIR/tata-<series>-<chute>/), one (GEOM_DIR, BASE_DIR) pair per seed,
and prints one row per chute geometry: the mass-weighted ring CoV (36 and 12 sectors on the 10
rings; 36 sectors on 20 rings) and the mass-weighted excess CoV (36 sectors, 10 rings) of
`docs/tata_rings.py`, the radial spread of `docs/tata_spread.py`, what the chute still held at
the end (`left_kg`) and the CPU time, each as the range over the seeds.  A geometry that
changes only the hybrid (its ribbed share) is set against the shipped rock box.  Verdict, on
the mass-weighted CoV at 36 sectors: with two or more seeds of each chute, one chute is more
uniform where the two ranges do not overlap; with one seed, where the difference is larger
than SEED_SCATTER, the largest spread between seeds of one chute at 2x (docs/cases.md).
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SEED_SCATTER = 0.012       # 2x, three seeds: hybrid 0.137-0.149, rock box 0.140-0.152 (docs/cases.md)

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


def _load(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "docs" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def scene_row(d: Path) -> dict:
    """The measures of one scene folder (delivery.h5, case.toml, summary.json)."""
    rings, spread = _load("tata_rings"), _load("tata_spread")
    m = rings.scene_measures(d / "delivery.h5")
    s = json.loads((d / "summary.json").read_text())
    return {"cov36": m[(10, 36)][0], "cov12": m[(10, 12)][0], "excess36": m[(10, 36)][1],
            "cov36_20": m[(20, 36)][0], "spread_m": spread.spread(d)["mean_sd_m"],
            "left_kg": s["mass"]["left_kg"], "cpu_s": s.get("cpu_s", float("nan"))}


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
    d = hybrid_covs[0] - rockbox_covs[0]
    if d > SEED_SCATTER:
        return "rock box more uniform"
    if d < -SEED_SCATTER:
        return "hybrid more uniform"
    return "tied"


def _range(vals: list[float], fmt: str) -> str:
    lo, hi = min(vals), max(vals)
    return f"{lo:{fmt}}" if f"{lo:{fmt}}" == f"{hi:{fmt}}" else f"{lo:{fmt}}–{hi:{fmt}}"


def main(pairs: list[tuple[Path, Path]]) -> str:
    def rel(p: Path) -> str:
        return str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(p)
    used = ", ".join(f"`{rel(g)}` + `{rel(b)}`" for g, b in pairs)
    lines = [f"Crossings from {used} (`docs/tata_geometry.py`, one pair of folders per seed).  Each cell: "
             "hybrid / rock box, the range over the seeds.", "",
             "| 2x coke, chute | seeds | mass-weighted CoV, 10 rings × 36 sectors | 10 × 12 | 20 × 36 | excess CoV, 10 × 36 "
             "| radial spread [m] | left on the chute [kg] | CPU [s] | hybrid − rock box, mean (10 × 36) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for v in collect(pairs):
        h, r = v["hybrid"], v["rockbox"]
        cells = [f"{_range([x[k] for x in h], f)} / {_range([x[k] for x in r], f)}"
                 for k, f in (("cov36", ".3f"), ("cov12", ".3f"), ("cov36_20", ".3f"), ("excess36", ".3f"),
                              ("spread_m", ".3f"), ("left_kg", ".0f"), ("cpu_s", ".0f"))]
        words = v["words"] + (" (rock box as shipped)" if v["rockbox_shipped"] else "")
        hc, rc = [x["cov36"] for x in h], [x["cov36"] for x in r]
        diff = sum(hc) / len(hc) - sum(rc) / len(rc)
        lines.append(f"| {v['series'].upper()}, {words} | {len(h)} | " + " | ".join(cells) + f" | {diff:+.3f}: {verdict(hc, rc)} |")
    return "\n".join(lines)


def default_pairs() -> list[tuple[Path, Path]]:
    res = ROOT / "results"
    return [(res / f"tata-geom{s}", res / f"tata-cg2{s}") for s in ("", "-s100", "-s200")]


if __name__ == "__main__":
    args = [Path(a) for a in sys.argv[1:]]
    if len(args) % 2:
        sys.exit("usage: docs/tata_geometry.py [GEOM_DIR BASE_DIR ...] (pairs, one per seed)")
    print(main(list(zip(args[::2], args[1::2])) if args else default_pairs()))
