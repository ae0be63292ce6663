"""Seed 003's second claim about the chutes: their radial *spread*, from the recorded crossings.

    .venv/bin/python docs/tata_spread.py [RESULTS_DIR ...]      # default results/tata

Seed 003 (§4, Conclusions): "The rock box chute provides the greatest spreading effect of
charge whereas the straight chute provides the least amount of spread, the hybrid chute being
somewhere in between."  For every `<scene>/delivery.h5` under RESULTS_DIR (with its
`case.toml`), the scene's tilt program (charging.dem.delivery.charge_program: the angle held
for its share of the charge time, moved at the tilt rate) gives the time window of each held
angle.  The crossings of the plane between 1 s after a hold starts and 1 s before it ends
(the transit from spout to plane, spout → chute → plane, takes about 1–2 s, so these parcels
left the chute at that angle or were stored on it) give the mass-weighted standard deviation
of their radius r = sqrt(x² + y²): the radial spread of that angle's delivery.  Printed per
scene: the spread of each hold, the mass-weighted mean over the holds, and per series whether
the order is straight < hybrid < rock box.  Holds shorter than 3 s are skipped (they hold no
steady window).
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from charging.dem.delivery import charge_program  # noqa: E402

MARGIN_S = 1.0
MIN_HOLD_S = 3.0


def hold_windows(case: dict) -> list[tuple[float, float, float]]:
    """(angle_deg, t_start_s, t_end_s) of every hold of the scene's tilt program."""
    ch = case["charge"]
    return charge_program(ch["angles_deg"], ch["weight_percent"], ch["mass_t"] / ch["rate_t_s"],
                          case["chute"]["tilt_rate_deg_s"]).holds()


def spread(scene_dir: Path) -> dict:
    case = tomllib.loads((scene_dir / "case.toml").read_text())
    with h5py.File(scene_dir / "delivery.h5", "r") as f:
        r = f["records"]
        x, y, m, t = r["x_m"][()], r["y_m"][()], r["mass_kg"][()], r["time_s"][()]
    rad = np.hypot(x, y)
    holds = []
    for a, t0, t1 in hold_windows(case):
        if t1 - t0 < MIN_HOLD_S:
            continue
        sel = (t >= t0 + MARGIN_S) & (t <= t1 - MARGIN_S)
        if m[sel].sum() <= 0.0:
            continue
        w = m[sel]
        mean = float(np.average(rad[sel], weights=w))
        sd = float(np.sqrt(np.average((rad[sel] - mean) ** 2, weights=w)))
        holds.append({"angle_deg": a, "mass_kg": float(w.sum()), "r_mean_m": mean, "r_sd_m": sd})
    total = sum(h["mass_kg"] for h in holds)
    mean_sd = sum(h["r_sd_m"] * h["mass_kg"] for h in holds) / total if total > 0 else float("nan")
    return {"holds": holds, "mean_sd_m": mean_sd}


def main(dirs: list[Path]) -> None:
    for d in dirs:
        print(f"Crossings from `{d}` (`docs/tata_spread.py`): mass-weighted radial standard deviation [m]"
              f" of each held angle's delivery (crossings {MARGIN_S:g} s inside the hold).\n")
        res = {p.parent.name: spread(p.parent) for p in sorted(d.glob("*/delivery.h5"))}
        print("| scene | mean over the holds | per hold: angle° r_mean / r_sd |\n|---|---|---|")
        for name, s in res.items():
            holds = ", ".join(f"{h['angle_deg']:g}° {h['r_mean_m']:.2f}/{h['r_sd_m']:.2f}" for h in s["holds"])
            print(f"| {name} | {s['mean_sd_m']:.3f} | {holds} |")
        print("\n| series | straight / hybrid / rock box | straight < hybrid < rock box |\n|---|---|---|")
        for series in ("d1", "d5", "d2", "d4"):
            got = [res.get(f"tata-{series}-{c}") for c in ("straight", "hybrid", "rockbox")]
            if any(g is None for g in got):
                continue
            v = [g["mean_sd_m"] for g in got]
            order = "yes" if v[0] < v[1] < v[2] else ("straight least only" if v[0] < min(v[1:]) else "no")
            print(f"| {series.upper()} | {v[0]:.3f} / {v[1]:.3f} / {v[2]:.3f} | {order} |")
        print()


if __name__ == "__main__":
    main([Path(a) for a in sys.argv[1:]] or [ROOT / "results" / "tata"])
