"""The `bfsim` command line.

    bfsim run CASE.toml [--out DIR] [--resume | --force] [--quiet] [--max-wall-min MIN] [--threads N]
                        [--log-every-min MIN]
    bfsim run cases/lab/SCENE.toml [--out DIR] [--force] [--threads N]     (a DEM lab scene: [scene] table)
    bfsim check CASE.toml
    bfsim sweep SWEEP.toml [--out DIR] [--workers N | --scheduler ADDRESS] [--retry-failed]
    bfsim tradeoff CASE.toml [--out DIR] [--ladder FILE] [--tolerance-m M] [--tolerance-lolc X] [--cost wall|cpu]
    bfsim scatter RUN_DIR [--cycle K] [--lead L] [--samples N] [--vary stream|nudge] [--nudge-m M]
                          [--json FILE] [--threads N] [--quiet]
    bfsim --version

Exit status: 0 done; 2 the case (or the output folder) was refused before any
work, with the file, key, value and allowed range named and no traceback;
3 the model stopped the run (e.g. a dump that overfills the throat): what was
done up to the last complete dump is kept and can be resumed; 4 the run stopped
at the --max-wall-min limit, or on SIGTERM or a first Ctrl-C (charging/stop_request.py),
at a checkpoint: continue it with --resume.  A second SIGTERM or Ctrl-C stops at once
(143, 130); the run resumes from its last checkpoint.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import math
import shutil
import sys
from pathlib import Path

from cases import CaseError, load_case, loads_case
from cases.lab_schema import is_lab_file, load_lab_case
from charging import stop_request

from . import __version__, outfolder
from .restore import RestoreError, recorded_case, restored_state
from .spin_up import SpinUpStopped


class UsageError(Exception):
    pass


RESUMABLE_CHANGES = ("case.cycles", "case.description", "dem.overlap_guard")


def _check_resumable(cp: Path, b, out: Path) -> None:
    """Refuse (UsageError) to continue in `out`, with case `b`, the run whose checkpoint is `cp`.

    The two may differ in the number of cycles (a run may be extended), the description, and
    a raised dem.overlap_guard.  The guard only stops a run: one that came this far under the
    old guard came this far under a higher one, step for step, so a run resumed with a higher
    guard is the run made with it from the start; a lower one is refused.  They are compared
    as resolved cases (every default filled in): the checkpoint's own record of how the run
    read its case where it holds one (`cases.loader.resolved_json`), so a default changed
    since the run is caught, not silently taken; a checkpoint written before that record
    existed is read by parsing its case text with today's defaults."""
    from cases.loader import changed_keys, default_changed, describe_changes, flat_keys, resolved_json, with_added_keys
    text, recorded = recorded_case(cp)
    as_read_now = flat_keys(resolved_json(loads_case(text, b.path)))
    # a key added since the run (cases.loader.ADDED_KEYS) is taken at the default it ran as
    ran = with_added_keys(flat_keys(recorded), as_read_now) if recorded is not None else as_read_now
    now = flat_keys(resolved_json(b))
    guard_ran = float(ran["dem.overlap_guard"])
    if b.dem.overlap_guard < guard_ran:
        raise UsageError(f"{out}: the run there used dem.overlap_guard = {guard_ran:g}; --resume may "
                         f"raise it but not lower it (the case gives {b.dem.overlap_guard:g}): the part already "
                         "run may hold overlaps above the lower guard.  Use --force to start over")
    changed = changed_keys(ran, now, RESUMABLE_CHANGES)
    if not changed:
        return
    if all(as_read_now.get(k) == now.get(k) for k in changed):   # the file is the same; a default is not
        raise UsageError(f"{out}: the run there was {default_changed(ran, now, changed)}")
    raise UsageError(f"{out}: the run there was made from a different case ({describe_changes(ran, now, changed)}); "
                     "use --force to start over or --out for another folder")


def _output_dir(case, args) -> Path:
    return outfolder.usable(Path(args.out or case.output.dir or Path("results") / case.case.name))


def cmd_check(args) -> int:
    from .model import build_model
    if is_lab_file(args.case):
        from charging.dem.lab import build_lab
        lab = load_lab_case(args.case)
        build_lab(lab)               # what a run refuses as its engine is built (an unsafe Δt, ...)
        print(f"{args.case}: ok ({lab.scene.kind} lab scene, seed {lab.scene.seed})")
        return 0
    case = load_case(args.case)
    model = build_model(case)
    spin = case.initial_burden.spin_up_cycles
    after = f", after {spin} spin-up cycles on the profile path" if spin else ""
    if case.initial_burden.from_run:
        from .from_run import describe, source_bed
        after = f", {describe(source_bed(model)[1])}{after}"
    cycles = f"{case.case.cycles} cycle{'s' * (case.case.cycles != 1)}"
    print(f"{args.case}: ok ({len(case.program.dumps)} dumps per cycle, {cycles}{after})")
    return 0


class RunStopped(Exception):
    """The model stopped a run (exit status 3); completed dumps are kept."""


def run_case(case, out: Path, *, resume: bool = False, force: bool = False, quiet: bool = True,
             max_wall_min: float | None = None, light: bool = False, log_every_min: float = 1.0) -> dict:
    """Run a loaded case into `out` with every writer; the summary.  Raises CaseError or
    UsageError before any work for user errors, RunStopped when the model stops the run."""
    from .model import build_model
    from .simulation import Simulation
    from .writers import (CheckpointWriter, DiskWriter, PlotWriter, ProgressWriter, SummaryWriter, VtkWriter,
                          WarningWriter, drop_unreadable_mid, mid_checkpoint_stem, resumable_checkpoint)

    model = build_model(case)
    out = Path(out)
    state = None
    if out.exists() and any(out.iterdir()):
        if resume:
            for stale in out.rglob(".*.tmp*"):  # half-written files of the killed run
                stale.unlink()
            cp, skipped = resumable_checkpoint(out, dem=case.model.charging == "dem")
            if cp is None and skipped:
                raise UsageError(f"{out}: no checkpoint there can be read ({skipped[0][0].name}: "
                                 f"{skipped[0][1]}); use --force to start over")
            for path, why in skipped:
                print(f"bfsim: warning: {path} cannot be read ({why}); resuming from the checkpoint before it",
                      file=sys.stderr)
            if cp is not None:
                _check_resumable(cp, case, out)
                state = restored_state(model, out, cp)
                print(f"resuming {case.case.name} after dump {state.dumps_done} ({cp.name})", file=sys.stderr)
            mid = mid_checkpoint_stem(out)
            if hasattr(model.charger, "load_mid"):
                model.charger.mid_stem = mid
                dropped = drop_unreadable_mid(model.charger)
                if dropped:
                    print(f"bfsim: warning: {dropped}", file=sys.stderr)
                if cp is None and model.charger.mid_paths()[1].exists():
                    _check_resumable(model.charger.mid_paths()[1], case, out)
                nxt = (state.dumps_done if state is not None else 0) + 1
                from charging.dem_restart import ResumeRefused
                try:
                    resumed_mid = model.charger.load_mid(nxt)
                except ResumeRefused as exc:
                    raise UsageError(str(exc)) from None
                if resumed_mid:
                    print(f"resuming {case.case.name} inside dump {nxt} (its in-dump checkpoint)", file=sys.stderr)
        elif not force:
            raise UsageError(f"{out}: the output folder is not empty; use --resume to continue the run there, "
                             "--force to replace it, or --out for another folder")
    if state is None:       # a fresh start: its spin-up before the folder is touched, so a refusal writes nothing
        state = _fresh_state(model, quiet)
    if force and not resume and out.exists() and any(out.iterdir()):
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    if hasattr(model.charger, "mid_stem"):    # in-dump checkpoints of the DEM (dem.checkpoint_every_min)
        model.charger.mid_stem = mid_checkpoint_stem(out)
    writers = [ProgressWriter(False if quiet else None, every_s=60.0 * log_every_min), WarningWriter(),
               DiskWriter(out)]
    if case.output.vtk:
        writers.append(VtkWriter(out, case.output.vtk_revolve_segments))
    # light (sweep points): the summary at the end only, and a checkpoint per cycle for a DEM
    # point (a killed one resumes from its last complete cycle) or at the end only for a
    # profile-model point (a killed one reruns: about a second)
    cp_every = "dump" if not light else ("cycle" if case.model.charging == "dem" else "end")
    writers += [SummaryWriter(out, "end" if light else "dump"), CheckpointWriter(out, cp_every)]
    if case.output.plots:
        writers.append(PlotWriter(out))
    sim = Simulation(model, writers, state)
    try:
        return sim.run(None if max_wall_min is None else 60.0 * max_wall_min)
    except (RuntimeError, ValueError) as exc:
        for w in writers:      # summary.json and the .pvd collections up to the last dump done
            w.flush(sim)
        what = "fix the case and start over with --force"
        engine = sys.modules.get("charging.dem.engine")   # loaded if the run used the DEM; not imported for this
        if engine is not None and isinstance(exc, engine.OverlapGuardError):
            what = (f"either raise dem.overlap_guard (now {case.dem.overlap_guard:g}, at most 0.9) and continue with "
                    "--resume (the run is then the one made with the higher guard from the start), or " + what)
        raise RunStopped(f"{case.path}: the run stopped at dump {sim.state.dumps_done + 1}: {exc}\n"
                         f"  dumps 1..{sim.state.dumps_done} are saved in {out}; {what}") from None


def _fresh_state(model, quiet: bool):
    """simulation.fresh_state, with a spin-up that cannot charge the program refused by its key."""
    from .simulation import fresh_state
    from .spin_up import SpinUpLines
    case = model.case
    try:
        state = fresh_state(model, None if quiet else SpinUpLines(case.case.name))
    except (RuntimeError, ValueError) as exc:     # (a CaseError of from_run is neither: it passes)
        if not case.initial_burden.spin_up_cycles:
            raise
        raise CaseError(f"the spin-up on the profile path stopped: {exc}; the profile path cannot charge this "
                        "case's program that many times: lower initial_burden.spin_up_cycles below the cycle named, "
                        "or set it to 0", file=case.path,
                        key="initial_burden.spin_up_cycles", value=case.initial_burden.spin_up_cycles) from None
    if state.from_run and not quiet:
        from .from_run import describe
        print(f"{case.case.name}: starting {describe(state.from_run)}", file=sys.stderr)
    return state


def _use_threads(args) -> None:
    """--threads N: the DEM kernels' thread count (charging.dem.threads), refused before any work."""
    from charging.dem import threads as dem_threads
    try:
        dem_threads.configure(args.threads)
    except ValueError as exc:
        raise UsageError(f"--threads {args.threads}: {str(exc).split(': ', 1)[1]}") from None


def _check_log_every(args) -> None:
    if not 0.0 <= args.log_every_min <= 1440.0:
        raise UsageError(f"--log-every-min {args.log_every_min:g}: must be in [0, 1440] (minutes of wall time "
                         "between progress lines in a log)")


def cmd_run(args) -> int:
    _use_threads(args)
    _check_log_every(args)
    if is_lab_file(args.case):  # a lab scene of the DEM engine ([scene] table, cases/lab/)
        return _run_lab(args)
    case = load_case(args.case)
    out = _output_dir(case, args)
    if args.max_wall_min is not None and not args.max_wall_min > 0:
        raise UsageError(f"--max-wall-min {args.max_wall_min}: must be > 0 (minutes)")
    try:
        with outfolder.hold(out), stop_request.on_signals():   # SIGTERM / a first Ctrl-C: stop at the next checkpoint
            summary = run_case(case, out, resume=args.resume, force=args.force, quiet=args.quiet,
                               max_wall_min=args.max_wall_min, log_every_min=args.log_every_min)
            why = "" if summary["complete"] else _stop_words(args)
    except RunStopped as exc:
        print(f"bfsim: {exc}", file=sys.stderr)
        return 3
    except SpinUpStopped as exc:
        print(f"{case.case.name}: {exc}", file=sys.stderr)
        return 4
    c = summary["conservation"]
    if not summary["complete"]:
        total = case.case.cycles * len(case.program.dumps)
        where = (f"inside dump {summary['interrupted_dump']} of {total} (after dump {len(summary['dumps'])})"
                 if summary.get("interrupted_dump") else f"after dump {len(summary['dumps'])} of {total}")
        print(f"{case.case.name}: stopped {why} {where}; its "
              f"checkpoint is in {out}/checkpoints; continue with: bfsim run {args.case} --out {out} --resume",
              file=sys.stderr)
        return 4
    nd, nc = len(summary["dumps"]), len(summary["cycles"])
    print(f"{case.case.name}: {nd} dump{'s' * (nd != 1)} in {nc} cycle{'s' * (nc != 1)} -> {out}/ "
          f"(mass balance {c['mass_rel_error']:.1e} relative)")
    from .periodic import note
    from .spin_up import note as spin_note
    for said in (spin_note(summary), note(summary, out)):
        if said:
            print(f"bfsim: note: {said}", file=sys.stderr)
    return 0


def _stop_words(args) -> str:
    """Why a run stopped before its end: a stop request (a signal) or the --max-wall-min limit."""
    if stop_request.requested():
        return f"on {stop_request.reason()}"
    return f"at the wall-time limit ({args.max_wall_min:g} min)"


def _run_lab(args) -> int:
    case = load_lab_case(args.case)
    out = outfolder.usable(Path(args.out or case.output.dir or Path("results") / "lab" / case.scene.name))
    delivery = case.scene.kind == "delivery"
    if (args.resume or args.max_wall_min is not None) and not delivery:
        what = "--resume" if args.resume else "--max-wall-min"
        raise UsageError(f"{args.case}: {what} is for delivery scenes; a {case.scene.kind} scene runs in one go "
                         f"(--force to replace {out})")
    if args.max_wall_min is not None and not args.max_wall_min > 0:
        raise UsageError(f"--max-wall-min {args.max_wall_min}: must be > 0 (minutes)")
    with outfolder.hold(out):
        return _run_lab_in(args, case, out, delivery)


def _run_lab_in(args, case, out: Path, delivery: bool) -> int:
    """_run_lab with the output folder's lock held."""
    from charging.dem.engine import OverlapError
    from charging.dem.delivery_restart import CheckpointError, DeliveryStopped, latest
    from charging.dem.lab import checkpoint_dir, run_lab_case
    if out.exists() and any(out.iterdir()) and not (args.force or args.resume):
        raise UsageError(f"{out}: the output folder is not empty; use --force to replace it, or --out for another")
    ckdir = checkpoint_dir(out)
    if delivery and args.resume and latest(ckdir) is None:
        raise UsageError(f"{args.case}: no checkpoint to resume from in {ckdir}; run it without --resume")
    if delivery and not args.resume and latest(ckdir) is not None:
        if not args.force:
            raise UsageError(f"{ckdir}: holds a checkpoint of an unfinished run of this output folder; continue it "
                             f"with --resume, or start over with --force")
        shutil.rmtree(ckdir)
    from .lab_progress import LabProgress
    bar = LabProgress(case, enabled=False if args.quiet else None, every_s=60.0 * args.log_every_min)
    # a delivery scene stops at its next checkpoint on SIGTERM or a first Ctrl-C; piles and beds
    # have no checkpoint, so they keep Python's handling
    with stop_request.on_signals() if delivery else contextlib.nullcontext():
        try:
            s = run_lab_case(case, out, replace=args.force or args.resume, progress=bar, resume=args.resume,
                             max_wall_min=args.max_wall_min)
            bar.close(s)
        except OverlapError as exc:
            bar.close()                    # before the message, not after it
            print(f"bfsim: {case.path}: the lab scene stopped, nothing written: {exc}", file=sys.stderr)
            return 3
        except CheckpointError as exc:
            bar.close()
            raise UsageError(str(exc)) from None
        except DeliveryStopped as exc:
            bar.close()
            print(f"{case.scene.name}: stopped {_stop_words(args)} at t = {exc.time_s:.2f} s simulated; its "
                  f"checkpoint is {exc.path}; continue with: bfsim run {args.case} --out {out} --resume",
                  file=sys.stderr)
            return 4
        finally:
            bar.close()
    if s["scene"] == "delivery":
        d, m = s["delivery"], s["mass"]
        what = (f"mean ring CoV {d['mean_cov']:.3f}, centroid offset {d['centroid_offset_m']:.3f} m, "
                f"{m['delivered_kg']:.0f} of {m['inserted_kg']:.0f} kg delivered")
    elif s["scene"] == "pile":
        angle = s["angle_of_repose_deg"]
        what = "no angle of repose" if angle is None or not math.isfinite(angle) else f"angle of repose {angle:.2f} deg"
        for w in s.get("warnings", []):
            print(f"bfsim: warning: {w}", file=sys.stderr)
    else:
        what = f"{s['contacts_per_particle']:.2f} contacts per particle"
    print(f"{case.scene.name}: {s['scene']} scene, seed {s['seed']}, {what} ({s['wall_s']:.0f} s) -> {out}/")
    return 0


def cmd_sweep(args) -> int:
    from .sweep import load_sweep, run_sweep
    sw = load_sweep(Path(args.sweep))  # refuses a bad sweep before any work
    if args.workers is not None and not 1 <= args.workers <= 256:
        raise UsageError(f"--workers {args.workers}: must be in [1, 256]")
    out = outfolder.usable(Path(args.out) if args.out else Path("results") / sw["name"])
    with outfolder.hold(out):
        if args.retry_failed:
            for err in (out / "points").glob("p*/error.json"):
                err.unlink()
        run_sweep(Path(args.sweep), out, scheduler=args.scheduler, workers=args.workers, progress=not args.quiet)
    print(f"sweep {sw['name']}: {len(sw['points'])} points -> {out}/results.csv")
    return 0


def cmd_tradeoff(args) -> int:
    from .tradeoff import default_ladder, load_ladder, run_tradeoff
    case = load_case(args.case)      # refuses a bad base case before any work
    for name in ("tolerance_m", "tolerance_lolc"):
        v = getattr(args, name)
        if not (v > 0 and v < float("inf")):
            raise UsageError(f"--{name.replace('_', '-')} {v}: must be > 0")
    ladder, ref = load_ladder(Path(args.ladder)) if args.ladder else default_ladder(args.with_cg1)
    out = outfolder.usable(Path(args.out) if args.out else Path("results") / f"{case.case.name}-tradeoff")
    with outfolder.hold(out):
        res = run_tradeoff(Path(args.case), out, ladder, ref, args.tolerance_m, args.tolerance_lolc,
                           quiet=args.quiet, cost=args.cost)
    print(f"tradeoff {case.case.name}: {len(res['rows'])} rungs -> {out}/tradeoff.md; "
          f"recommended: {res['recommended'] or 'the reference only'}")
    return 0


def cmd_scatter(args) -> int:
    """A DEM run's cycle charged again, each time with another random stream or one parcel
    nudged: the scatter of its cycles (coupling/scatter.py)."""
    from .atomic import write_json
    from .scatter import ScatterRefused, advice, measure, plan
    from .writers import ProgressWriter
    _use_threads(args)
    run = Path(args.run)
    target = Path(args.json) if args.json else run / "scatter.json"
    try:
        p = plan(run, args.cycle, args.nudge_m, args.samples, args.lead, args.vary)
    except ScatterRefused as exc:
        raise UsageError(str(exc)) from None
    if not target.parent.is_dir():
        raise UsageError(f"--json {target}: its folder {target.parent} does not exist")
    n = len(p["changes"])
    print(f"bfsim scatter: {n} sample{'s' * (n != 1)} of cycle {p['cycle']}, about {p['estimate_s'] / 60.0:.0f} min "
          "of wall time (what the run took for them)", file=sys.stderr)
    try:
        res = measure(p, lambda: [ProgressWriter(False if args.quiet else None)])
    except KeyboardInterrupt:
        print(f"bfsim scatter: interrupted; nothing written ({target} is as it was)", file=sys.stderr)
        return 130
    write_json(target, res)
    for line in advice(res):
        print(line)
    print(f"-> {target}")
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="bfsim", description="Blast-furnace throat process model")
    p.add_argument("--version", action="version", version=f"bfsim {__version__}")
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a case's charging cycles")
    r.add_argument("case", help="case file (TOML)")
    r.add_argument("--out", help="output folder (default: [output] dir, or results/<case name>)")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="continue the run in the output folder from its last dump")
    g.add_argument("--force", action="store_true", help="replace what the output folder holds")
    r.add_argument("--quiet", action="store_true", help="no progress bar (nor progress lines)")
    r.add_argument("--log-every-min", type=float, default=1.0, metavar="MIN",
                   help="when stderr is not a terminal (a log file): a plain progress line at most every MIN "
                        "minutes of wall time, and one at the end (default 1; 0: every report)")
    r.add_argument("--max-wall-min", type=float, metavar="MIN",
                   help="stop cleanly at the first dump checkpoint after MIN minutes of wall time (exit status 4); "
                        "continue with --resume")
    r.add_argument("--threads", type=int, default=1, metavar="N",
                   help="threads of the DEM kernels (default 1); the results are the same bits for any N, "
                        "and a run may be resumed with another N")
    t = sub.add_parser("tradeoff", help="run a scene along a fidelity ladder: each rung's wall time and error")
    t.add_argument("case", help="case file (TOML) of the scene")
    t.add_argument("--out", help="output folder (default results/<case name>-tradeoff)")
    t.add_argument("--ladder", help="ladder file (TOML: reference, [[rung]] name, set); default: the issue-6 ladder")
    t.add_argument("--with-cg1", action="store_true", help="add coarse-graining 1 (the reference then) to the ladder")
    t.add_argument("--tolerance-m", type=float, default=0.05, help="stock-line max error allowed [m] (default 0.05)")
    t.add_argument("--tolerance-lolc", type=float, default=0.1, help="Lo/Lc RMS error allowed (default 0.1)")
    t.add_argument("--cost", choices=("wall", "cpu"), default="wall",
                   help="rank the rungs by wall time (default) or by CPU time (fairer on a shared machine)")
    t.add_argument("--quiet", action="store_true", help="no progress bars")
    c = sub.add_parser("check", help="validate a case file without running it")
    c.add_argument("case")
    w = sub.add_parser("sweep", help="run a what-if sweep: one independent run per point")
    w.add_argument("sweep", help="sweep file (TOML), see docs/sweeps.md")
    w.add_argument("--out", help="output folder (default results/<sweep name>)")
    w.add_argument("--scheduler", help="address of a Dask distributed scheduler (default: local processes)")
    w.add_argument("--workers", type=int, help="local worker processes (default: [sweep] workers)")
    w.add_argument("--retry-failed", action="store_true", help="run again the points that failed before")
    w.add_argument("--quiet", action="store_true", help="no progress bar")
    x = sub.add_parser("scatter", help="a DEM run's cycle charged again with other random draws (or one parcel "
                                       "nudged): the scatter of its cycles, against the case's periodic tolerances")
    x.add_argument("run", help="output folder of a DEM run (bfsim run) that finished the cycle")
    x.add_argument("--cycle", type=int, help="the cycle to measure (default: the last the run finished)")
    x.add_argument("--samples", type=int, default=1, metavar="N",
                   help="charge the cycle N times, sample j with stream j, or the nudge j times (default 1); each "
                        "costs what the run took for the cycles charged")
    x.add_argument("--vary", choices=("stream", "nudge"), default="stream",
                   help="stream (default): each sample draws the cycle's random choices (the dumps' parcel order, "
                        "their slots at release) from its own stream, as the cycles of a run do; nudge: the same "
                        "draws, the cycle's first released parcel moved (--nudge-m), the heap's chaos alone")
    x.add_argument("--nudge-m", type=float, metavar="M",
                   help="with --vary nudge: move the parcel M metres along x, M times j in sample j (default 1e-6; "
                        "0: charge the cycle as it was, the check that every figure is then 0)")
    x.add_argument("--lead", type=int, default=0, metavar="L",
                   help="make the change L cycles before the cycle measured, so that it reaches the bed the cycle "
                        "lands on too (default 0: the run's own bed); each sample then costs L + 1 cycles")
    x.add_argument("--json", metavar="FILE", help="where to write the figures (default RUN/scatter.json)")
    x.add_argument("--threads", type=int, default=1, metavar="N", help="threads of the DEM kernels (default 1)")
    x.add_argument("--quiet", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    try:
        return {"run": cmd_run, "check": cmd_check, "sweep": cmd_sweep, "tradeoff": cmd_tradeoff,
                "scatter": cmd_scatter}[args.cmd](args)
    except (CaseError, UsageError, RestoreError, outfolder.FolderError) as exc:
        print(f"bfsim: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("bfsim: interrupted; resume with --resume", file=sys.stderr)
        return 130
    except OSError as exc:
        if exc.errno not in WRITE_ERRNOS:
            raise
        where = f" {exc.filename}" if exc.filename else ""
        if exc.errno in ACCESS_ERRNOS:   # met in a write or a read: the file is named, not the act
            said, fix = f"access refused{where and ' to' + where}", "fix the permissions"
        else:
            said, fix = f"cannot write{where}", "free space"
        print(f"bfsim: {said}: {exc.strerror or exc}.  Every file written before is complete (each is "
              f"replaced whole, never in part); {fix} and continue with --resume", file=sys.stderr)
        return 5


# the errors of a full disk, a quota, a read-only file system, a file too large (only writes
# meet them), and of a forbidden file or folder (a write or a read): exit 5
ACCESS_ERRNOS = frozenset(getattr(errno, n) for n in ("EACCES", "EPERM") if hasattr(errno, n))
WRITE_ERRNOS = ACCESS_ERRNOS | frozenset(getattr(errno, n) for n in ("ENOSPC", "EDQUOT", "EROFS", "EFBIG")
                                         if hasattr(errno, n))


if __name__ == "__main__":
    sys.exit(main())
