"""Writers called by the Simulation after every dump: checkpoint, VTK, summary, progress, plots.

Each has `start(sim)`, `after_dump(sim, record, cells, cycle_record)` and
`finish(sim, summary)`.  All files are written atomically.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from . import h5io, records
from .atomic import write_json
from .grid import layer_groups
from .schedule import WallShare

CHECKPOINTS = "checkpoints"


def checkpoint_path(out: Path, dump_no: int) -> Path:
    return out / CHECKPOINTS / f"dump_{dump_no:05d}.h5"


def dem_state_path(out: Path, dump_no: int) -> Path:
    """The DEM engine's state after a dump (charging.dem.state), beside the run checkpoint."""
    return out / CHECKPOINTS / f"dem_{dump_no:05d}.h5"


def mid_checkpoint_stem(out: Path) -> Path:
    """The DEM's in-dump checkpoint: <stem>_engine.h5 and <stem>_charger.h5 (dem_charger)."""
    return out / CHECKPOINTS / "dem_mid"


def latest_checkpoint(out: Path) -> Path | None:
    found = sorted((out / CHECKPOINTS).glob("dump_*.h5"))
    return found[-1] if found else None


def resumable_checkpoint(out: Path, dem: bool) -> tuple[Path | None, list[tuple[Path, str]]]:
    """(checkpoint, skipped): the newest checkpoint a run in `out` can resume from, and
    (path, why) of each file passed over as unreadable (charging.dem.atomic.unreadable_h5).

    A checkpoint qualifies if it and every checkpoint before it read in full (run.h5 is
    consolidated from them all at the end), and, for a DEM run (`dem`), its DEM state
    (dem_NNNNN.h5) too where there is one (a checkpoint from before the engine started has
    none).  The run then goes on from the last good one and writes the later ones again; a
    deterministic run writes them as they were."""
    from charging.dem.atomic import unreadable_h5
    good: list[Path] = []
    skipped: list[tuple[Path, str]] = []
    for cp in sorted((out / CHECKPOINTS).glob("dump_*.h5")):
        why = unreadable_h5(cp)
        if why is not None:
            skipped.append((cp, why))
            break
        good.append(cp)
    while good and dem:
        state = dem_state_path(out, int(good[-1].stem.split("_")[1]))
        why = unreadable_h5(state) if state.exists() else None
        if why is None:
            break
        skipped.append((state, why))
        good.pop()
    return (good[-1] if good else None), skipped


def drop_unreadable_mid(charger) -> str | None:
    """Remove the DEM's in-dump checkpoint if it cannot be read in full, and say so (None if
    there is none, or it reads): its dump then starts again from the dump checkpoint before
    it, the same run, only longer."""
    from charging.dem.atomic import unreadable_h5
    paths = [p for p in charger.mid_paths() if p.exists()]
    bad = [(p, why) for p in paths if (why := unreadable_h5(p)) is not None]
    if not bad:
        return None
    for p in paths:
        p.unlink()
    return f"the in-dump checkpoint {bad[0][0]} cannot be read ({bad[0][1]}); its dump starts again from its beginning"


class Writer:
    def start(self, sim):
        pass

    def after_dump(self, sim, record, cells, cycle_record):
        pass

    def after_static(self, sim, cycle_record, cells):
        """A run without dumps (a given bed): called once with its cell fields."""

    def flush(self, sim):
        """Write now what a schedule has put off (the model stopped the run: coupling.cli)."""

    def finish(self, sim, summary):
        pass


def checkpoint_history(out: Path, dumps_done: int) -> tuple[list, list]:
    """(dump records, cycle records) of the run in ``out`` up to dump ``dumps_done``, gathered
    from its checkpoints in order.

    A checkpoint holds only the records made since the checkpoint before it (state attributes
    ``new_dump_records``, ``new_cycle_records``), so that writing one costs the same at dump
    20,000 as at dump 2; one written before 2026-12-24 holds them all (``dump_records``,
    ``cycle_records``) and is taken whole.  A record already held (a dump written again after a
    resume) is kept once.  Raises ValueError if a dump's record is missing."""
    import h5py
    import json
    dumps: list = []
    cycles: list = []

    def take(held: list, new: list, key: str):
        for rec in new:
            if rec[key] == len(held) + 1:
                held.append(rec)
            elif rec[key] > len(held) + 1:
                raise ValueError(f"no checkpoint holds the record of {key} {len(held) + 1}")

    for cp in sorted((out / CHECKPOINTS).glob("dump_*.h5")):
        if int(cp.stem.split("_")[1]) > dumps_done:
            break
        with h5py.File(cp, "r") as f:
            a = f["state"].attrs
            if "dump_records" in a:
                dumps, cycles = json.loads(a["dump_records"]), json.loads(a["cycle_records"])
            else:
                take(dumps, json.loads(a["new_dump_records"]), "dump")
                take(cycles, json.loads(a["new_cycle_records"]), "cycle")
    if len(dumps) != dumps_done:
        raise ValueError(f"the checkpoints hold the records of {len(dumps)} dumps, not {dumps_done}")
    return dumps, cycles


class CheckpointWriter(Writer):
    """checkpoints/dump_NNNNN.h5 after every dump; run.h5 (consolidated, restartable) at the end.

    Each checkpoint holds the run's state and the dump and cycle records made since the
    checkpoint before it (checkpoint_history gathers them on --resume), so a checkpoint's size
    and the time to write it do not grow with the run's length."""

    def __init__(self, out: Path, every: str = "dump"):
        self.out = out
        self.every = every     # "dump"; "cycle": only after a cycle's last dump; "end": the last dump only (sweep points)
        self.saved_dumps = self.saved_cycles = 0   # records already in a checkpoint

    def start(self, sim):
        self.saved_dumps, self.saved_cycles = len(sim.state.dumps), len(sim.state.cycles)

    def after_dump(self, sim, record, cells, cycle_record):
        from . import __version__
        if self.every == "cycle" and cycle_record is None and not sim.finished:
            return
        if self.every == "end" and not sim.finished:
            return
        g = sim.model.grid
        save = getattr(sim.model.charger, "save", None)
        if save is not None:   # the DEM engine first: a checkpoint never names a missing engine file
            sim.state.charger_state = save(dem_state_path(self.out, record["dump"]))
        st = sim.state
        state = st.to_dict(history=False)
        state.update(new_dump_records=st.dumps[self.saved_dumps:], new_cycle_records=st.cycles[self.saved_cycles:])
        h5io.write_checkpoint(checkpoint_path(self.out, record["dump"]), sim.model.case, __version__, record,
                              state, cells, (g.r_edges_m, g.z_edges_m))
        self.saved_dumps, self.saved_cycles = len(st.dumps), len(st.cycles)
        drop = getattr(sim.model.charger, "drop_mid", None)
        if drop is not None:   # the dump is checkpointed: its in-dump checkpoint is stale
            drop()
        h5io.fault_point("after_checkpoint")

    def finish(self, sim, summary):
        from . import __version__
        cps = sorted((self.out / CHECKPOINTS).glob("dump_*.h5"))
        g = sim.model.grid
        static = (g.r_edges_m, g.z_edges_m, sim.last_cells) if sim.total_dumps == 0 else None
        h5io.consolidate(self.out / "run.h5", sim.model.case, __version__, cps, sim.state.cycles,
                         sim.state.to_dict(), summary, static_cells=static)


class SummaryWriter(Writer):
    """summary.json: after a dump when its WallShare schedule says so (coupling/schedule.py;
    after every dump of a short run), and always at the end and at a stop."""

    def __init__(self, out: Path, every: str = "dump"):
        self.out = out
        self.every = every     # "dump", or "end": only the final summary (sweep points)
        self.schedule = WallShare()
        self.pending = None    # the summary after the last dump, not yet written

    def after_dump(self, sim, record, cells, cycle_record):
        if self.every == "end":
            return
        self.pending = sim.summary()     # O(1) but for the JSON: the lists are the run's own
        if self.schedule.due():
            with self.schedule.timed():
                write_json(self.out / "summary.json", self.pending)
            self.pending = None

    def flush(self, sim):
        """The summary as of the last dump done (the model stopped the run inside the next)."""
        if self.pending is not None:
            write_json(self.out / "summary.json", self.pending)
            self.pending = None

    def finish(self, sim, summary):
        write_json(self.out / "summary.json", summary)


VTK_SERIES = ("cells", "stocklines", "particles")


class VtkWriter(Writer):
    """vtk/cells_NNNNN.vtu (or .vts revolved), vtk/stocklines_NNNNN.vtp, vtk/particles_NNNNN.vtp
    after each dump, and their collections cells.pvd, stocklines.pvd, particles.pvd, rewritten
    when a WallShare schedule says so (after every dump of a short run) and at the end."""

    def __init__(self, out: Path, revolve_segments: int = 0):
        self.out = out
        self.revolve = revolve_segments
        self.schedule = WallShare()
        self.series = {}

    def start(self, sim):
        from . import vtk_out
        self.series = {k: vtk_out.PvdSeries(self.out / f"{k}.pvd") for k in VTK_SERIES}
        vdir = self.out / "vtk"
        if sim.state.dumps and vdir.is_dir():
            # a resumed run: every file of its dumps, whether a killed run's last .pvd lists it or not
            files = {f.stem: f for f in vdir.iterdir()}
            for rec in sim.state.dumps:
                for k, series in self.series.items():
                    f = files.get(f"{k}_{rec['dump']:05d}")
                    if f is not None:
                        series.add(rec["time_s"], f.resolve())

    def after_dump(self, sim, record, cells, cycle_record):
        self._write(sim, record["dump"], record["time_s"], cells)
        if self.schedule.due():
            with self.schedule.timed():
                self.flush(sim)

    def after_static(self, sim, cycle_record, cells):
        self._write(sim, 0, 0.0, cells)

    def flush(self, sim):
        for series in self.series.values():
            if series.dirty:
                series.write()

    def finish(self, sim, summary):
        self.flush(sim)

    def _write(self, sim, n: int, t: float, cells):
        from . import vtk_out
        vdir = self.out / "vtk"
        if cells is not None:
            g = sim.model.grid
            path = vtk_out.write_cells(vdir / f"cells_{n:05d}.vtu", g.r_edges_m, g.z_edges_m, cells,
                                       revolve_segments=self.revolve)
            self.series["cells"].add(t, path.resolve())  # stored relative to the .pvd
        b = sim.state.burden
        lines, mat, dump, cyc = [], [], [], []
        for first, last in layer_groups(b):
            z = b.tops[last]
            lines.append((b.radii(z), z))
            mat.append(b.info[first].material)
            dump.append(b.info[first].dump)
            cyc.append(b.info[first].cycle)
        eng = getattr(sim.model.charger, "engine", None)
        if eng is not None and sim.model.case.dem.particle_output:
            from charging.dem.output import write_vtp
            ppath = write_vtp(vdir / f"particles_{n:05d}.vtp", sim.model.charger.all_particles(), t, eng.steps_done)
            self.series["particles"].add(t, ppath.resolve())
        path = vtk_out.write_polylines(vdir / f"stocklines_{n:05d}.vtp", lines,
                                       line_data={"material": np.array(mat, np.int32),
                                                  "dump": np.array(dump, np.int32),
                                                  "cycle": np.array(cyc, np.int32)})
        self.series["stocklines"].add(t, path.resolve())


class ProgressWriter(Writer):
    """A progress bar per dump on stderr; plain lines when stderr is not a terminal.

    enabled: True a bar, False nothing, None (the default) a bar on a terminal and otherwise
    a line at most every ``every_s`` of wall time, within a DEM dump (simulated seconds) and at
    the dumps' ends, and one at the last dump's end (coupling/progress_lines.py), so that a run
    logged to a file shows where it is.
    """

    def __init__(self, enabled: bool | None = None, every_s: float = 60.0, file=None):
        self.file = sys.stderr if file is None else file
        self.enabled = self.file.isatty() if enabled is None else enabled
        self.plain = enabled is None and not self.enabled
        self.every_s = every_s
        self.bar = None
        self.inner = None
        self.lines = None

    def start(self, sim):
        if self.plain:
            self._start_lines(sim)
            return
        if not self.enabled:
            return
        from tqdm import tqdm
        self.bar = tqdm(total=sim.total_dumps, initial=sim.state.dumps_done, unit="dump", file=self.file,
                        desc=sim.model.case.case.name, dynamic_ncols=True)
        if hasattr(sim.model.charger, "progress"):   # the DEM: simulated time within the dump
            self.inner = None

            def report(info):
                if self.inner is None:
                    self.inner = tqdm(total=round(info["dump_s"], 1), unit="s", file=self.file, position=1,
                                      desc="  dump (simulated s)", dynamic_ncols=True, leave=False)
                self.inner.n = min(round(info["simulated_s"], 1), self.inner.total)
                self.inner.set_postfix_str(_dem_postfix(info))
                self.inner.refresh()

            sim.model.charger.progress = report

    def _start_lines(self, sim):
        from .progress_lines import ProgressLines
        self.lines = ProgressLines(sim.model.case.case.name, every_s=self.every_s, file=self.file)
        self.dumps = ProgressLines(sim.model.case.case.name, every_s=self.every_s, file=self.file)
        self.dumps.begin(sim.state.dumps_done)
        self.total = sim.total_dumps
        if hasattr(sim.model.charger, "progress"):
            def report(info):
                self.lines.report(info["simulated_s"], info["dump_s"], "s",
                                  f"dump {sim.state.dumps_done + 1}/{self.total}, {_dem_postfix(info)}")

            sim.model.charger.progress = report

    def after_dump(self, sim, record, cells, cycle_record):
        if self.lines is not None:
            self.lines.restart()            # the next dump's simulated seconds: a rate of their own
            self.dumps.report(sim.state.dumps_done, self.total, "dumps",
                              f"cycle {record['cycle']}/{sim.model.case.case.cycles} dump {record['dump_in_cycle']} "
                              f"{record['material']} done", fmt="d", final=sim.state.dumps_done == self.total)
            return
        if self.inner is not None:
            self.inner.close()
            self.inner = None
        if self.bar is not None:
            self.bar.set_postfix_str(f"cycle {record['cycle']}/{sim.model.case.case.cycles} "
                                     f"dump {record['dump_in_cycle']} {record['material']}")
            self.bar.update(1)

    def finish(self, sim, summary):
        if self.bar is not None:
            self.bar.close()


def _dem_postfix(info: dict) -> str:
    return (f"{info['parcels']:,} parcels ({info['frozen']:,} frozen), "
            f"{info['inserted']:,}/{info['to_insert']:,} in")


class WarningWriter(Writer):
    """Prints each dump's warnings to stderr as they happen (also under --quiet)."""

    def after_dump(self, sim, record, cells, cycle_record):
        for w in record["warnings"]:
            print(f"bfsim: warning: cycle {record['cycle']} dump {record['dump_in_cycle']}: {w}", file=sys.stderr)

    def after_static(self, sim, cycle_record, cells):
        for w in cycle_record["warnings"]:
            print(f"bfsim: warning: the given bed: {w}", file=sys.stderr)


def folder_bytes(folder: Path) -> int:
    """The size of every file under ``folder``."""
    return sum(f.stat().st_size for f in folder.rglob("*") if f.is_file())


class DiskWriter(Writer):
    """Warns, once, when the output folder's growth so far, carried on to the run's last dump,
    would need more room than its disk has free.

    Checked after the 4th, 16th, 64th, ... dump of this run (each check walks the folder, so
    the checks cost O(n log n) over a run): the bytes written a dump so far times the dumps
    left, plus run.h5, written at the end from the checkpoints (about half again what the
    dumps wrote: README, "Outputs").  A full disk then stops the run with exit status 5, and
    --resume goes on once there is room; the warning says so early, while there is time."""

    RUN_H5_SHARE = 0.5

    def __init__(self, out: Path, file=None):
        self.out = out
        self.file = file
        self.warned = False

    def start(self, sim):
        self.first = sim.state.dumps_done
        self.start_bytes = folder_bytes(self.out) if self.out.is_dir() else 0
        self.next_check = 4

    def after_dump(self, sim, record, cells, cycle_record):
        done = sim.state.dumps_done - self.first
        if self.warned or done < self.next_check:
            return
        self.next_check *= 4
        import shutil
        per = max(folder_bytes(self.out) - self.start_bytes, 0) / done
        left = sim.total_dumps - sim.state.dumps_done
        need = per * left + self.RUN_H5_SHARE * per * sim.total_dumps
        free = shutil.disk_usage(self.out).free
        if need > free:
            self.warned = True
            print(f"bfsim: warning: at the rate so far ({per / 1e6:.2g} MB a dump) the {left} dumps left and run.h5 "
                  f"need about {need / 1e9:.3g} GB, and the disk of {self.out} has {free / 1e9:.3g} GB free: the run "
                  "will stop with exit status 5 when it is full (--resume goes on once there is room); "
                  "output.vtk = false writes about a quarter less", file=self.file or sys.stderr)


LEGEND_CYCLES = 12    # more cycles than this are drawn against a colour bar (plots.plot_cycle_curves)


class PlotWriter(Writer):
    """section.png, stock_lines.png, trajectories.png (profile path), periodic.png, lo_lc.png,
    o_c.png, gas_distribution.png, d_norm.png and d_norm_coke.png (where the ore's or the coke's
    size varies with radius: a DEM run, or heap segregation) at the end of the run."""

    def __init__(self, out: Path):
        self.out = out

    def finish(self, sim, summary):
        from . import plots
        b = sim.state.burden
        t = b.throat
        wall_r, wall_z = t.wall_polyline()
        r = np.linspace(0.0, t.max_radius_m, 400)
        layers = []
        below = records.surface_at(b, b.base_z, r)
        for first, last in layer_groups(b):
            top = records.surface_at(b, b.tops[last], r)
            layers.append({"r_m": r, "z_top_m": top, "z_bottom_m": below,
                           "material": b.materials[b.info[first].material].name, "dump": b.info[first].dump})
            below = top
        name = sim.model.case.case.name
        plots.plot_burden_section(self.out / "section.png", layers, wall_r, wall_z,
                                  title=f"{name}: burden after {sim.state.dumps_done} dumps")
        last_cycle = summary["dumps"][-1]["cycle"] if summary["dumps"] else 0
        recent = [d for d in summary["dumps"] if d["cycle"] >= max(1, last_cycle - 1)]
        if recent:
            plots.plot_stock_lines(self.out / "stock_lines.png",
                                   [(np.array(d["surface"]["radii_m"]), np.array(d["surface"]["z_m"]),
                                     f"c{d['cycle']} d{d['dump_in_cycle']} {d['material']}") for d in recent],
                                   wall_r, wall_z, title=f"{name}: stock line after each dump")
        paths = getattr(sim.model.charger, "stream_paths", None)
        if paths is not None and sim.model.case.program.dumps:     # the profile path's trajectory model
            surf = b.surface()
            plots.plot_trajectories(self.out / "trajectories.png", paths(b), b.radii(surf), surf, wall_r, wall_z,
                                    title=f"{name}: the program's stream lines onto the last stock line")
        changed = [c for c in summary["cycles"] if c.get("change_from_previous")]
        if len(changed) >= 2:   # the approach to the periodic state (coupling/periodic.py)
            names = list(changed[0]["change_from_previous"])
            plots.plot_periodic_approach(self.out / "periodic.png", [c["cycle"] for c in changed],
                                         {k: [c["change_from_previous"].get(k) for c in changed] for k in names},
                                         summary["periodic"]["tolerances"], summary["periodic"]["from_cycle"],
                                         title=f"{name}: each cycle against the one before")
        radii = np.array(summary["radii_m"])
        plotted = [("lo_lc", "Lo/Lc (-)"), ("o_c", "O/C (-)")]
        if summary["cycles"] and "gas_velocity_m_s" in summary["cycles"][0]:
            plotted.append(("gas_velocity_m_s", f"gas velocity {sim.model.case.gas.probe_depth_m:g} m under the "
                                                "surface (m/s)"))
        for key, label in plotted:
            curves = {c["cycle"]: records.nan_for_none(c[key]) for c in summary["cycles"]}
            png = self.out / ("gas_distribution.png" if key == "gas_velocity_m_s" else f"{key}.png")
            where = (f"\nwhere the cycle's coke is at least {summary['lo_lc_min_coke_m'] * 1e3:.0f} mm thick"
                     if key != "gas_velocity_m_s" else "")
            errors = ({c["cycle"]: records.nan_for_none(c["lo_lc_se"]) for c in summary["cycles"] if "lo_lc_se" in c}
                      if key == "lo_lc" else {})
            if errors:
                where += "; bars: ±1 standard error over the stock line's polar cells"
            _by_cycle(png, radii, curves, label, f"{name}: {label} by cycle{where}", errors=errors or None)
        self.d_norm(summary, name)

    def d_norm(self, summary: dict, name: str) -> None:
        """d_norm.png (the ore) and d_norm_coke.png: each cycle's d_norm per radial division after
        its last dump, over the divisions' centres, each where it differs from 1 anywhere
        (coupling/divisions.py)."""
        for key, png, what in (("d_norm_divisions", "d_norm.png", "ore"),
                               ("coke_d_norm_divisions", "d_norm_coke.png", "coke")):
            last = {d["cycle"]: d for d in summary["dumps"] if d.get(key)}
            rows = {c: records.nan_for_none(d[key]) for c, d in last.items()}
            if not any(np.nanmax(np.abs(row - 1.0), initial=0.0) > 1e-9 for row in rows.values()):
                continue
            e = np.array(next(iter(last.values()))["division_edges_m"])
            centres = 0.5 * (e[1:] + e[:-1])
            _by_cycle(self.out / png, centres, rows, f"d_norm: mean {what} diameter in the division / mean over "
                      "the divisions (-)", f"{name}: the {what}'s d_norm per radial division after each cycle's last "
                      "dump", ref=1.0)


def _by_cycle(png: Path, radii, rows: dict, label: str, title: str, ref: float | None = None,
              errors: dict | None = None) -> None:
    """One radial curve per cycle (``rows``: cycle → values over ``radii``): a legend of the cycles,
    or beyond LEGEND_CYCLES a colour bar (plots.plot_cycle_curves, without ``errors``: cycle → ±1
    error bars); nothing without cycles."""
    from . import plots
    if len(rows) > LEGEND_CYCLES:   # a colour bar, not a legend of hundreds
        plots.plot_cycle_curves(png, radii, list(rows), np.array(list(rows.values())), label, title=title)
    elif rows:
        plots.plot_curves(png, radii, {f"cycle {k}": v for k, v in rows.items()}, label, title=title, ref=ref,
                          errors=None if errors is None else {f"cycle {k}": v for k, v in errors.items()})
