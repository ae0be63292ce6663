"""Spin-up: start a run from the bed that cycles of the fast path leave, not from [initial_burden].

A whole-cycle run starts from its initial burden and reaches its periodic state only once that
start has left the domain (coupling/periodic.py): on cases/demo.toml, 16 cycles.  On the DEM
path each of them costs minutes to hours.  `initial_burden.spin_up_cycles = N` charges the
case's program N times on the profile model first (its stock-line model, coke collapse and
descent as the case sets them; no gas, nothing written), and the run starts from the bed they
leave: its layers become the initial bed (dump 0, cycle 0), its removal ledger starts at zero,
and the run's own cycles are numbered from 1.  On the DEM path the top of that bed becomes the
frozen support (docs/physics.md, "The initial bed") and the layers under it give the cell
fields, so the parcels are charged onto a bed of the periodic state's shape and layering rather
than onto the initial one.

The spin-up is a run of the same Simulation, on a copy of the case (profile charging, gas off,
N cycles), so it has the fast path's figures exactly: a profile run of N + M cycles and a
spun-up run of M cycles end on the same bed (tests/test_spin_up.py).  `summary.json` records
`spin_up`: the cycles, their furnace time and wall time, the cycle the spin-up was periodic
from (null: it was not, and the run's first cycles are still the approach), its last cycle's
change from the one before, and that cycle's stock line and Lo/Lc, against which the run's
first cycle is measured (so a spun-up run can be periodic from its cycle 1, and a run of one
cycle after a spin-up says whether it is).
"""

from __future__ import annotations

import dataclasses
import time

from charging import stop_request

from . import periodic


class SpinUpStopped(Exception):
    """A stop request (SIGTERM, Ctrl-C) met during the spin-up: it stops at once, as nothing of
    it is written and the run has not begun (bfsim run: exit status 4, nothing to resume)."""


def spin_up(model, cycles: int, report=None, start=None):
    """(burden, record): the bed after `cycles` cycles of the case's program on the profile path,
    from ``start`` = (burden, source run's record or None) (default: the case's initial burden).
    ``report(cycle, cycles, wall_s)``, if given, is called after each cycle (progress lines)."""
    from .model import build_model
    from .simulation import Simulation, start_state

    case = model.case
    fast = dataclasses.replace(
        case, case=dataclasses.replace(case.case, cycles=cycles),
        model=dataclasses.replace(case.model, charging="profile"),
        gas=dataclasses.replace(case.gas, enabled=False),
        grid=dataclasses.replace(case.grid, map_every="cycle"),     # the maps are not kept: the fewest
        initial_burden=dataclasses.replace(case.initial_burden, spin_up_cycles=0))
    t0 = time.perf_counter()
    fast_model = build_model(fast)
    burden, source = start if start is not None else (fast_model.new_burden(), None)
    sim = Simulation(fast_model, state=start_state(fast_model, burden, None, source))
    while not sim.finished:       # not sim.run(): its stop leaves a run to resume; here there is none
        if sim.step()["dump_in_cycle"] == len(case.program.dumps) and report is not None:
            report(sim.state.cycle - 1, cycles, time.perf_counter() - t0)
        if stop_request.requested():
            raise SpinUpStopped(f"stopped on {stop_request.reason()} during the spin-up (after its dump "
                                f"{sim.state.dumps_done}, cycle {sim.state.cycle - (sim.state.next_dump == 0)} of "
                                f"{cycles}); nothing was written: run the command again to start over")
    burden = sim.state.burden.as_initial_bed()
    last = sim.state.cycles[-1]
    record = {"cycles": cycles, "furnace_time_s": sim.state.time_s, "wall_s": time.perf_counter() - t0,
              "periodic_from_cycle": periodic.from_cycle(sim.state.cycles, periodic.tolerances(case.output)),
              "last_change_from_previous": last.get("change_from_previous"),
              # what the run's first cycle is measured against (Simulation.step: change_from_previous)
              **periodic.baseline(last, sim.state.dumps[-1])}
    return burden, record


def note(summary: dict) -> str | None:
    """What to say at the end of a run whose spin-up did not reach the fast path's periodic
    state (None if it did, or the run has none)."""
    rec = summary.get("spin_up")
    if not rec or rec["periodic_from_cycle"] is not None:
        return None
    over = periodic.outside(rec["last_change_from_previous"] or {}, summary["periodic"]["tolerances"])
    last = f": its last cycle still changed {', '.join(over)}" if over else ""
    return (f"the spin-up's {rec['cycles']} cycles did not reach the profile path's periodic state{last}; "
            "the run's first cycles carry the rest of that approach: raise initial_burden.spin_up_cycles "
            "(summary.json: spin_up)")


class SpinUpLines:
    """Progress of a spin-up on stderr: a line at most every ``every_s`` of wall time, and one
    at its end (what the spin-up cost, and whether it reached the periodic state is in
    summary.json's spin_up)."""

    def __init__(self, name: str, every_s: float = 10.0, file=None):
        import sys
        self.name, self.every_s, self.file = name, every_s, file or sys.stderr
        self.last_s = 0.0

    def __call__(self, cycle: int, cycles: int, wall_s: float) -> None:
        if cycle == cycles or wall_s - self.last_s >= self.every_s:
            self.last_s = wall_s
            eta = "" if cycle == cycles else f", about {wall_s * (cycles - cycle) / cycle:.0f} s to go"
            print(f"{self.name}: spin-up on the profile path, cycle {cycle}/{cycles} ({wall_s:.1f} s{eta})",
                  file=self.file, flush=True)
