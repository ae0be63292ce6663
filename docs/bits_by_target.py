"""Which of the machine-dependent choices of the libraries changes a DEM run's bits
(docs/dem.md, "Across machines the bits are not promised").

    .venv/bin/python docs/bits_by_target.py [CASE] [--cycles 1] [--out results/bits]
        [--json docs/figures/bits_by_target.json] [--workers 2]

A DEM run repeats to the bit on one install, and gave other figures on another install of the
same code.  Three libraries choose their machine code by the processor they run on:

* numba (LLVM) compiles the kernels for the host processor (``NUMBA_CPU_NAME``: here the
  host's name, or ``generic``, a plain x86-64);
* numpy picks the SIMD loops of its ufuncs at import (``NPY_DISABLE_CPU_FEATURES`` turns the
  dispatched groups off, down to numpy's build baseline);
* OpenBLAS picks its kernels by processor (``OPENBLAS_CORETYPE``: Nehalem's SSE kernels,
  Sandybridge's AVX ones, against the Haswell ones this install picks on its AMD EPYC), and
  splits a large product over its threads (``OPENBLAS_NUM_THREADS``).

Each variant runs CASE (default cases/demo-dem-quick.toml) with its ``case.cycles`` set to
``--cycles``, in a process of its own with one variable set, and is compared with the run
made with none set (``host``) and with a second such run (``host again``, the control: it
must agree to the bit).  Per variant: whether the summary's figures (without wall times and
provenance) are the host's to the bit, the number of figures that differ, and the largest
change of the stock line z(r) after any dump.  The numba variant compiles the kernels again
(its own cache folder, about 2 min).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

VARIANTS = {
    "host": {},
    "host again": {},
    "numba generic": {"NUMBA_CPU_NAME": "generic"},
    "numpy baseline": {"NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"},
    "openblas Nehalem": {"OPENBLAS_CORETYPE": "Nehalem"},
    "openblas Sandybridge": {"OPENBLAS_CORETYPE": "Sandybridge"},
    "openblas 1 thread": {"OPENBLAS_NUM_THREADS": "1"},
}
PROVENANCE = ("case_file", "threads", "environment")


def figures(summary: dict) -> dict:
    """The summary without its wall times and provenance (tests/helpers.py's `figures`)."""
    s = json.loads(json.dumps(summary))
    for d in s["dumps"]:
        d.pop("wall_s", None)
        d.get("dem", {}).pop("wall_s", None)
    for c in s["cycles"]:
        c.pop("wall_s", None)
    for k in PROVENANCE:
        s.pop(k, None)
    return s


def leaves(x, path=""):
    """(path, value) of every number, string and None in nested dicts and lists."""
    if isinstance(x, dict):
        for k, v in x.items():
            yield from leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from leaves(v, f"{path}[{i}]")
    else:
        yield path, x


def compare(a: dict, b: dict) -> dict:
    """Bits equal?, how many figures differ, the first of them, the largest stock-line change."""
    fa, fb = dict(leaves(figures(a))), dict(leaves(figures(b)))
    differ = sorted(k for k in fa.keys() | fb.keys() if fa.get(k) != fb.get(k))
    dz = max((abs(p - q) for da, db in zip(a["dumps"], b["dumps"])
              for p, q in zip(da["surface"]["z_m"], db["surface"]["z_m"])), default=0.0)
    return {"bits_equal": not differ, "figures": len(fa), "figures_differ": len(differ),
            "first_differ": differ[0] if differ else None, "stock_line_max_dz_m": dz}


def run(name: str, env_set: dict, case: Path, out: Path) -> dict:
    env = dict(os.environ, FIPY_SOLVERS="scipy", MPLBACKEND="Agg", **env_set)
    if "NUMBA_CPU_NAME" in env_set:        # its own cache: the host's kernels are not read
        env["NUMBA_CACHE_DIR"] = str(out.parent / ".numba_cache_generic")
    else:
        env.setdefault("NUMBA_CACHE_DIR", str(ROOT / ".numba_cache"))
    target = out / name.replace(" ", "_")
    res = subprocess.run([str(Path(sys.executable).parent / "bfsim"), "run", str(case), "--out", str(target),
                          "--quiet", "--force"], env=env, capture_output=True, text=True)
    if res.returncode != 0:
        raise SystemExit(f"{name}: bfsim run failed ({res.returncode}):\n{res.stderr[-2000:]}")
    return json.loads((target / "summary.json").read_text())


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("case", nargs="?", default=str(ROOT / "cases" / "demo-dem-quick.toml"))
    p.add_argument("--cycles", type=int, default=1)
    p.add_argument("--out", default=str(ROOT / "results" / "bits"))
    p.add_argument("--json", default=None)
    p.add_argument("--workers", type=int, default=2)
    args = p.parse_args(argv)
    from coupling.tradeoff import with_keys
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    src = Path(args.case)
    case = out / src.name
    case.write_text(with_keys(src.read_text(), str(src), {"case.cycles": args.cycles}))
    with ThreadPoolExecutor(args.workers) as pool:
        runs = dict(zip(VARIANTS, pool.map(lambda kv: run(kv[0], kv[1], case, out), VARIANTS.items())))
    host = runs["host"]
    report = {"case": str(src.relative_to(ROOT) if src.is_relative_to(ROOT) else src), "cycles": args.cycles,
              "environment": host.get("environment"), "variants": {}}
    for name, env_set in VARIANTS.items():
        if name == "host":
            continue
        report["variants"][name] = {"env": env_set, **compare(host, runs[name])}
    print(json.dumps(report, indent=1))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
