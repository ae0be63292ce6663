"""Single contacts, bfsim against LAMMPS: which parts of the contact law agree.

The chaotic heap of benchmarks/pile_peer.py cannot tell a law difference from chance; one
contact can.  Three collisions of d = 10 mm spheres (the pile's material and contact model,
Δt = T_Rayleigh/10) are run in both codes from the same state:

* ``pair head-on``: two free spheres at ±0.25 m/s (e = 0.5 should come back);
* ``wall head-on``: a sphere onto the floor plane at 0.5 m/s;
* ``oblique``: a spinning sphere (ω_y = 5 rad/s) at 0.5 m/s grazing a fixed one (sliding
  friction, rolling resistance).

each with three contact models (normal only; + Mindlin; + Mindlin + SDS), and the
restitution / final velocity and spin are printed side by side.  LAMMPS runs
``benchmarks/peers/contact.in`` with ``damping coeff_restitution`` (bfsim's dashpot) or, with
``--lammps-damping tsuji``, model_granular.lmp's ``damping tsuji``.

    python benchmarks/contact_peer.py [--lammps-damping coeff_restitution|tsuji] [--json]

Measured results and their reading: docs/validation.md.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("NUMBA_CACHE_DIR", str(ROOT / ".numba_cache"))

D_M, RHO = 0.01, 2500.0
LAMMPS_TANG = {"none": "linear_nohistory 0.0 0.0", "mindlin": "mindlin NULL 0.9258200997725514 0.5"}
LAMMPS_ROLL = {"none": "", "sds": "rolling sds 1000.0 0.5 0.1"}
MODELS = (("none", "none"), ("mindlin", "none"), ("mindlin", "sds"))

# name: (positions, velocities, spins, types (1 free, 2 fixed), gravity, steps, floor)
SCENES = {
    "pair head-on": ([[-0.0055, 0, 0.1], [0.0055, 0, 0.1]], [[0.25, 0, 0], [-0.25, 0, 0]], [[0, 0, 0]] * 2,
                     [1, 1], 0.0, 600, 0),
    "wall head-on": ([[0, 0, 0.006]], [[0, 0, -0.5]], [[0, 0, 0]], [1], 0.0, 600, 1),
    "oblique": ([[-0.011, 0, 0.103], [0, 0, 0.1]], [[0.5, 0, 0], [0, 0, 0]], [[0, 5.0, 0], [0, 0, 0]], [1, 2],
                0.0, 600, 0),
}


def registry(tang: str, roll: str):
    from charging.dem.registry import ContactRegistry, Material, PairModel

    return ContactRegistry([Material("bead", 1e7, 0.25, RHO)], default=PairModel(
        normal="hertz", damping="tsuji", tangential=tang, rolling=roll, restitution=0.5, friction=0.5,
        rolling_friction=0.1, k_roll_n_m=1000.0, gamma_roll_n_s_m=0.5))


def run_bfsim(scene, tang, roll) -> np.ndarray:
    from charging.dem.engine import Engine
    from charging.dem.particles import Particles
    from charging.dem.scenes import peer_dt_s
    from charging.dem.walls import Plane

    pos, vel, omg, types, g, steps, floor = scene
    p = Particles.create(pos, 0.5 * D_M, RHO, velocity_m_s=vel, omega_rad_s=omg,
                         frozen=(np.asarray(types) == 2).astype(np.uint8))
    walls = [Plane((0, 0, 0), (0, 0, 1), material="bead")] if floor else []
    eng = Engine(p, registry(tang, roll), walls, dt_s=peer_dt_s(), gravity_m_s2=(0, 0, -g), skin_m=0.002)
    eng.run(steps)
    q = eng.particles
    free = q.by_pid("frozen") == 0
    return np.column_stack([q.by_pid("position_m"), q.by_pid("velocity_m_s"), q.by_pid("omega_rad_s")])[free]


def run_lammps(scene, tang, roll, damping, work: Path) -> np.ndarray:
    from pile_peer import lammps_binary

    pos, vel, omg, types, g, steps, floor = scene
    lines = ["bfsim contact_peer", "", f"{len(pos)} atoms", "2 atom types", "", "-0.5 0.5 xlo xhi",
             "-0.5 0.5 ylo yhi", "-0.001 0.5 zlo zhi", "", "Atoms # sphere", ""]
    lines += [f"{k + 1} {t} {D_M!r} {RHO!r} {float(x)!r} {float(y)!r} {float(z)!r}"
              for k, ((x, y, z), t) in enumerate(zip(pos, types))]
    lines += ["", "Velocities", ""]
    lines += [f"{k + 1} " + " ".join(repr(float(c)) for c in (*v, *w)) for k, (v, w) in enumerate(zip(vel, omg))]
    (work / "contact.data").write_text("\n".join(lines) + "\n")
    lmp, env = lammps_binary()
    args = [str(lmp), "-in", str(ROOT / "benchmarks" / "peers" / "contact.in"), "-log", "contact.log",
            "-var", "g", repr(g), "-var", "nsteps", str(steps), "-var", "floor", str(floor),
            "-var", "damping", damping, "-var", "tang", LAMMPS_TANG[tang], "-var", "roll", LAMMPS_ROLL[roll]]
    subprocess.run(args, cwd=work, env=env, check=True, stdout=subprocess.DEVNULL)
    text = (work / "contact.dump").read_text().splitlines()
    k = next(i for i, ln in enumerate(text) if ln.startswith("ITEM: ATOMS"))
    return np.loadtxt(text[k + 1:], ndmin=2)[:, 1:]


def summary(name: str, state: np.ndarray) -> dict:
    """The figures that matter: restitution of the head-on ones; v and ω_y of the oblique one."""
    if name == "pair head-on":
        return {"restitution": float(state[1, 3] - state[0, 3]) / 0.5}
    if name == "wall head-on":
        return {"restitution": float(state[0, 5]) / 0.5}
    return {"vx_m_s": float(state[0, 3]), "vz_m_s": float(state[0, 5]), "omega_y_rad_s": float(state[0, 7])}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--lammps-damping", choices=("coeff_restitution", "tsuji"), default="coeff_restitution")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT / "benchmarks"))
    rows = []
    with tempfile.TemporaryDirectory(prefix="bfsim_contact_peer_") as tmp:
        for name, scene in SCENES.items():
            for tang, roll in MODELS:
                a = summary(name, run_bfsim(scene, tang, roll))
                b = summary(name, run_lammps(scene, tang, roll, args.lammps_damping, Path(tmp)))
                rows.append({"scene": name, "tangential": tang, "rolling": roll, "bfsim": a, "lammps": b})
    if args.json:
        print(json.dumps({"lammps_damping": args.lammps_damping, "rows": rows}))
        return 0
    print(f"LAMMPS damping {args.lammps_damping}")
    for r in rows:
        figs = "; ".join(f"{k} bfsim {r['bfsim'][k]:.4f} LAMMPS {r['lammps'][k]:.4f}" for k in r["bfsim"])
        print(f"{r['scene']:13s} {r['tangential']:8s} {r['rolling']:5s} {figs}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
