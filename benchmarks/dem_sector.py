"""A settled bed in a periodic 90° sector against the same bed over the full 360°.

Annulus between a frictionless inner cylinder r = 0.02 m (the axis region a periodic
sector must exclude, sector.py) and the wall r = ``--r-out`` with a floor; d = 10 mm beads
of the LAMMPS peer scene (E = 1e7 Pa, Hertz–Mindlin–Tsuji, SDS rolling).  Both beds start
alike (a jittered cubic lattice, a random 70 % of its sites: the sector takes those with
0 ≤ θ < 90°, the full bed all of them; a second full bed from another draw gives the noise
of the statistics) and settle with a viscous damping of 0.01 kg/s for ``--damped`` steps,
then ``--free`` steps without.  Compared: the packing fraction in r ∈ [0.035, r_out − 0.015],
z ∈ [0.01, 0.6·H] (spheres cut by the region, by sampling 2·10⁵ points; in the sector the
±Θ images count, since a sphere across a seam covers points of the sector), the mean
surface height (highest z + R per 1 cm² column, images included, over the columns centred
at the same radii and inside the sector), and the contacts per particle.  Also reported:
the angular momentum about the axis and the vertical momentum of a short frictionless,
elastic, gravity-free run of the sector bed (their drifts across the seam), and the wall
time.

    NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/dem_sector.py [--r-out 0.1] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("NUMBA_CACHE_DIR", str(ROOT / ".numba_cache"))

from charging.dem import ContactRegistry, Cylinder, Engine, Material, PairModel, Particles, Plane  # noqa: E402
from charging.dem.sector import Sector  # noqa: E402

R = 0.005
RHO = 2500.0
R_IN = 0.02


def registry():
    bead = Material("bead", 1.0e7, 0.25, RHO)
    axis = Material("axis", 1.0e7, 0.25, 0.0)
    m = PairModel(normal="hertz", damping="tsuji", tangential="mindlin", rolling="sds", restitution=0.5,
                  friction=0.5, rolling_friction=0.1, k_roll_n_m=1000.0, gamma_roll_n_s_m=0.5)
    slick = PairModel(normal="hertz", damping="tsuji", tangential="none", rolling="none", restitution=0.5)
    return ContactRegistry([bead, axis], pairs={("bead", "bead"): m, ("bead", "axis"): slick,
                                                ("axis", "axis"): slick})


def sites(r_out, height, fill, seed, theta_deg):
    a = 0.0102
    k = np.arange(-int(r_out / a) - 1, int(r_out / a) + 2)
    x, y, z = np.meshgrid(k * a, k * a, np.arange(1, int(height / a) + 1) * a, indexing="ij")
    x, y, z = x.ravel(), y.ravel(), z.ravel()
    r = np.hypot(x, y)
    th = np.mod(np.arctan2(y, x), 2 * np.pi)
    ok = (r >= R_IN + R + 0.0005) & (r <= r_out - R - 0.0005)
    rng = np.random.default_rng(seed)
    ok &= rng.random(ok.shape) < fill          # the same draw for every Θ: the sector's start is
    ok &= th < math.radians(theta_deg)         # the wedge of the full bed's start
    pts = np.column_stack([x[ok], y[ok], z[ok]])
    pts = pts[np.argsort(pts[:, 2], kind="stable")]
    return pts + rng.uniform(-1e-4, 1e-4, pts.shape)


def bed(theta_deg, r_out, height, damped, free, seed):
    pts = sites(r_out, height, 0.7, seed, theta_deg)
    walls = [Plane((0, 0, 0), (0, 0, 1), material="bead"), Cylinder(r_out, material="bead"),
             Cylinder(R_IN, inside=False, material="axis")]
    sec = Sector(theta_deg) if theta_deg < 360 else None
    eng = Engine(Particles.create(pts, R, RHO), registry(), walls, skin_m=0.002, overlap_guard=0.3,
                 viscous_kg_s=0.01, max_impact_speed_m_s=3.0, sector=sec)
    t0 = time.perf_counter()
    eng.run(damped)
    eng.viscous_kg_s = 0.0
    eng.run(free)
    return eng, time.perf_counter() - t0


def statistics(eng, theta_deg, r_out, seed=1):
    p = eng.particles
    x = p.position_m
    top = float(np.percentile(x[:, 2], 99)) + R
    r0, r1, z0, z1 = 0.035, r_out - 0.015, 0.01, 0.6 * top
    # packing fraction by Monte Carlo points in the region (exact sphere–region cuts)
    from scipy.spatial import cKDTree
    rng = np.random.default_rng(seed)
    m = 200000
    rr = np.sqrt(rng.uniform(r0**2, r1**2, m))
    th = rng.uniform(0, math.radians(theta_deg), m)
    pts = np.column_stack([rr * np.cos(th), rr * np.sin(th), rng.uniform(z0, z1, m)])
    xs = x
    if theta_deg < 360:   # the spheres across the seams cover points of the sector too: add the images
        t = math.radians(theta_deg)
        imgs = [x]
        for sgn in (1, -1):
            c, s_ = math.cos(sgn * t), math.sin(sgn * t)
            imgs.append(np.column_stack([c * x[:, 0] - s_ * x[:, 1], s_ * x[:, 0] + c * x[:, 1], x[:, 2]]))
        xs = np.concatenate(imgs)
    inside = cKDTree(xs).query(pts, distance_upper_bound=R)[0] < R
    phi = float(inside.mean())
    # surface: highest z + R per 1 cm × 1 cm column, columns with centre in [r0, r1]
    cell = 0.01
    ij = np.floor(xs[:, :2] / cell).astype(np.int64)
    cols = {}
    for (a, b), z in zip(map(tuple, ij), xs[:, 2] + R):
        cols[(a, b)] = max(cols.get((a, b), -1.0), z)
    lim = math.radians(theta_deg)
    zs = [z for (a, b), z in cols.items() if r0 <= math.hypot((a + 0.5) * cell, (b + 0.5) * cell) <= r1
          and np.mod(math.atan2((b + 0.5) * cell, (a + 0.5) * cell), 2 * math.pi) < lim]
    return dict(n=len(p), packing_fraction=phi, surface_mean_m=float(np.mean(zs)), surface_std_m=float(np.std(zs)),
                contacts_per_particle=2.0 * (eng.contacts() + int(eng.seam.touch.sum())) / len(p))


def conservation(eng, steps=2000):
    """Angular momentum about z and vertical momentum of the sector bed released without gravity,
    friction or damping (only the frictionless axis cylinder, which exerts no torque about z)."""
    p = eng.particles
    reg = registry()
    elastic = PairModel(normal="hertz", damping="none", tangential="none", rolling="none", restitution=1.0)
    reg = ContactRegistry(reg.materials, default=elastic)
    q = Particles.create(p.position_m + np.array([0, 0, 0.0]), R, RHO,
                         velocity_m_s=np.random.default_rng(2).normal(0, 0.05, (len(p), 3)))
    e = Engine(q, reg, [Cylinder(R_IN, inside=False, material="axis")], skin_m=0.002, gravity_m_s2=(0, 0, 0),
               sector=eng.sector, overlap_guard=0.3)

    def moments():
        pp = e.particles
        x, v = pp.position_m, pp.velocity_m_s
        lz = np.sum(pp.mass_kg * (x[:, 0] * v[:, 1] - x[:, 1] * v[:, 0]))
        lz += np.sum(pp.inertia_kg_m2 * pp.omega_rad_s[:, 2])
        return float(lz), float(np.sum(pp.mass_kg * pp.velocity_m_s[:, 2])), float(pp.mass_kg.sum())

    l0, pz0, m0 = moments()
    seam0 = e.sector.wraps
    e.run(steps)
    l1, pz1, m1 = moments()
    scale = float(np.sum(e.particles.mass_kg * np.hypot(e.particles.position_m[:, 0], e.particles.position_m[:, 1])
                         * np.linalg.norm(e.particles.velocity_m_s, axis=1)))
    return dict(lz_rel_drift=abs(l1 - l0) / scale, pz_drift=abs(pz1 - pz0),
                pz_scale=float(np.sum(e.particles.mass_kg * np.abs(e.particles.velocity_m_s[:, 2]))),
                mass_change_kg=m1 - m0, wraps=e.sector.wraps - seam0, seam_contacts=int(e.seam.touch.sum()))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--r-out", type=float, default=0.1)
    ap.add_argument("--height", type=float, default=0.15)
    ap.add_argument("--damped", type=int, default=10000)
    ap.add_argument("--free", type=int, default=3000)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    out = {}
    for th, seed in ((90.0, 11), (360.0, 11), (360.0, 12)):
        eng, wall = bed(th, a.r_out, a.height, a.damped, a.free, seed)
        st = statistics(eng, th, a.r_out)
        st["wall_s"] = wall
        if th < 360:
            st["wraps"] = eng.sector.wraps
            st["seam_entries"] = len(eng.seam.i)
            st["conservation"] = conservation(eng)
        out[f"{int(th)}" + ("" if seed == 11 else "_seed12")] = st
        print(f"{th}: {st}", file=sys.stderr, flush=True)
    out["packing_fraction_diff"] = out["90"]["packing_fraction"] - out["360"]["packing_fraction"]
    out["surface_mean_diff_m"] = out["90"]["surface_mean_m"] - out["360"]["surface_mean_m"]
    # what the difference in particle count alone makes (height ∝ particles per unit area)
    out["surface_diff_from_count_m"] = out["360"]["surface_mean_m"] * (4 * out["90"]["n"] / out["360"]["n"] - 1)
    out["noise_packing_fraction_360_seeds"] = out["360_seed12"]["packing_fraction"] - out["360"]["packing_fraction"]
    out["noise_surface_mean_360_seeds_m"] = out["360_seed12"]["surface_mean_m"] - out["360"]["surface_mean_m"]
    print(json.dumps(out, indent=1) if a.json else out)


if __name__ == "__main__":
    main()
