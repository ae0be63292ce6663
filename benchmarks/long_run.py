"""Does a long run's cost per dump stay flat?  The writers at dump n against dump 1.

Runs `bfsim run` on cases/demo.toml at a number of cycles (its gas solve off by default: it
costs the same at every cycle and would hide the writers), with every writer of `bfsim run`
(summary.json, checkpoints, VTK and .pvd, plots), in a subprocess per code checkout, so that
this checkout and a baseline (`--baseline PATH`, a checkout of an older commit, e.g. made with
`git worktree add /tmp/basewt f41585f`) run side by side on the same machine.  A dump's wall
time is read from its checkpoint's mtime (each is written at the dump's end).  Prints per run:
the total wall time, the mean wall time per dump over the first and the last tenth of the
dumps, their ratio, the checkpoints' disk use and the last checkpoint's size.

    .venv/bin/python benchmarks/long_run.py [--cycles 40,160] [--baseline /tmp/basewt] [--gas] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "cases" / "demo.toml"
sys.path.insert(0, str(ROOT))
from coupling.writers import folder_bytes  # noqa: E402


def one(code: Path, cycles: int, gas: bool, tmp: Path) -> dict:
    text = DEMO.read_text()
    assert "\ncycles = 10\n" in text, "cases/demo.toml's cycles line changed: update this benchmark"
    text = text.replace("cycles = 10", f"cycles = {cycles}")
    if not gas:
        text = text.replace("[gas]\nenabled = true", "[gas]\nenabled = false", 1)
    case = tmp / f"demo-{cycles}.toml"
    case.write_text(text)
    out = tmp / f"out-{code.name}-{cycles}"
    env = dict(os.environ, PYTHONPATH=str(code), FIPY_SOLVERS="scipy", MPLBACKEND="Agg",
               NUMBA_CACHE_DIR=str(ROOT / ".numba_cache"))
    t0 = time.time()
    res = subprocess.run([sys.executable, "-m", "coupling.cli", "run", str(case), "--out", str(out), "--quiet"],
                         env=env, cwd=code, capture_output=True, text=True)   # -m puts the cwd first on sys.path
    total = time.time() - t0
    if res.returncode != 0:
        raise SystemExit(f"{code}: bfsim run failed ({res.returncode}):\n{res.stderr}")
    cps = sorted((out / "checkpoints").glob("dump_*.h5"))
    ends = [cp.stat().st_mtime for cp in cps]
    per = [b - a for a, b in zip(ends, ends[1:])]
    k = max(1, len(per) // 10)
    first, last = sum(per[:k]) / k, sum(per[-k:]) / k
    return dict(code=str(code), cycles=cycles, dumps=len(cps), wall_s=total, first_s_per_dump=first,
                last_s_per_dump=last, last_over_first=last / first,
                checkpoints_mb=sum(cp.stat().st_size for cp in cps) / 1e6, last_checkpoint_kb=cps[-1].stat().st_size / 1e3,
                summary_kb=(out / "summary.json").stat().st_size / 1e3,
                folder_mb=folder_bytes(out) / 1e6)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cycles", default="40,160")
    p.add_argument("--baseline", help="a checkout of an older commit to run side by side")
    p.add_argument("--gas", action="store_true", help="keep the case's gas solve (after every cycle)")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    codes = [ROOT] + ([Path(a.baseline).resolve()] if a.baseline else [])
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for cycles in (int(c) for c in a.cycles.split(",")):
            for code in codes:
                rows.append(one(code, cycles, a.gas, Path(tmp)))
                r = rows[-1]
                print(f"{Path(r['code']).name:>10} {r['cycles']:>5} cycles  {r['wall_s']:7.1f} s  "
                      f"first {1e3 * r['first_s_per_dump']:6.1f} ms/dump  last {1e3 * r['last_s_per_dump']:6.1f} "
                      f"ms/dump  (x{r['last_over_first']:.2f})  checkpoints {r['checkpoints_mb']:7.1f} MB  "
                      f"last {r['last_checkpoint_kb']:6.0f} kB  summary {r['summary_kb']:6.0f} kB  "
                      f"folder {r['folder_mb']:7.1f} MB", flush=True)
    if a.json:
        print(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
