"""Seed 003's "most even distribution" read as evenness over the plane, not only symmetry per ring
(docs/cases.md, "Even over the plane, or symmetric around it?").

    .venv/bin/python docs/tata_evenness.py DIR[,DIR...] [DIR[,DIR...] ...]
        # e.g. results/tata results/tata-cg2,results/tata-twist results/tata-cg2-s100,results/tata-twist-s100
    .venv/bin/python docs/tata_evenness.py --ring 4 --windows 0,56,72,80 --series d1 DIR[,DIR...] ...

Each argument is one seed's folders, comma-separated.  Every `<folder>/tata-<series>-<chute>[-<variant>]/`
with a `delivery.h5` is one run; runs with the same series, variant and folder name (the name without
its `-s<N>` seed suffix) are seeds of one scene.  From the recorded crossings on 10 rings × 36
sectors to 4.1 m (the shipped map) it gives, per chute, the range over the seeds of

* CoV_area, the area-weighted CoV of mass per unit area over the disc, and its exact parts
  CoV_radial (ring means) and CoV_circ (the symmetry figure, area-weighted): `charging.dem.sampling.
  area_evenness`;
* CoV_circ with each ring's counting noise taken out (its CoV replaced by the excess CoV
  sqrt(max(CoV_k² − CoV_counting,k², 0)) of `docs/tata_rings.py`).

Per scene it states seed 003's order (straight > hybrid > rock box) on CoV_area, CoV_radial and the
excess CoV_circ: "yes" where the seeds' ranges do not overlap, "straight highest" where only that
part holds, "no" otherwise.  A second table gives, per scene and chute, the excess CoV of each of
the 10 rings (the mean over the seeds) and the ring's share of the delivered mass: where across
the radius the chutes differ.

With `--ring K --windows T0,T1,...` it prints instead, for ring K (1 = the axis) of each scene of
`--series`, the mass that crossed it in each time window [T_i, T_i+1) (the last window runs to the
end) and the excess CoV of that window's crossings alone, each the mean over the seeds: which part
of the charge makes a ring uneven.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from charging.dem.delivery import counting_cov  # noqa: E402
from charging.dem.sampling import area_evenness, delivery_map, ring_cov  # noqa: E402

RINGS, SECTORS, OUTER_M = 10, 36, 4.1
CHUTES = ("straight", "hybrid", "rockbox")
NAME = re.compile(r"^tata-(d1|d5|d2|d4)-(straight|hybrid|rockbox)(-[a-z0-9-]+)?$")
MEASURES = ("area_cov", "radial", "circumferential", "circ_excess")


def evenness(x, y, m, rings: int = RINGS, sectors: int = SECTORS, outer_m: float = OUTER_M) -> dict:
    """area_cov, radial, circumferential and circ_excess of the crossings (module docstring)."""
    edges = np.linspace(0.0, outer_m, rings + 1)
    dmap = delivery_map(x, y, m, edges, sectors)
    cov = ring_cov(dmap)
    _n, s1, s2 = counting_cov(x, y, m, edges)
    with np.errstate(invalid="ignore", divide="ignore"):
        floor = np.where(s1 > 0.0, np.sqrt((sectors - 1) * s2) / np.where(s1 > 0.0, s1, 1.0), 0.0)
    excess = np.sqrt(np.maximum(np.where(np.isfinite(cov), cov, 0.0) ** 2 - floor**2, 0.0))
    out = area_evenness(dmap, edges)
    out["circ_excess"] = area_evenness(dmap, edges, ring_cov_k=excess)["circumferential"]
    out["ring_excess"] = excess
    out["ring_share"] = s1 / max(float(s1.sum()), 1e-300)
    return out


def _records(d: Path):
    with h5py.File(d / "delivery.h5", "r") as f:
        r = f["records"]
        return r["x_m"][()], r["y_m"][()], r["mass_kg"][()], r["time_s"][()]


def scene_evenness(d: Path) -> dict:
    x, y, m, _t = _records(d)
    return evenness(x, y, m)


def ring_windows(d: Path, ring: int, windows_s: list[float]) -> list[tuple[float, float]]:
    """(mass [kg], excess CoV) of ring ``ring`` (1-based) per time window of the crossings."""
    x, y, m, t = _records(d)
    bounds = list(windows_s) + [np.inf]
    out = []
    for t0, t1 in zip(bounds[:-1], bounds[1:]):
        sel = (t >= t0) & (t < t1)
        e = evenness(x[sel], y[sel], m[sel])
        edges = np.linspace(0.0, OUTER_M, RINGS + 1)
        r = np.hypot(x[sel], y[sel])
        in_ring = (r >= edges[ring - 1]) & (r < edges[ring])
        out.append((float(m[sel][in_ring].sum()), float(e["ring_excess"][ring - 1])))
    return out


def _runs(groups: list[tuple[Path, ...]]):
    """(series, folder name without its -s<N> seed suffix, variant, chute, scene folder) of every
    run under the groups' folders."""
    for group in groups:
        for folder in group:
            label = re.sub(r"-s\d+$", "", folder.name)
            for p in sorted(folder.glob("tata-*/delivery.h5")):
                hit = NAME.match(p.parent.name)
                if hit:
                    yield hit.group(1), label, hit.group(3) or "", hit.group(2), p.parent


def _runs_name(label: str, variant: str) -> str:
    return label if variant.lstrip("-") in label else label + variant


def windows_table(groups: list[tuple[Path, ...]], ring: int, windows_s: list[float], series: str) -> str:
    edges = np.linspace(0.0, OUTER_M, RINGS + 1)
    heads = [f"{a:g}–{b:g} s" for a, b in zip(windows_s[:-1], windows_s[1:])] + [f"from {windows_s[-1]:g} s"]
    lines = [f"Ring {ring} ({edges[ring - 1]:.2f}–{edges[ring]:.2f} m): mass [kg] / excess CoV of the crossings "
             "in each time window, the mean over the seeds.", "",
             "| runs | chute | seeds | " + " | ".join(heads) + " |", "|---|---|---|" + "---|" * len(heads)]
    found: dict = {}
    for s, label, variant, chute, d in _runs(groups):
        if s == series:
            found.setdefault((label, variant, chute), []).append(ring_windows(d, ring, windows_s))
    for (label, variant, chute), rows in sorted(found.items(), key=lambda kv: (kv[0][0], kv[0][1], CHUTES.index(kv[0][2]))):
        a = np.mean(np.asarray(rows), axis=0)
        lines.append(f"| {_runs_name(label, variant)} | {chute} | {len(rows)} | " + " | ".join(f"{mk:.0f} / {ek:.3f}" for mk, ek in a) + " |")
    return "\n".join(lines)


def collect(groups: list[tuple[Path, ...]]) -> dict:
    """{(series, folder name, variant): {chute: [evenness of each seed]}}."""
    out: dict = {}
    for series, label, variant, chute, d in _runs(groups):
        out.setdefault((series, label, variant), {}).setdefault(chute, []).append(scene_evenness(d))
    return out


def verdict(st: list[float], hy: list[float], rb: list[float]) -> str:
    if max(rb) < min(hy) and max(hy) < min(st):
        return "yes"
    if min(st) > max(max(hy), max(rb)):
        return "straight highest"
    return "no"


def _cell(vals: list[float]) -> str:
    lo, hi = min(vals), max(vals)
    return f"{lo:.3f}" if f"{lo:.3f}" == f"{hi:.3f}" else f"{lo:.3f}–{hi:.3f}"


def main(groups: list[tuple[Path, ...]]) -> str:
    lines = ["| series | runs | chute | seeds | CoV_area | CoV_radial | CoV_circ | CoV_circ, counting noise out "
             "| (1) by CoV_area / CoV_radial / CoV_circ excess |",
             "|---|---|---|---|---|---|---|---|---|"]
    for (series, label, variant), runs in sorted(collect(groups).items()):
        have = [c for c in CHUTES if c in runs]
        words = ""
        if len(have) == 3:
            words = " / ".join(verdict(*[[r[k] for r in runs[c]] for c in CHUTES])
                               for k in ("area_cov", "radial", "circ_excess"))
        for i, chute in enumerate(have):
            rows = runs[chute]
            cells = " | ".join(_cell([r[k] for r in rows]) for k in MEASURES)
            lines.append(f"| {series.upper()} | {_runs_name(label, variant)} | {chute} | {len(rows)} | {cells} | "
                         f"{words if i == 0 else ''} |")
    lines += ["", "| series | runs | chute | seeds | excess CoV per ring, axis to wall (mean over the seeds) "
              "| mass share per ring |", "|---|---|---|---|---|---|"]
    for (series, label, variant), runs in sorted(collect(groups).items()):
        for chute in (c for c in CHUTES if c in runs):
            rows = runs[chute]
            ex = np.mean([r["ring_excess"] for r in rows], axis=0)
            sh = np.mean([r["ring_share"] for r in rows], axis=0)
            lines.append(f"| {series.upper()} | {_runs_name(label, variant)} | {chute} | {len(rows)} | "
                         + " ".join(f"{v:.3f}" for v in ex) + " | " + " ".join(f"{v:.2f}" for v in sh) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    import argparse
    ap = argparse.ArgumentParser(description="evenness over the plane of seed 003's delivery scenes")
    ap.add_argument("groups", nargs="+", help="one seed's folders, comma-separated")
    ap.add_argument("--ring", type=int, help="1-based ring for the time-window table")
    ap.add_argument("--windows", help="window starts [s], comma-separated")
    ap.add_argument("--series", default="d1")
    a = ap.parse_args()
    groups = [tuple(Path(d) for d in g.split(",") if d) for g in a.groups]
    if a.ring:
        if not a.windows or not 1 <= a.ring <= RINGS:
            ap.error(f"--ring takes 1-{RINGS} and needs --windows")
        print(windows_table(groups, a.ring, [float(v) for v in a.windows.split(",")], a.series))
    else:
        print(main(groups))
