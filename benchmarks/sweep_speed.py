"""Sweep throughput: profile-model points (10 cycles with gas each) per minute on local workers.

    FIPY_SOLVERS=scipy .venv/bin/python benchmarks/sweep_speed.py [SWEEP] [--workers 2] [--repeat 1] [--json]
    FIPY_SOLVERS=scipy .venv/bin/python benchmarks/sweep_speed.py --code OTHER_CHECKOUT   # e.g. a baseline

Runs ``bfsim sweep`` (coupling.sweep.run_sweep, the summary outputs of each point: summary.json
and the run.h5 checkpoints) on SWEEP (default cases/sweeps/demo-notch-coke.toml: 3 × 3 points of
cases/demo.toml, 10 cycles each with a gas solve after every cycle) into a fresh temporary
folder, ``--repeat`` times, and prints the points per minute of each run (points × 60 / wall
seconds of the whole sweep, worker start-up and the result tables included), the mean wall
seconds per point measured inside the workers (timings.csv), and the CPU seconds of the worker
processes per point (getrusage of the children: on a shared machine this is the figure to
compare; ``cpu_bound_points_per_min`` = workers × 60 / CPU seconds per point is the throughput
with a free core per worker).  ``--code`` imports bfsim from
another checkout (the sweep file is still taken from this one unless given), so an old and a new
version can be timed in the same session; interleave them (the machine is shared).  ``--json``
prints one JSON object.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("FIPY_SOLVERS", "scipy")
ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sweep", nargs="?", default=str(ROOT / "cases" / "sweeps" / "demo-notch-coke.toml"))
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--repeat", type=int, default=1)
    p.add_argument("--code", default=str(ROOT), help="checkout whose bfsim is timed (default: this one)")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    code = str(Path(args.code).resolve())
    sys.path.insert(0, code)
    from coupling.sweep import load_sweep, run_sweep  # noqa: E402  (the checkout under test)

    n_points = len(load_sweep(Path(args.sweep))["points"])
    runs = []
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory(prefix="bfsim_sweep_") as tmp:
            out = Path(tmp) / "sweep"
            c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            run_sweep(Path(args.sweep), out=out, workers=args.workers, progress=False)
            wall = time.perf_counter() - t0
            c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)   # the worker processes
            with open(out / "timings.csv") as f:
                point_s = [float(r["wall_s"]) for r in csv.DictReader(f)]
            with open(out / "results.csv") as f:
                rows = list(csv.DictReader(f))
            ok = sum(1 for r in rows if r.get("status") == "ok")
        runs.append({"wall_s": wall, "points_per_min": 60.0 * n_points / wall,
                     "mean_point_s": statistics.mean(point_s), "ok": ok, "worker_cpu_s_per_point": cpu / n_points,
                     "cpu_bound_points_per_min": 60.0 * args.workers * n_points / cpu})
    result = {"sweep": str(args.sweep), "code": code, "points": n_points, "workers": args.workers, "runs": runs,
              "points_per_min": max(r["points_per_min"] for r in runs),
              "mean_point_s": min(r["mean_point_s"] for r in runs),
              "worker_cpu_s_per_point": min(r["worker_cpu_s_per_point"] for r in runs),
              "cpu_bound_points_per_min": max(r["cpu_bound_points_per_min"] for r in runs)}
    if args.json:
        print(json.dumps(result))
    else:
        for r in runs:
            print(f"{n_points} points ({r['ok']} ok) on {args.workers} workers in {r['wall_s']:.1f} s: "
                  f"{r['points_per_min']:.1f} points/min; {r['mean_point_s']:.2f} s wall and "
                  f"{r['worker_cpu_s_per_point']:.2f} s CPU per point in a worker "
                  f"(with a core per worker: {r['cpu_bound_points_per_min']:.1f} points/min)")
        print(f"code {code}; best {result['points_per_min']:.1f} points/min")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
