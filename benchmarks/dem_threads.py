"""What `bfsim run --threads N` gains on a delivery scene: wall time of the same window of
simulated time on 1 and on N threads, from the same checkpoint, in the same call.

The scene is run on one thread to ``--from-s`` simulated seconds (where the chute and the
stream hold their working load) and stopped at a checkpoint; the window ``--from-s`` ..
``--from-s + --window-s`` is then run from a copy of that checkpoint ``--repeats`` times on
each thread count, alternating (1, N, 1, N, ...) so that a change of the machine's load hits
both alike.  Reported: the wall and CPU seconds of each window, the particle-steps per second
(the particles alive at the window's start times its steps: the engine's work, near enough over
a short window), the median ratio of the wall times, and whether the windows' records and
summaries are the same bits (they must be: charging/dem/threads.py).  Numba compilation is
kept out: every kernel is compiled by the setup run and a warm-up window on N threads.

    NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/dem_threads.py \\
        [--case cases/tata/cg2/tata-d1-rockbox.toml] [--threads 2] [--from-s 10] [--window-s 2] [--repeats 2]
        [--base CHECKPOINT_FOLDER] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("NUMBA_CACHE_DIR", str(ROOT / ".numba_cache"))

from cases.lab_schema import load_lab_case  # noqa: E402
from charging.dem import delivery_restart as rs  # noqa: E402
from charging.dem import threads as dem_threads  # noqa: E402
from charging.dem.delivery import run_delivery  # noqa: E402


def _state_of(ckpt: Path) -> dict:
    """The arrays of a checkpoint that the run's bits show in: every particle array and the plane's records."""
    out = {}
    with h5py.File(ckpt / "engine.h5", "r") as f:
        for name in f["particles"]:
            out["particles/" + name] = f["particles"][name][()]
    with h5py.File(ckpt / "scene.h5", "r") as f:
        for name in f["plane"]:
            out["plane/" + name] = f["plane"][name][()]
    return out


def window(case, base: Path, work: Path, threads: int, stop_s: float) -> dict:
    """Run from a copy of the checkpoint in ``base`` to ``stop_s`` on ``threads`` threads."""
    if work.exists():
        shutil.rmtree(work)
    shutil.copytree(base, work)
    dem_threads.configure(threads)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        run_delivery(case, checkpoint_dir=work, resume=True, stop_at_s=stop_s)
    except rs.DeliveryStopped as stop:
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return dict(threads=threads, wall_s=wall, cpu_s=cpu, stopped_at_s=stop.time_s, state=_state_of(stop.path))
    raise RuntimeError(f"the scene ended before {stop_s} s; choose an earlier --from-s")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", default=str(ROOT / "cases" / "tata" / "cg2" / "tata-d1-rockbox.toml"))
    ap.add_argument("--threads", type=int, default=min(2, dem_threads.available()))
    ap.add_argument("--from-s", type=float, default=10.0)
    ap.add_argument("--window-s", type=float, default=2.0)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--base", help="start from the newest checkpoint in this folder (a run of --case, e.g. "
                                   "results/tata-cg1/.tata-d1-rockbox.checkpoints; copied, not changed) "
                                   "instead of running to --from-s")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    case = load_lab_case(a.case)
    tmp = Path(tempfile.mkdtemp(prefix="bfsim-threads-"))
    try:
        base = tmp / "base"
        dem_threads.configure(1)
        t0 = time.perf_counter()
        if a.base:
            cp = rs.latest(Path(a.base))
            if cp is None:
                raise SystemExit(f"{a.base}: no checkpoint")
            shutil.copytree(cp, base / cp.name)
            with h5py.File(cp / "engine.h5", "r") as f:
                start_s = float(f.attrs["time_s"])
        else:
            try:
                run_delivery(case, checkpoint_dir=base, stop_at_s=a.from_s)
                raise RuntimeError(f"the scene ended before {a.from_s} s")
            except rs.DeliveryStopped as stop:
                start_s = stop.time_s
        setup_s = time.perf_counter() - t0
        with h5py.File(rs.latest(base) / "engine.h5", "r") as f:
            alive = int(len(f["particles"]["position_m"]))
        stop_s = start_s + a.window_s
        window(case, base, tmp / "warm", a.threads, start_s + 0.01)   # compile the prange kernels
        runs = []
        for _ in range(a.repeats):
            for n in (1, a.threads):
                runs.append(window(case, base, tmp / f"w{len(runs)}", n, stop_s))
        ref = runs[0]
        same = all(r["stopped_at_s"] == ref["stopped_at_s"] and r["state"].keys() == ref["state"].keys()
                   and all(np.array_equal(r["state"][k], ref["state"][k]) for k in ref["state"]) for r in runs)
        dt = float(case.run.dt_s) if case.run.dt_s else None
        w1 = [r["wall_s"] for r in runs if r["threads"] == 1]
        wn = [r["wall_s"] for r in runs if r["threads"] == a.threads]
        steps = round((ref["stopped_at_s"] - start_s) / dt) if dt else None
        out = dict(case=a.case, threads=a.threads, cores=os.cpu_count(), start_s=start_s,
                   window_s=ref["stopped_at_s"] - start_s, particles_at_start=alive, setup_wall_s=setup_s,
                   runs=[{k: r[k] for k in ("threads", "wall_s", "cpu_s")} for r in runs],
                   wall_1_s=w1, wall_n_s=wn, speedup_median=float(np.median(w1) / np.median(wn)),
                   particle_steps_per_s_1=(alive * steps / float(np.median(w1))) if steps else None,
                   particle_steps_per_s_n=(alive * steps / float(np.median(wn))) if steps else None,
                   same_bits=bool(same))
        if a.json:
            print(json.dumps(out, indent=1))
        else:
            print(f"{Path(a.case).name}: window {out['window_s']:.2f} s from t = {start_s:.2f} s, "
                  f"{alive} particles at its start")
            for r in out["runs"]:
                print(f"  {r['threads']} thread(s): wall {r['wall_s']:.1f} s, cpu {r['cpu_s']:.1f} s")
            print(f"  speed-up on {a.threads} threads (median wall): {out['speedup_median']:.2f}x; "
                  f"same bits: {same}")
        return 0 if same else 1
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
