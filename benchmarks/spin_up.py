"""What a spin-up costs: initial_burden.spin_up_cycles against running those cycles as a run.

On cases/demo.toml (gas off, as the spin-up has it), times in one process, alternately and
`--repeats` times each (each first in turn), (a) `coupling.spin_up.spin_up` of N cycles and (b) a `Simulation` of
the same N cycles with no writers (a `bfsim run` of N cycles less its output), each model built
in its timing, and checks that
both leave the same bed.  Prints the seconds per cycle of each, best of the repeats, and their
ratio.  What it buys: the run's study cycles start in the periodic state instead of after the
approach (docs/physics.md, "The periodic state").

    .venv/bin/python benchmarks/spin_up.py [--cycles 200] [--repeats 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from cases import loads_case  # noqa: E402
from coupling.model import build_model  # noqa: E402
from coupling.simulation import Simulation  # noqa: E402
from coupling.spin_up import spin_up  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    text = (ROOT / "cases" / "demo.toml").read_text().replace("[gas]\nenabled = true", "[gas]\nenabled = false", 1)
    case = loads_case(text, "demo.toml")
    model = build_model(case)
    longer = dataclasses.replace(case, case=dataclasses.replace(case.case, cycles=args.cycles))
    spin_up(model, 2)                  # compile and warm the caches outside the timings
    best = {"spin-up": np.inf, "run": np.inf}
    def as_spin_up():
        return spin_up(model, args.cycles)[0]

    def as_run():
        sim = Simulation(build_model(longer))     # built in the timing, as the spin-up builds its own
        while not sim.finished:
            sim.step()
        return sim.state.burden

    beds = {}
    for i in range(args.repeats):               # alternately, each first in turn
        for name in (("spin-up", "run") if i % 2 == 0 else ("run", "spin-up")):
            t = time.perf_counter()
            beds[name] = as_spin_up() if name == "spin-up" else as_run()
            best[name] = min(best[name], time.perf_counter() - t)
    bed, run_bed = beds["spin-up"], beds["run"]
    same = len(bed.tops) == len(run_bed.tops) and all(np.array_equal(a, b) for a, b in zip(bed.tops, run_bed.tops))
    n = args.cycles
    print(f"demo, gas off, {n} cycles, best of {args.repeats}: spin-up {1e3 * best['spin-up'] / n:.1f} ms a cycle, "
          f"the same cycles as a run (no writers) {1e3 * best['run'] / n:.1f} ms a cycle; ratio "
          f"{best['run'] / best['spin-up']:.2f}; the same bed: {same}")


if __name__ == "__main__":
    main()
