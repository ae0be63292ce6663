"""Seed 001 §4.3.2's ring cover as a top view, from a yu-1to10 run's particle frames.

    .venv/bin/python docs/yu_cover.py RESULTS_DIR [RESULTS_DIR ...]     # e.g. results/yu-1to10

Seed 001 (Figs. 28-29) compares "a top view of the bed" of the rig with the simulation: the
first pellet ring "enters at the wall and covers about one third of the radius", the second
"extends the covered region to about half of the radius".  The mass shares of
`docs/yu_rings.py` are not that observable: a ring can hold most of the pellets in the outer
third and still show pellets on top further in.  This script looks from above instead.

For the frames after dumps 3 and 4 (`vtk/particles_00003.vtp`, `_00004.vtp`, written at the
end of each dump; the rig has no descent), on a square grid of sight lines `spacing_m` apart
over the disc, the top of each parcel's sphere above a sight line at horizontal distance d from
its centre is z + sqrt(R² - d²); the parcel seen from above is the one with the highest top.
A sight line is *covered* when that parcel came with a pellet dump (dump_id ≥ 3: the rings,
not the initial bed's thin pellet layer).  Per division (the run's `division_edges_m`): the
covered share of its sight lines.  The covered region reaches in from the wall to the inner
edge of the innermost division of the unbroken run of divisions, counted from the wall, whose
covered share is at least one half; its width is given as a share of the radius (and, to show
how much the threshold matters, with shares of at least 0.25 and 0.75).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

#: seed 001's reading of its top views: the covered width / R after the first and second ring
SEED_001 = {3: 1.0 / 3.0, 4: 0.5}


def top_view(position_m: np.ndarray, radius_m: np.ndarray, label: np.ndarray,
             radius_disc_m: float, spacing_m: float):
    """The label of the parcel seen from above on each sight line of a square grid over the
    disc r < radius_disc_m: returns (x_m, y_m, label_seen), label_seen = -1 where no parcel
    lies under the sight line."""
    n = int(np.ceil(radius_disc_m / spacing_m))
    ax = (np.arange(-n, n) + 0.5) * spacing_m
    gx, gy = np.meshgrid(ax, ax, indexing="ij")
    inside = gx ** 2 + gy ** 2 < radius_disc_m ** 2
    top = np.full(gx.shape, -np.inf)
    seen = np.full(gx.shape, -1, np.int64)
    x0 = ax[0]
    for (x, y, z), r, lab in zip(position_m, radius_m, label):
        i0 = max(int(np.floor((x - r - x0) / spacing_m)), 0)
        i1 = min(int(np.ceil((x + r - x0) / spacing_m)) + 1, 2 * n)
        j0 = max(int(np.floor((y - r - x0) / spacing_m)), 0)
        j1 = min(int(np.ceil((y + r - x0) / spacing_m)) + 1, 2 * n)
        if i0 >= i1 or j0 >= j1:
            continue
        d2 = (gx[i0:i1, j0:j1] - x) ** 2 + (gy[i0:i1, j0:j1] - y) ** 2
        h = z + np.sqrt(np.maximum(r * r - d2, 0.0))
        win = (d2 < r * r) & (h > top[i0:i1, j0:j1])
        top[i0:i1, j0:j1][win] = h[win]
        seen[i0:i1, j0:j1][win] = lab
    return gx[inside], gy[inside], seen[inside]


def covered_shares(x_m, y_m, covered, edges_m) -> np.ndarray:
    """The covered share of the sight lines in each division [edges_m[k], edges_m[k+1])."""
    k = np.searchsorted(edges_m, np.hypot(x_m, y_m), side="right") - 1
    m = len(edges_m) - 1
    ok = (k >= 0) & (k < m)
    lines = np.bincount(k[ok], minlength=m)
    hits = np.bincount(k[ok], weights=np.asarray(covered, float)[ok], minlength=m)
    return np.where(lines > 0, hits / np.maximum(lines, 1), np.nan)


def covered_width(shares: np.ndarray, edges_m: np.ndarray, threshold: float = 0.5) -> float:
    """Width of the unbroken run of divisions, from the wall in, whose covered share ≥ threshold,
    as a share of the radius (0 when the wall division itself is not covered)."""
    inner = edges_m[-1]
    for i in range(len(shares) - 1, -1, -1):
        if not shares[i] >= threshold:
            break
        inner = edges_m[i]
    return float((edges_m[-1] - inner) / edges_m[-1])


def read_frame(path: Path):
    import pyvista as pv
    m = pv.read(path)
    return (np.asarray(m.points, float), np.asarray(m.point_data["radius_m"], float),
            np.asarray(m.point_data["dump_id"], np.int64))


def cover(run: Path, spacing_m: float = 0.004) -> dict:
    summary = json.loads((run / "summary.json").read_text())
    edges = np.asarray(summary["dumps"][0]["division_edges_m"], float)
    out = {"edges_m": edges}
    for k in (3, 4):
        pos, rad, dump = read_frame(run / "vtk" / f"particles_{k:05d}.vtp")
        x, y, seen = top_view(pos, rad, dump, float(edges[-1]), spacing_m)
        shares = covered_shares(x, y, seen >= 3, edges)
        out[f"shares_after_{k}"] = shares
        out[f"widths_after_{k}"] = {t: covered_width(shares, edges, t) for t in (0.25, 0.5, 0.75)}
    return out


def main(dirs: list[Path]) -> None:
    for d in dirs:
        c = cover(d)
        e = c["edges_m"]
        print(f"`{d}` (`docs/yu_cover.py`): share of the top view covered by the pellet rings\n")
        print("| r (m) | " + " | ".join(f"{a:.2f}–{b:.2f}" for a, b in zip(e[:-1], e[1:]))
              + " | covered width / R | at shares 0.25 / 0.75 |")
        print("|---|" + "---|" * (len(e) - 1) + "---|---|")
        for k in (3, 4):
            row = " | ".join(f"{s:.2f}" for s in c[f"shares_after_{k}"])
            w = c[f"widths_after_{k}"]
            print(f"| after dump {k} | {row} | {w[0.5]:.2f} (seed 001: {SEED_001[k]:.2f}) "
                  f"| {w[0.25]:.2f} / {w[0.75]:.2f} |")
        print()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main([Path(a) for a in sys.argv[1:]])
