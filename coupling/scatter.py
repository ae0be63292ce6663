"""How far a DEM run's cycles differ by the chaos of its heaps: ``bfsim scatter RUN``.

The periodic test (coupling/periodic.py) takes a run to repeat once each cycle is within the
case's tolerances (``output.periodic_*``) of the one before.  Their defaults are the fast
path's, which repeats to rounding.  A DEM heap is chaotic: a parcel moved 1 µm changes
where the dump's parcels come to rest, by as much as the parcels' own scatter
(docs/physics.md: the sinter dump's mean radius moves 4–24 mm).  So a DEM run's cycles keep
differing by that scatter after the memory of their start has gone, and a tolerance below it
cannot tell a periodic state from the chaos.  This measures the scatter of a run's cycle.

It restores the run at the start of its cycle J = K − ``lead`` (the checkpoint after dump
(J−1)·n, n dumps a cycle; cycle 1 starts from the case's initial state, which a run rebuilds
the same every time) and charges cycles J..K again, ``samples`` times, each with one change
made at cycle J's start (`plan`):

* ``vary = "stream"`` (the default): sample j draws the cycles' random choices (each dump's
  parcel order, their slots at release: the charger's generator) from stream j instead of the
  run's (DemCharger.stream_seed), as two cycles of a run draw different ones;
* ``vary = "nudge"``: the same draws, cycle J's first released parcel moved j·``nudge_m``
  along x (DemCharger._nudged): the heap's chaos alone.

Each sample's cycle K is compared with the run's own by the figures of the periodic test:

* ``stock_line_m``: max over the output stations of |z(r) − z_run(r)| after the cycle's last
  dump;
* ``lo_lc``: max |Lo/Lc − Lo/Lc_run| over the stations where both have it (the run's taken
  again at today's floor, `records.lo_lc_at_floor`: a station counts where the coke is at least
  ``dem.lo_lc_min_coke_parcels`` coke parcels thick);
* ``bed_gain``: |removed − removed_run| / the cycle's charge (both charge the same mass, so
  the share of the charge the domain keeps differs by what the descent removed);
* ``pressure_drop_rel``: |dp / dp_run − 1| where the cycle solved the gas.

The scatter is the largest of each over the samples.  With ``lead = 0`` every sample starts
from the run's own bed, where two cycles of a periodic state start from beds that differ too;
a lead of one cycle or more lets the change reach the bed the measured cycle lands on.  On
demo-dem-quick's cycle 2 the two kinds and both leads gave stock-line figures of the same size
(0.03–0.20 m over 16 samples), as do separate seeds of the case (0.07–0.26 m): docs/physics.md,
"A DEM run's scatter".  A few samples see a few draws: the largest of four is not the tail.

With ``vary = "nudge"`` and ``nudge_m = 0`` the cycle is charged again as it was, and every
figure is 0 exactly: the restart is bit for bit (charging/dem/state.py).  That is the check of
this tool: a nonzero figure without a change would be a restart's error, not chaos.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from . import records

FIGURES = ("stock_line_m", "lo_lc", "bed_gain", "pressure_drop_rel")
VARY = ("stream", "nudge")
NUDGE_M = 1e-6         # the default nudge, 1 µm: far below every length a case sets
MAX_NUDGE_M = 1e-3     # a millimetre: far above the chaos's threshold, far below a parcel
MAX_SAMPLES = 20


class ScatterRefused(Exception):
    """The run cannot be measured (exit status 2): the message names what and why."""


def compare(run_cycle: dict, run_dumps: list[dict], cycle: dict, dumps: list[dict]) -> dict:
    """The figures (module docstring) of a recharged cycle (its record and its dumps' records)
    against the run's own (the same records of the run)."""
    from .periodic import apart
    out = apart(run_cycle, run_dumps[-1], cycle, dumps[-1])
    charged = math.fsum(d["mass_kg"] for d in run_dumps)
    out["bed_gain"] = abs(_removed_kg(dumps) - _removed_kg(run_dumps)) / charged if charged > 0 else None
    out = {k: out[k] for k in FIGURES}
    z0 = np.asarray(run_dumps[-1]["surface"]["z_m"], float)
    z1 = np.asarray(dumps[-1]["surface"]["z_m"], float)
    # where on the radius: the last surface and Lo/Lc, station by station (None where either has none)
    out["stock_line_diff_m"] = (z1 - z0).tolist()
    out["lo_lc_diff"] = [None if a is None or b is None else b - a for a, b in zip(run_cycle["lo_lc"], cycle["lo_lc"])]
    out["stock_line_by_dump_m"] = [float(np.max(np.abs(np.asarray(b["surface"]["z_m"], float)
                                                      - np.asarray(a["surface"]["z_m"], float))))
                                   for a, b in zip(run_dumps, dumps)]
    return out


def _removed_kg(dumps: list[dict]) -> float:
    """Parcel mass the descent removed by the end of these dumps (cumulative, the DEM's count)."""
    return float(dumps[-1]["dem"]["parcel_mass_removed_kg"])


def largest(samples: list[dict]) -> dict:
    """Each figure's largest value over the samples (None where no sample has it)."""
    out = {}
    for k in FIGURES:
        vals = [s[k] for s in samples if s.get(k) is not None]
        out[k] = max(vals) if vals else None
    return out


def _run_case(run: Path):
    """(case, latest checkpoint) of the run in ``run``; ScatterRefused if it is none, or not a DEM run."""
    from cases import CaseError, loads_case
    from .restore import case_as_run
    from .writers import CHECKPOINTS, latest_checkpoint

    if not run.is_dir():
        raise ScatterRefused(f"{run}: no such folder: name the output folder of a bfsim run")
    cp = latest_checkpoint(run)
    if cp is None:
        raise ScatterRefused(f"{run}: holds no checkpoint ({CHECKPOINTS}/dump_*.h5): is it a bfsim run's output "
                             "folder, and did the run finish a dump?")
    try:
        case = loads_case(case_as_run(cp), str(cp))
    except CaseError as exc:
        raise ScatterRefused(f"{run}: the case of the run there cannot be read by this version: {exc}") from None
    if case.model.charging != "dem":
        raise ScatterRefused(f"{run}: the run there is on the profile path (model.charging = "
                             f"{case.model.charging!r}), which gives the same bits for the same case: its cycles "
                             "have no scatter, and the default output.periodic_* tolerances are its own")
    return case, cp


def plan(run: Path, cycle: int | None, nudge_m: float | None, samples: int, lead: int = 0,
         vary: str = "stream") -> dict:
    """What `measure` will do, every refusal (ScatterRefused) raised before any work.  ``nudge_m``
    (vary = "nudge" only; None: NUDGE_M) is sample 1's nudge."""
    from .writers import checkpoint_history, checkpoint_path

    if vary not in VARY:
        raise ScatterRefused(f"--vary {vary!r}: must be one of {', '.join(VARY)}")
    if vary == "stream" and nudge_m is not None:
        raise ScatterRefused(f"--nudge-m {nudge_m:g}: given with --vary stream, which moves no parcel (add --vary "
                             "nudge)")
    nudge_m = NUDGE_M if nudge_m is None else nudge_m
    if not (0.0 <= nudge_m <= MAX_NUDGE_M):
        raise ScatterRefused(f"--nudge-m {nudge_m:g}: must be in [0, {MAX_NUDGE_M:g}] m (0: charge the cycle "
                             "again as it was, the check that every figure is then 0)")
    if not 1 <= samples <= MAX_SAMPLES:
        raise ScatterRefused(f"--samples {samples}: must be in [1, {MAX_SAMPLES}] (each charges the cycle once)")
    case, latest = _run_case(run)
    n = len(case.program.dumps)
    if n == 0:
        raise ScatterRefused(f"{run}: the run's case charges no dumps: there is no cycle to measure")
    done = int(latest.stem.split("_")[1]) // n
    if done == 0:
        raise ScatterRefused(f"{run}: the run there has not finished a cycle yet ({n} dumps a cycle)")
    k = done if cycle is None else cycle
    if not 1 <= k <= done:
        raise ScatterRefused(f"--cycle {cycle}: must be in [1, {done}] (the cycles the run in {run} finished)")
    if not 0 <= lead <= k - 1:
        raise ScatterRefused(f"--lead {lead}: must be in [0, {k - 1}] (the cycles before cycle {k} of the run; "
                             "the change is made that many cycles before the cycle measured)")
    first = k - lead          # the cycle the change is made in
    if first == 1 and case.initial_burden.from_run:
        raise ScatterRefused(f"{run}: the run started from another run's bed (initial_burden.from_run), which is "
                             "not kept with it, so its cycle 1 cannot be charged again: make the change in cycle 2 or later "
                             "(a later --cycle, or a shorter --lead)")
    start = None if first == 1 else checkpoint_path(run, (first - 1) * n)
    if start is not None and not start.exists():
        raise ScatterRefused(f"{run}: the checkpoint at the start of cycle {first} ({start}) is missing")
    try:
        dumps, cycles = checkpoint_history(run, k * n)
    except ValueError as exc:
        raise ScatterRefused(f"{run}: {exc}") from None
    # the run's Lo/Lc at the floor its samples are recorded at (a run recorded before the floor
    # of dem.lo_lc_min_coke_parcels has its stations down to 1 mm of coke)
    run_cycle = dict(cycles[k - 1], lo_lc=records.lo_lc_at_floor(cycles[k - 1], records.lo_lc_min_coke_m(case)))
    if vary == "stream":
        changes = [{"stream": j, "nudge_m": 0.0} for j in range(1, samples + 1)]
    else:
        changes = [{"stream": None, "nudge_m": j * nudge_m} for j in range(1, samples + 1)] if nudge_m else [
            {"stream": None, "nudge_m": 0.0}]
    # what the run took for the cycles a sample charges: about what each sample takes
    run_wall_s = math.fsum(d["wall_s"] for d in dumps[(first - 1) * n:k * n])
    return {"run": run, "case": case, "cycle": k, "lead": lead, "vary": vary, "dumps_per_cycle": n,
            "start": start, "changes": changes, "run_cycle": run_cycle, "run_dumps": dumps[(k - 1) * n:k * n],
            "estimate_s": run_wall_s * len(changes)}


def recharge(p: dict, change: dict, writers=()) -> tuple[dict, list[dict], float]:
    """(cycle record, dump records, wall s) of the plan's cycle charged again, with the change
    (a stream, a nudge: `plan`) made ``lead`` cycles before it."""
    from .restore import restored_run
    from .model import build_model
    from .simulation import Simulation, fresh_state

    if p["start"] is None:
        model = build_model(p["case"])
        state = fresh_state(model)
    else:
        model, state = restored_run(p["run"], p["start"])
    model.charger.nudge_m, model.charger.stream_seed = change["nudge_m"], change["stream"]
    sim = Simulation(model, writers, state)
    t0 = time.perf_counter()
    for w in writers:
        w.start(sim)
    n = p["dumps_per_cycle"]
    for _ in range((p["lead"] + 1) * n):
        sim.step()
    for w in writers:
        w.finish(sim, sim.summary())
    return sim.state.cycles[-1], sim.state.dumps[-n:], time.perf_counter() - t0


def measure(p: dict, writers=lambda: ()) -> dict:
    """Charge the plan's cycle once per change; the record `bfsim scatter` writes (scatter.json).
    ``writers``: a new list of Simulation writers for each recharge (a progress bar)."""
    from . import __version__, periodic
    from .environment import environment

    samples = []
    for change in p["changes"]:
        cycle, dumps, wall = recharge(p, change, writers())
        samples.append({**change, "wall_s": wall, **compare(p["run_cycle"], p["run_dumps"], cycle, dumps)})
    case = p["case"]
    scatter = largest(samples)
    tol = periodic.tolerances(case.output)
    below = [k for k, v in scatter.items() if v is not None and v > tol[k]]
    return {"run": str(p["run"]), "case": case.case.name, "seed": case.case.seed, "version": __version__,
            "environment": environment(),
            "cycle": p["cycle"], "lead": p["lead"], "vary": p["vary"], "dumps_per_cycle": p["dumps_per_cycle"],
            "samples": samples,
            "scatter": scatter,
            "tolerances": tol, "tolerances_below_scatter": below,
            "radii_m": p["run_dumps"][-1]["surface"]["radii_m"],
            "units": {"stock_line_m": "m", "stock_line_by_dump_m": "m", "stock_line_diff_m": "m, sample - run",
                      "lo_lc_diff": "1, sample - run", "radii_m": "m", "nudge_m": "m", "wall_s": "s (wall clock)",
                      "lo_lc": "1", "bed_gain": "1 (a share of the cycle's charge)", "pressure_drop_rel": "1"}}


def advice(res: dict) -> list[str]:
    """The lines `bfsim scatter` prints: each figure's scatter against the case's tolerance, and
    the [output] keys to set where the tolerance is below the scatter."""
    times = len(res["samples"])
    if res["vary"] == "stream":
        how = f"random streams {', '.join(str(s['stream']) for s in res['samples'])}"
    else:
        how = "nudges " + ", ".join(f"{s['nudge_m']:g}" for s in res["samples"]) + " m"
    lead = res["lead"]
    if lead:
        how += f", from {lead} cycle{'s' * (lead != 1)} before it"
    lines = [f"{res['case']}: cycle {res['cycle']} charged again {times} time{'s' * (times != 1)} ({how})"]
    for k in FIGURES:
        v = res["scatter"][k]
        said = "not measured (the run has none)" if v is None else f"{v:.3g}"
        lines.append(f"  {k:<18} scatter {said:<32} tolerance {res['tolerances'][k]:g}")
    below = res["tolerances_below_scatter"]
    if res["samples"] and all(s["nudge_m"] == 0.0 and s["stream"] is None for s in res["samples"]):
        zero = all(v in (None, 0.0) for v in res["scatter"].values())
        lines.append("  without a nudge: " + ("every figure is 0, the restart is bit for bit" if zero else
                                              "NOT 0: the recharge differs from the run without a nudge"))
    elif below:
        top = _largest_allowed()
        settable = [k for k in below if _round_up(res["scatter"][k]) <= top[k]]
        if settable:
            lines.append("  the case's tolerances are below the scatter; set at least, in its [output] table:")
            lines += [f"    periodic_{k} = {_round_up(res['scatter'][k]):g}" for k in settable]
        for k in below:
            if k not in settable:
                lines.append(f"  {k}: its scatter is above the largest tolerance output.periodic_{k} takes "
                             f"({top[k]:g}): this figure cannot show this run's periodic state (a Lo/Lc of a thin "
                             "coke layer is a ratio of two scattered thicknesses)")
    else:
        lines.append("  every tolerance is above the scatter measured")
    return lines


def _largest_allowed() -> dict:
    """Each figure's largest tolerance (the upper end of its output.periodic_* key's range)."""
    from cases.schema import Output
    from cases.spec import spec_fields
    return {f.name.removeprefix("periodic_"): spec.hi for f, spec in spec_fields(Output)
            if f.name.removeprefix("periodic_") in FIGURES}


def _round_up(x: float) -> float:
    """x rounded up to two significant figures (a tolerance to write in a case file)."""
    if x <= 0:
        return x
    e = math.floor(math.log10(x)) - 1
    return float(f"{math.ceil(x / 10.0**e - 1e-9) * 10.0**e:.12g}")
