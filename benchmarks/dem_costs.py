"""Cost and accuracy of freezing: a settled bed with a stream on top, freezing on vs off.

The bed: the LAMMPS peer scene (charging/dem/scenes.py: d = 10 mm beads, E = 1e7 Pa, Hertz–
Mindlin–Tsuji, SDS rolling, cylinder R = 0.15 m) with ``--n`` particles, settled with our
engine (damped, then free).  The stream: every ``--every`` steps a cluster of ``--batch``
particles (one flat 2×2 layer, no overlaps) is inserted above the bed at r = 0.07 m with
3 m/s downward, for ``--steps`` steps.  The same stream runs twice from the same settled
state, without and with freezing (speed 0.02 m/s, rest 0.02 s, depth 4 d, checks every
100 steps).  Reported: wall and CPU time (process time: less sensitive to the other jobs
of a shared machine) and particle-steps per second of the stream phase, time per
simulated second, the number of neighbour-list rebuilds, the frozen fraction, and the difference of the final surface
height maps (columns of 2 cm: mean and largest |Δz| over the columns of the bed), set
against the difference between two runs without freezing whose beds differ by 1e-9 m
(the flow is chaotic: that difference is the noise floor of any comparison).  Last, the
CPU time per particle-step of the bed at rest with its lowest 0, 50, 75, 90 % frozen.

    NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/dem_costs.py [--n 6000] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("NUMBA_CACHE_DIR", str(ROOT / ".numba_cache"))


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def settled(n: int, cache: Path):
    from charging.dem.scenes import peer_bed_engine

    if cache.exists():
        d = np.load(cache)
        return peer_bed_engine(d["position_m"], d["velocity_m_s"], d["omega_rad_s"])
    eng = peer_bed_engine(viscous_kg_s=0.01, n=n)
    eng.run(12000)
    eng.viscous_kg_s = 0.0
    eng.run(3000)
    p = eng.particles
    np.savez(cache, position_m=p.by_pid("position_m"), velocity_m_s=p.by_pid("velocity_m_s"),
             omega_rad_s=p.by_pid("omega_rad_s"))
    return eng


def stream_cluster(k: int, z_m: float, batch: int):
    from charging.dem import Particles

    a = 0.0115   # one flat layer of a square lattice; a layer falls 12.8 mm per 100 steps at 3 m/s
    side = int(np.ceil(batch ** 0.5))
    g = np.stack(np.meshgrid(np.arange(side), np.arange(side), [0], indexing="ij"), -1).reshape(-1, 3)[:batch]
    pos = (g - np.array([(side - 1) / 2, (side - 1) / 2, 0.0])) * a + np.array([0.07, 0.0, z_m])
    pos = pos + 1e-4 * np.sin(np.arange(batch * 3).reshape(-1, 3) + k)   # deterministic jitter
    return Particles.create(pos, 0.005, 2500.0, velocity_m_s=(0.0, 0.0, -3.0))


def surface_map(p, cell=0.02, lim=0.15):
    edges = np.arange(-lim, lim + 1e-12, cell)
    ix = np.clip(np.searchsorted(edges, p.position_m[:, 0]) - 1, 0, len(edges) - 2)
    iy = np.clip(np.searchsorted(edges, p.position_m[:, 1]) - 1, 0, len(edges) - 2)
    top = np.full((len(edges) - 1, len(edges) - 1), -np.inf)
    np.maximum.at(top, (ix, iy), p.position_m[:, 2] + p.radius_m)
    return top


def run_stream(eng, freeze: bool, steps: int, every: int, batch: int, z_in: float):
    from charging.dem.freeze import Freezer

    fr = Freezer(speed_m_s=0.02, rest_s=0.02, depth_m=0.04) if freeze else None
    check = 100
    psteps = 0
    rb0 = eng.rebuilds
    t0 = time.perf_counter()
    c0 = time.process_time()
    for s in range(0, steps, check):
        if s % every == 0:
            new = stream_cluster(s // every, z_in, batch)
            d = np.linalg.norm(eng.particles.position_m[None, :, :] - new.position_m[:, None, :], axis=2)
            free = d.min(axis=1) > 0.011          # skip a site a rebounding particle occupies
            if free.any():
                eng.add_particles(new.subset(free))
        eng.run(check)
        psteps += check * len(eng.particles)
        if fr is not None:
            fr.update(eng, check * eng.dt_s)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    p = eng.particles
    return dict(wall_s=wall, cpu_s=cpu, particle_steps_per_cpu_s=psteps / cpu, cpu_s_per_sim_s=cpu / (steps * eng.dt_s),
                particle_steps_per_s=psteps / wall, wall_s_per_sim_s=wall / (steps * eng.dt_s),
                rebuilds=eng.rebuilds - rb0,
                frozen_fraction=float(p.frozen.mean()), n_final=len(p),
                frozen_total=fr.frozen_total if fr else 0, woken_total=fr.woken_total if fr else 0), p


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=6000)
    ap.add_argument("--steps", type=int, default=6000)
    ap.add_argument("--every", type=int, default=100)
    ap.add_argument("--batch", type=int, default=4)
    ap.add_argument("--scan-steps", type=int, default=1000)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--bed", type=Path, default=Path("/tmp/bfsim_costs_bed.npz"))
    a = ap.parse_args()
    t = time.perf_counter()
    base = settled(a.n, a.bed)
    log(f"settled bed of {len(base.particles)} in {time.perf_counter() - t:.1f} s")
    p0 = base.particles
    z_in = float(np.percentile(p0.position_m[:, 2], 99)) + 0.15
    out = {}
    maps = {}
    from charging.dem.scenes import peer_bed_engine

    # the third run repeats "off" from a bed moved by 1e-9 m: the chaos of the granular flow
    # itself, against which the difference made by freezing is to be judged
    runs = (("freeze_off", False, 0.0), ("freeze_on", True, 0.0), ("freeze_off_perturbed", False, 1e-9))
    for key, freeze, shift in runs:
        x0 = p0.by_pid("position_m") + shift * np.sin(np.arange(3 * len(p0))).reshape(-1, 3)
        eng = peer_bed_engine(x0, p0.by_pid("velocity_m_s"), p0.by_pid("omega_rad_s"))
        eng.run(10)   # numba load outside the timing
        r, p = run_stream(eng, freeze, a.steps, a.every, a.batch, z_in)
        out[key] = r
        maps[key] = surface_map(p)
        log(f"{key}: {r}")
    for name, other in (("freezing", "freeze_on"), ("perturbation", "freeze_off_perturbed")):
        m0, m1 = maps["freeze_off"], maps[other]
        ok = np.isfinite(m0) & np.isfinite(m1)
        dz = np.abs(m1 - m0)[ok]
        out[f"surface_abs_diff_mean_m_{name}"] = float(dz.mean())
        out[f"surface_abs_diff_max_m_{name}"] = float(dz.max())
    out["speedup_wall"] = out["freeze_off"]["wall_s"] / out["freeze_on"]["wall_s"]
    out["speedup_cpu"] = out["freeze_off"]["cpu_s"] / out["freeze_on"]["cpu_s"]
    # the step cost against the frozen fraction, on the bed at rest (no stream, no rebuilds)
    scan = []
    for frac in (0.0, 0.5, 0.75, 0.9):
        eng = peer_bed_engine(p0.by_pid("position_m"), p0.by_pid("velocity_m_s"), p0.by_pid("omega_rad_s"))
        if frac > 0:
            eng.freeze(eng.particles.position_m[:, 2] <= np.quantile(eng.particles.position_m[:, 2], frac))
        eng.run(10)
        c0 = time.process_time()
        eng.run(a.scan_steps)
        cpu = time.process_time() - c0
        scan.append(dict(frozen_fraction=float(eng.particles.frozen.mean()),
                         us_per_particle_step=1e6 * cpu / (a.scan_steps * len(eng.particles)),
                         list_entries_per_particle=len(eng.nlist.partner) / len(eng.particles)))
        log(f"scan: {scan[-1]}")
    out["scan_at_rest"] = scan
    out["scene"] = dict(n_bed=len(p0), steps=a.steps, dt_s=base.dt_s, every=a.every, batch=a.batch)
    print(json.dumps(out, indent=1) if a.json else out)


if __name__ == "__main__":
    main()
