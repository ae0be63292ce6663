"""Checkpoints of the DEM charger: at the end of a dump (the run's checkpoint) and inside one
(every `dem.checkpoint_every_min` of wall time and at the `--max-wall-min` deadline), so that
a killed or stopped run continues bit for bit (charging.dem.state for the engine).
`Restartable` is a mixin of charging.dem_charger.DemCharger.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, fields
from pathlib import Path

import h5py
import numpy as np

from . import stop_request
from .dem.atomic import atomic_write, fault_point
from .dem.particles import Particles
from cases.loader import resolved_json

#: the Particles arrays saved for the bank (all of them: a banked parcel returns exactly)
BANK_FIELDS = tuple(f.name for f in fields(Particles))


class DumpInterrupted(Exception):
    """A dump stopped at the wall-time deadline after writing its in-dump checkpoint."""


class ResumeRefused(ValueError):
    """An in-dump checkpoint this code cannot continue faithfully (a user error: exit 2)."""


@dataclass
class DumpProgress:
    """Where a dump is, at a chunk boundary: all an in-dump checkpoint needs besides the
    engine and the charger (the chunk loops of charge_dump continue from it bit for bit)."""
    dump_no: int
    phase: str                 # "chute" (walls mode stream), "stream" (trajectory), "settle"
    order: np.ndarray          # class index per parcel, release order
    dens: np.ndarray           # density per class [kg/m3]
    t: float = 0.0             # the dump's simulated time [s]
    k: int = 0                 # parcels released
    psteps: int = 0            # moving particle-steps so far
    steps0: int = 0            # engine steps at the dump's start
    wall_before_s: float = 0.0  # wall time spent on this dump before the checkpoint [s]
    backlog: int = 0
    stream_s: float = 0.0      # end of the stream (settle phase) [s]
    driver_t0_s: float = math.nan   # engine time the chute program started at (walls mode)
    driver_az0_deg: float = 0.0
    holds: int = 0             # release intervals the stream waited for its zone to clear (trajectory)
    held_s: float = 0.0        # how long the stream has waited since its last release [s]
    peak_overlap: float = 0.0  # the largest contact overlap / smaller radius of the dump so far
    stream_az0_rad: float = math.nan   # the chute's azimuth at the dump's start (a gated sector stream)


@dataclass
class DemDumpStats:
    parcels_inserted: int
    steps: int
    particle_steps: int
    wall_s: float
    frozen: int
    simulated_s: float
    release_holds: int = 0     # release intervals the stream waited (trajectory mode, DemCharger._release)
    max_overlap_ratio: float = 0.0   # the dump's largest contact overlap / smaller radius (dem.overlap_guard stops above)


class Restartable:
    """The in-dump checkpoint and the restart of DemCharger (its engine, bank, rng, stats,
    mass counters, mid_stem, mid_every_s, deadline and _resume)."""

    def _maybe_mid(self, pg: DumpProgress, wall0: float) -> None:
        """At a chunk boundary: write the in-dump checkpoint every mid_every_s of wall time,
        and at the deadline, or on a stop request (stop_request: SIGTERM, Ctrl-C), write it and
        stop the dump (DumpInterrupted)."""
        if self.mid_stem is None:
            return
        now = time.perf_counter()
        late = (self.deadline is not None and now >= self.deadline) or stop_request.requested()
        if not late and not (self.mid_every_s > 0.0 and now - self._last_mid >= self.mid_every_s):
            return
        pg.wall_before_s = now - wall0
        pg.peak_overlap = float(self.engine.peak_overlap[0])
        self.save_mid(pg)
        self._last_mid = time.perf_counter()
        fault_point(f"after_mid_checkpoint_{pg.dump_no}")
        if late:
            why = f"on {stop_request.reason()}" if stop_request.requested() else "at the wall-time limit"
            raise DumpInterrupted(f"dump {pg.dump_no} stopped {why} at t = {pg.t:.3f} s "
                                  f"of the dump, {pg.k} of {len(pg.order)} parcels released")

    def mid_paths(self):
        return Path(f"{self.mid_stem}_engine.h5"), Path(f"{self.mid_stem}_charger.h5")

    def check_progress(self, prog: dict, dump_no: int, eng_path: Path, ch_path: Path) -> None:
        """Raise ResumeRefused if in-dump checkpoint `ch_path` (its progress `prog`) cannot be
        continued by this charger; called by `load_mid` before anything is restored.  The
        mixin's own accepts every checkpoint; a charger with such a constraint overrides it."""

    def save_mid(self, pg: DumpProgress) -> None:
        """The in-dump checkpoint: the engine (charging.dem.state) first, then the charger
        and the dump's progress, which names the engine's step count (both atomic)."""
        eng_path, ch_path = self.mid_paths()
        saved = self.save(eng_path)
        prog = {k: v for k, v in vars(pg).items() if k not in ("order", "dens")}
        steps = int(self.engine.steps_done)

        def write(tmp):
            with h5py.File(tmp, "w") as f:
                f.attrs["engine_steps_done"] = steps
                f.attrs["case_text"] = self.case.text
                f.attrs["case_resolved"] = resolved_json(self.case)   # as this code read it (a resume compares it)
                f.attrs["progress"] = json.dumps(prog)
                f.create_dataset("order", data=pg.order)
                f.create_dataset("dens", data=pg.dens)
                g = f.create_group("charger")
                for k, v in saved.items():
                    if isinstance(v, dict):
                        g.attrs[k] = json.dumps(v)
                    else:
                        g.create_dataset(k, data=np.asarray(v))
        atomic_write(ch_path, write)

    def load_mid(self, dump_no: int) -> bool:
        """Before charging dump `dump_no` on a resumed run: continue it from its in-dump
        checkpoint if there is one for that dump (True), else start it afresh (False)."""
        if self.mid_stem is None:
            return False
        eng_path, ch_path = self.mid_paths()
        if not (eng_path.exists() and ch_path.exists()):
            return False
        from .dem.state import read_header
        with h5py.File(ch_path, "r") as f:
            prog = json.loads(f.attrs["progress"])
            if prog["dump_no"] != dump_no or int(f.attrs["engine_steps_done"]) != read_header(eng_path)["steps_done"]:
                return False
            order, dens = f["order"][()], f["dens"][()]
            g = f["charger"]
            saved = {k: json.loads(v) for k, v in g.attrs.items()}
            saved.update({k: g[k][()] for k in g})
        self.check_progress(prog, dump_no, eng_path, ch_path)   # before anything is restored
        self.restore(eng_path, saved)
        self._resume = DumpProgress(order=order, dens=dens, **prog)
        return True

    def drop_mid(self) -> None:
        """After a dump's own checkpoint: the in-dump one is stale."""
        if self.mid_stem is not None:
            for path in self.mid_paths():
                path.unlink(missing_ok=True)

    # ---- restart -------------------------------------------------------------------
    def save(self, path) -> dict:
        """Write the engine state (charging.dem.state, atomic) to `path`; returns the
        charger's own state, for the run's checkpoint (arrays and a JSON-able dict)."""
        from .dem.state import rng_state_json, save_state
        if self.engine is None:
            return {"dem_scalars": {"started": False}}
        save_state(path, self.engine, rng=self.rng)
        bank = {f"dem_bank_{name}": getattr(self.bank, name) for name in BANK_FIELDS}
        return {**bank, "dem_case_material": self.case_material, "dem_slow_s": self.slow_s,
                "dem_support": self.support.astype(np.uint8),
                "dem_scalars": {"started": True, "mass_initial_kg": self.mass_initial_kg,
                                "mass_inserted_kg": self.mass_inserted_kg, "mass_removed_kg": self.mass_removed_kg,
                                "azimuth_rad": self.azimuth_rad, "rng": rng_state_json(self.rng),
                                "chute_tilt_deg": getattr(self, "chute_tilt_deg", None),
                                "max_backlog": getattr(self, "max_backlog", 0),
                                "stats": [vars(st) for st in self.stats]}}

    def restore(self, path, saved: dict) -> None:
        """Continue from a checkpoint written by `save` (bit for bit, see charging.dem.state)."""
        from .dem import threads as dem_threads
        from .dem.state import restore_engine, rng_from_json
        sc = saved["dem_scalars"]
        if not sc.get("started"):
            return
        self.engine = restore_engine(path, self.registry, self._walls(), template=self._template(),
                                     sector=self.sector, parallel=dem_threads.parallel())
        # the case's guard, not the saved one: --resume may raise it (coupling/cli.py, _check_resumable)
        self.engine.overlap_guard = self.case.dem.overlap_guard
        self.case_material = np.asarray(saved["dem_case_material"], np.int64).copy()
        self.slow_s = np.asarray(saved["dem_slow_s"], float).copy()
        self.support = np.asarray(saved["dem_support"], np.uint8).astype(bool)
        if "dem_bank_pid" in saved:
            self.bank = Particles(**{name: np.ascontiguousarray(np.asarray(saved[f"dem_bank_{name}"]),
                                                                dtype=getattr(Particles.empty(), name).dtype)
                                     for name in BANK_FIELDS})
        self.mass_initial_kg = float(sc["mass_initial_kg"])
        self.mass_inserted_kg = float(sc["mass_inserted_kg"])
        self.mass_removed_kg = float(sc["mass_removed_kg"])
        self.azimuth_rad = float(sc["azimuth_rad"])
        if sc.get("chute_tilt_deg") is not None:
            self.chute_tilt_deg = float(sc["chute_tilt_deg"])
        self.max_backlog = int(sc.get("max_backlog", 0))
        self.rng = rng_from_json(sc["rng"])
        self.stats = [DemDumpStats(**st) for st in sc["stats"]]
