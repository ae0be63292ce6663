"""D1's hybrid against rock-box chute with other rib dimensions (docs/cases.md, "Is D1's tie the
assumed chute's?").

    .venv/bin/python docs/tata_geometry.py [GEOM_DIR [BASE_DIR]]   # default results/tata-geom results/tata-cg2

Reads the crossings of `cases/tata/geom/` (GEOM_DIR/tata-d1-<chute>-<variant>/) and of the 2x
scenes they were made from (BASE_DIR/tata-d1-<chute>/), and prints one row per chute geometry:
the mass-weighted ring CoV (36 and 12 sectors on the 10 rings; 36 sectors on 20 rings) and the
mass-weighted excess CoV (36 sectors, 10 rings) of `docs/tata_rings.py`, the radial spread of
`docs/tata_spread.py`, what the chute still held at the end (`left_kg`), the CPU time, and the
hybrid's minus the rock box's mass-weighted CoV at 36 sectors.  A second table splits the
crossings into the steady part (inside a hold, 1 s from its ends, as `docs/tata_spread.py`) and
the transient rest (the moves, the first and last second of each hold, the drain): the mass
share of the transient part and the excess CoV of each part, where seed 003 places the rock
box's advantage ("material ... may unload in an unsteady manner as the chute angle decreases.
The rock box design suffers least from this effect").  A geometry that changes only
the hybrid (its ribbed share) is set against the shipped rock box.  Seed 003's order (rock box
more uniform than hybrid) counts as shown only where that difference is larger than
SEED_SCATTER, the largest spread between seeds of one chute at 2x (docs/cases.md).
"""

from __future__ import annotations

import importlib.util
import json
import sys
import tomllib
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SEED_SCATTER = 0.012       # 2x, three seeds: hybrid 0.137-0.149, rock box 0.140-0.152 (docs/cases.md)

VARIANTS = (  # (suffix, words, chutes run)
    ("", "as shipped: ribs 0.2 m high every 0.4 m, hybrid ribbed on the upper 2/3", ("hybrid", "rockbox")),
    ("rib10cm", "ribs 0.1 m high", ("hybrid", "rockbox")),
    ("rib30cm", "ribs 0.3 m high", ("hybrid", "rockbox")),
    ("pitch80cm", "ribs every 0.8 m", ("hybrid", "rockbox")),
    ("frac50", "hybrid ribbed on the upper 1/2", ("hybrid",)),
    ("frac80", "hybrid ribbed on the upper 4/5", ("hybrid",)),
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
    with h5py.File(d / "delivery.h5", "r") as f:
        r = f["records"]
        x, y, mass, t = r["x_m"][()], r["y_m"][()], r["mass_kg"][()], r["time_s"][()]
    steady = np.zeros(t.shape, bool)
    for _a, t0, t1 in spread.hold_windows(tomllib.loads((d / "case.toml").read_text())):
        steady |= (t >= t0 + spread.MARGIN_S) & (t <= t1 - spread.MARGIN_S)
    parts = {k: rings.measures(x[sel], y[sel], mass[sel], 10, 36) for k, sel in (("steady", steady), ("transient", ~steady))}
    return {"cov36": m[(10, 36)][0], "cov12": m[(10, 12)][0], "excess36": m[(10, 36)][1],
            "cov36_20": m[(20, 36)][0], "spread_m": spread.spread(d)["mean_sd_m"],
            "left_kg": s["mass"]["left_kg"], "cpu_s": s.get("cpu_s", float("nan")),
            "transient_share": float(mass[~steady].sum() / mass.sum()),
            "steady_excess36": parts["steady"][1], "transient_excess36": parts["transient"][1]}


def collect(geom_dir: Path, base_dir: Path) -> list[dict]:
    """One entry per variant whose scenes are all there: {suffix, words, hybrid, rockbox}."""
    out = []
    for suffix, words, chutes in VARIANTS:
        rows = {}
        for c in ("hybrid", "rockbox"):
            d = (geom_dir / f"tata-d1-{c}-{suffix}") if (suffix and c in chutes) else (base_dir / f"tata-d1-{c}")
            if not (d / "delivery.h5").exists():
                break
            rows[c] = scene_row(d)
        else:
            out.append({"suffix": suffix, "words": words, **rows,
                        "rockbox_shipped": suffix != "" and "rockbox" not in chutes})
    return out


def verdict(hybrid_cov: float, rockbox_cov: float) -> str:
    d = hybrid_cov - rockbox_cov
    if d > SEED_SCATTER:
        return "rock box more uniform"
    if d < -SEED_SCATTER:
        return "hybrid more uniform"
    return "tied"


def main(geom_dir: Path, base_dir: Path) -> str:
    lines = [f"Crossings from `{geom_dir}` and `{base_dir}` (`docs/tata_geometry.py`).  Each cell: hybrid / rock box.", "",
             "| D1, 2x, chute | mass-weighted CoV, 10 rings × 36 sectors | 10 × 12 | 20 × 36 | excess CoV, 10 × 36 "
             "| radial spread [m] | left on the chute [kg] | CPU [s] | hybrid − rock box (10 × 36) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for v in collect(geom_dir, base_dir):
        h, r = v["hybrid"], v["rockbox"]
        cells = [f"{h[k]:{f}} / {r[k]:{f}}" for k, f in (("cov36", ".3f"), ("cov12", ".3f"), ("cov36_20", ".3f"),
                                                         ("excess36", ".3f"), ("spread_m", ".3f"), ("left_kg", ".0f"),
                                                         ("cpu_s", ".0f"))]
        words = v["words"] + (" (rock box as shipped)" if v["rockbox_shipped"] else "")
        diff = h["cov36"] - r["cov36"]
        lines.append(f"| {words} | " + " | ".join(cells) + f" | {diff:+.3f}: {verdict(h['cov36'], r['cov36'])} |")
    lines += ["", "| D1, 2x, chute | transient mass share | excess CoV, steady part (10 × 36) | excess CoV, transient part |",
              "|---|---|---|---|"]
    for v in collect(geom_dir, base_dir):
        h, r = v["hybrid"], v["rockbox"]
        lines.append(f"| {v['words']} | " + " | ".join(f"{h[k]:.3f} / {r[k]:.3f}" for k in
                                                          ("transient_share", "steady_excess36", "transient_excess36")) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    args = [Path(a) for a in sys.argv[1:]]
    geom = args[0] if args else ROOT / "results" / "tata-geom"
    base = args[1] if len(args) > 1 else ROOT / "results" / "tata-cg2"
    print(main(geom, base))
