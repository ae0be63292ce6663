"""Angle of repose, bfsim against LAMMPS, on the same pile scene (docs/validation.md).

The scene is the lab case ``cases/lab/pile.toml`` (charging/dem/lab.py): a column settled
inside a cylinder on a rough base of frozen spheres, the cylinder removed, the heap
measured.  This script

1. builds bfsim's start (column and base positions from the case's seed) and writes it as a
   LAMMPS data file (``pile.data``: same ids, diameters, densities, positions);
2. runs bfsim (``lab.run_pile``, serial kernels, one thread);
3. runs LAMMPS on ``benchmarks/peers/pile.in`` with every parameter passed from the case
   (Δt, E, ν, e, μ, μ_r, k_r, γ_r, R_c, skin, steps), ``damping coeff_restitution`` (which
   is bfsim's normal dashpot; LAMMPS's ``damping tsuji`` is weaker: e = 0.61 for 0.5, see
   docs/validation.md; ``--lammps-damping tsuji`` runs it) and the tangential dashpot
   factor that makes LAMMPS's η_t = xgammat·η_n equal to bfsim's Tsuji tangential form;
4. measures both final states with the one function ``lab.measure_pile``
   (``repose.repose_angle``) and prints both angles and their difference.

    python benchmarks/pile_peer.py [CASE] [--seeds N] [--seed-offset K] [--json] [--workdir DIR]
                                   [--remeasure]
                                   [--lammps-damping coeff_restitution|tsuji]

``--seeds N`` repeats the comparison for seeds s+K, s+K+1, … (s the case's seed, K
``--seed-offset``, default 0) and reports
each pair, the means and the seed-to-seed standard deviations.  ``--remeasure`` runs
nothing and measures the final positions saved under ``--workdir`` again (after a change
of the case's measurement keys).  LAMMPS is PyPI ``lammps[mpi]==2025.7.22.4.0`` in /tmp/peers/venv
(override with $VENV), installed if missing as benchmarks/dem_throughput.py does.
Requirement: |θ_bfsim − θ_LAMMPS| ≤ 2° for the mean over the seeds (exit status 1 if not);
one heap's angle scatters by about ±2° with the seed in either code, so every seed's
difference is reported as well (``every_seed_within``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("NUMBA_CACHE_DIR", str(ROOT / ".numba_cache"))

PILE_IN = ROOT / "benchmarks" / "peers" / "pile.in"
LAMMPS_PIN = "lammps[mpi]==2025.7.22.4.0"
TOLERANCE_DEG = 2.0


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def write_data(path: Path, column_m: np.ndarray, base_m: np.ndarray, diameter_m: float, density_kg_m3: float,
               margin_m: float = 0.3) -> None:
    """LAMMPS data file (atom_style sphere): column = type 1, ids 1..N; base = type 2, ids N+1..N+B."""
    allp = np.concatenate([column_m, base_m])
    rxy = float(np.abs(allp[:, :2]).max()) + margin_m
    lines = ["bfsim pile scene (benchmarks/pile_peer.py)", "", f"{len(allp)} atoms", "2 atom types", "",
             f"{-rxy:.6f} {rxy:.6f} xlo xhi", f"{-rxy:.6f} {rxy:.6f} ylo yhi",
             f"-0.001 {float(allp[:, 2].max()) + 0.1:.6f} zlo zhi", "", "Atoms # sphere", ""]
    for k, (x, y, z) in enumerate(allp.tolist()):   # repr of a Python float: exact round trip
        t = 1 if k < len(column_m) else 2
        lines.append(f"{k + 1} {t} {float(diameter_m)!r} {float(density_kg_m3)!r} {x!r} {y!r} {z!r}")
    path.write_text("\n".join(lines) + "\n")


def read_dump(path: Path) -> np.ndarray:
    """Positions [N, 3] of a write_dump 'id type x y z radius' file, sorted by id."""
    text = path.read_text().splitlines()
    k = next(i for i, ln in enumerate(text) if ln.startswith("ITEM: ATOMS"))
    cols = text[k].split()[2:]
    a = np.loadtxt(text[k + 1:], ndmin=2)
    a = a[np.argsort(a[:, cols.index("id")])]
    return a[:, [cols.index("x"), cols.index("y"), cols.index("z")]]


def lammps_vars(case, damping: str = "coeff_restitution") -> dict:
    """-var values of pile.in from the case (the same numbers bfsim uses)."""
    from charging.dem import lab
    from charging.dem.registry import P_KN, P_KT

    m, c, p = case.material, case.contact, case.pile
    reg = lab.registry_of(case)
    # bfsim: eta_t = c_n*td*sqrt(S_t m*), eta_n = c_n*sqrt(S_n m*); S_t/S_n = 8G*a/(2E*a) = 4G*/E*
    xgammat = c.tangential_damping * math.sqrt(4.0 * reg.params[0, 0, P_KT] / reg.params[0, 0, P_KN])
    return {"dt": repr(lab.dt_of(case)), "E": repr(m.youngs_modulus_pa), "nu": repr(m.poisson_ratio),
            "e": repr(c.restitution), "mu": repr(c.friction), "muroll": repr(c.rolling_friction),
            "kroll": repr(c.k_roll_n_m), "groll": repr(c.gamma_roll_n_s_m), "xgammat": repr(xgammat),
            "Rc": repr(p.column_radius_m), "skin": repr(case.run.skin_m), "nsettle": str(p.settle_steps),
            "ncollapse": str(p.collapse_steps), "damping": damping}


def check_peer_model(case) -> None:
    """pile.in's model is Hertz/material + Tsuji + Mindlin + SDS: refuse a case with other keywords."""
    c = case.contact
    want = ("hertz", "tsuji", "mindlin", "sds")
    got = (c.normal, c.damping, c.tangential, c.rolling)
    if got != want or case.run.skin_m <= 0.0:
        raise SystemExit(f"pile.in covers contact {want} with run.skin_m > 0; the case has {got}, "
                         f"skin {case.run.skin_m}")


def lammps_binary() -> tuple[Path, dict]:
    venv = Path(os.environ.get("VENV", "/tmp/peers/venv"))
    lmp = venv / "bin" / "lmp"
    if not lmp.exists():
        log(f"installing {LAMMPS_PIN} into {venv} (minutes) ...")
        subprocess.run(["python3", "-m", "venv", str(venv)], check=True)
        subprocess.run([str(venv / "bin" / "pip"), "install", "-q", LAMMPS_PIN], check=True)
    env = dict(os.environ, LD_LIBRARY_PATH=f"{venv / 'lib'}:{os.environ.get('LD_LIBRARY_PATH', '')}",
               OMP_NUM_THREADS="1")
    return lmp, env


def run_lammps(case, column_m, base_m, work: Path, damping: str) -> dict:
    lmp, env = lammps_binary()
    work.mkdir(parents=True, exist_ok=True)
    shutil.copy(PILE_IN, work / "pile.in")
    m = case.material
    write_data(work / "pile.data", column_m, base_m, m.diameter_m, m.density_kg_m3)
    args = [str(lmp), "-in", "pile.in", "-log", "pile.log", "-var", "data", "pile.data", "-var", "dump",
            "pile_final.dump"]
    for k, v in lammps_vars(case, damping).items():
        args += ["-var", k, v]
    t0 = time.perf_counter()
    with open(work / "pile.out", "w") as fout:
        rc = subprocess.run(args, cwd=work, env=env, stdout=fout, stderr=subprocess.STDOUT).returncode
    if rc != 0:
        raise SystemExit(f"LAMMPS failed (exit {rc}); see {work / 'pile.out'}:\n"
                         + "\n".join((work / "pile.out").read_text().splitlines()[-8:]))
    wall = time.perf_counter() - t0
    text = (work / "pile.log").read_text()
    loops = [float(t) for t in re.findall(r"Loop time of ([\d.eE+-]+) on", text)]
    pos = read_dump(work / "pile_final.dump")
    return {"position_m": pos, "wall_s": wall, "loop_s": sum(loops), "particles_left": len(pos),
            "log": str(work / "pile.log")}


def compare(case, work: Path, damping: str = "coeff_restitution") -> dict:
    from charging.dem import lab

    column, base = lab.pile_start(case)
    log(f"seed {case.scene.seed}: {len(column)} column + {len(base)} base spheres, "
        f"{case.pile.settle_steps} + {case.pile.collapse_steps} steps, dt {lab.dt_of(case):.4g} s")
    log("  bfsim ...")
    ours = lab.run_pile(case)
    log(f"  bfsim: {ours['measure']['angle_deg']:.2f} deg in {ours['wall_s']:.1f} s; LAMMPS ...")
    peer = run_lammps(case, column, base, work, damping)
    m_peer = lab.measure_pile(case, peer["position_m"])
    log(f"  LAMMPS: {m_peer['angle_deg']:.2f} deg in {peer['wall_s']:.1f} s")
    np.savez(work / "final_positions.npz", bfsim=ours["position_m"], lammps=peer["position_m"])
    from charging.dem.repose import plot_profile

    plot_profile(work / "heap_profiles.png", {"bfsim": ours["measure"], "LAMMPS": m_peer},
                 title=f"{case.scene.name}, seed {case.scene.seed}: bfsim {ours['measure']['angle_deg']:.2f}°, "
                       f"LAMMPS {m_peer['angle_deg']:.2f}°")
    a, b = ours["measure"]["angle_deg"], m_peer["angle_deg"]
    return {"seed": case.scene.seed, "bfsim_angle_deg": a, "lammps_angle_deg": b, "difference_deg": a - b,
            "bfsim_heap_height_m": ours["measure"]["heap_height_m"], "lammps_heap_height_m": m_peer["heap_height_m"],
            "bfsim_fit_rms_m": ours["measure"]["rms_m"], "lammps_fit_rms_m": m_peer["rms_m"],
            "bfsim_wall_s": ours["wall_s"], "lammps_wall_s": peer["wall_s"], "lammps_loop_s": peer["loop_s"],
            "lammps_particles_in_box": peer["particles_left"], "particles": len(column), "base_particles": len(base),
            "lammps_damping": damping, "workdir": str(work)}


def remeasure(case, root: Path) -> list[dict]:
    """Measure the final positions saved by earlier runs (root/seed*/final_positions.npz) again,
    with the case's current measurement keys (both codes are deterministic: a rerun would
    give the same positions)."""
    from charging.dem import lab

    runs = []
    for f in sorted(root.glob("seed*/final_positions.npz")):
        d = np.load(f)
        a, b = (lab.measure_pile(case, d[k])["angle_deg"] for k in ("bfsim", "lammps"))
        runs.append({"seed": int(f.parent.name[4:]), "bfsim_angle_deg": a, "lammps_angle_deg": b,
                     "difference_deg": a - b, "workdir": str(f.parent)})
    if not runs:
        raise SystemExit(f"{root}: no seed*/final_positions.npz to measure")
    return runs


def main(argv=None) -> int:
    from cases.lab_schema import load_lab_case

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case", nargs="?", default=str(ROOT / "cases" / "lab" / "pile.toml"))
    ap.add_argument("--seeds", type=int, default=1, help="seeds s, s+1, ... (s from the case)")
    ap.add_argument("--seed-offset", type=int, default=0, help="start at seed s + this")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--workdir", type=Path, default=Path("/tmp/bfsim_pile_peer"), help="LAMMPS work folder")
    ap.add_argument("--remeasure", action="store_true",
                    help="run nothing: measure the final positions saved under --workdir again")
    ap.add_argument("--lammps-damping", choices=("coeff_restitution", "tsuji"), default="coeff_restitution",
                    help="LAMMPS normal damping: coeff_restitution = bfsim's law (default); tsuji = model_granular.lmp's")
    args = ap.parse_args(argv)
    case = load_lab_case(args.case)
    if case.scene.kind != "pile":
        raise SystemExit(f"{args.case}: scene kind {case.scene.kind!r}, not 'pile'")
    check_peer_model(case)
    runs = remeasure(case, args.workdir) if args.remeasure else []
    for k in range(0 if args.remeasure else args.seeds):
        ck = dataclasses.replace(case, scene=dataclasses.replace(case.scene, seed=case.scene.seed + args.seed_offset + k))
        runs.append(compare(ck, args.workdir / f"seed{ck.scene.seed}", args.lammps_damping))
    res = {"case": args.case, "tolerance_deg": TOLERANCE_DEG, "lammps_damping": args.lammps_damping, "runs": runs,
           "bfsim_mean_deg": float(np.mean([r["bfsim_angle_deg"] for r in runs])),
           "lammps_mean_deg": float(np.mean([r["lammps_angle_deg"] for r in runs]))}
    res["mean_difference_deg"] = res["bfsim_mean_deg"] - res["lammps_mean_deg"]
    if len(runs) > 1:
        sd = [float(np.std([r[k] for r in runs], ddof=1)) for k in ("bfsim_angle_deg", "lammps_angle_deg")]
        res["bfsim_sd_deg"], res["lammps_sd_deg"] = sd
    # one heap of 4000 spheres scatters by about ±2° from seed to seed in either code, so the
    # requirement is judged on the mean over the seeds; every seed's difference is listed too
    res["agree"] = bool(abs(res["mean_difference_deg"]) <= TOLERANCE_DEG)
    res["every_seed_within"] = bool(all(abs(r["difference_deg"]) <= TOLERANCE_DEG for r in runs))
    if args.json:
        print(json.dumps(res))
    else:
        for r in runs:
            t = lambda k: f" ({r[k]:.0f} s)" if k in r else ""  # noqa: E731
            print(f"seed {r['seed']}: bfsim {r['bfsim_angle_deg']:.2f} deg{t('bfsim_wall_s')}, "
                  f"LAMMPS {r['lammps_angle_deg']:.2f} deg{t('lammps_wall_s')}, "
                  f"difference {r['difference_deg']:+.2f} deg")
        if len(runs) > 1:
            print(f"mean: bfsim {res['bfsim_mean_deg']:.2f} deg, LAMMPS {res['lammps_mean_deg']:.2f} deg, "
                  f"difference {res['mean_difference_deg']:+.2f} deg")
        print(f"agreement of the mean within {TOLERANCE_DEG:g} deg: {'yes' if res['agree'] else 'NO'}; "
              f"every seed within: {'yes' if res['every_seed_within'] else 'no'}")
    return 0 if res["agree"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
