"""Restart checkpoints of a delivery scene (``bfsim run SCENE.toml --resume``, ``--max-wall-min``).

A delivery scene at fine parcels runs for hours (seed 003's D1 at 1.5× is half an hour of CPU
here, at 1× several hours), so, like the cycle's dumps, it writes a checkpoint every
``delivery.checkpoint_every_min`` minutes of wall time and can stop cleanly at one.  A
checkpoint is taken between two calls of the chute driver, where nothing is half done, and
holds everything the run loop reads next:

* ``engine.h5``: the engine (``state.save_state``, bit for bit, with the stream's rng);
  beside it in ``scene.h5`` the engine's largest overlap so far, a run statistic it does not hold;
* ``scene.h5``: the sampling plane's records (chunk by chunk, so the delivered mass sums in
  the same order), its armed flags and last check time; the stream's drawn and inserted mass,
  its backlog and the class drawn next; the loop's phase (stream or drain), its clocks and
  counters; the wall and CPU seconds spent so far; the SHA-256 of the case text (a resumed run
  must be the same case).

Guarantee (tests/test_dem_delivery_restart.py): a run stopped at a checkpoint and resumed
gives the summary and the records of the run made without a stop, bit for bit (less the wall
and CPU seconds).  Each checkpoint is a folder ``ckpt-<steps>`` written under a hidden name and
renamed into place; the older ones are removed after it.
"""

from __future__ import annotations

import hashlib
import json
import os
import secrets
import shutil
from pathlib import Path

import h5py
import numpy as np

from cases.loader import changed_keys, default_changed, flat_keys, resolved_json

from .sampling import RECORD
from .state import load_rng, restore_engine, save_state

FORMAT = "bfsim-delivery-checkpoint"
FORMAT_VERSION = 1


class DeliveryStopped(Exception):
    """The scene stopped after writing a checkpoint (``.path``): at a limit, or on a stop request
    (charging.stop_request: SIGTERM, Ctrl-C)."""

    def __init__(self, path: Path, time_s: float):
        super().__init__(f"stopped at a checkpoint at t = {time_s:.2f} s simulated: {path}")
        self.path, self.time_s = Path(path), float(time_s)


class CheckpointError(ValueError):
    """A checkpoint that cannot be resumed (another case, another format)."""


def case_digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def latest(folder: Path) -> Path | None:
    """The newest complete checkpoint in ``folder`` (None if there is none)."""
    folder = Path(folder)
    if not folder.is_dir():
        return None
    done = [p for p in folder.glob("ckpt-*") if (p / "scene.h5").exists() and (p / "engine.h5").exists()]
    return max(done, key=lambda p: int(p.name.split("-")[1])) if done else None


def save(folder: Path, case, eng, ins, plane, loop: dict, spent: dict, driver_t0_s: float) -> Path:
    """Write checkpoint ``ckpt-<steps>`` of lab case ``case`` into ``folder`` atomically; remove
    the older ones.  It records the case text's digest and the case as this code read it
    (`cases.loader.resolved_json`: every default filled in), which `restore` checks."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    final = folder / f"ckpt-{eng.steps_done:012d}"
    tmp = folder / f".ckpt.tmp{secrets.token_hex(4)}"
    tmp.mkdir()
    try:
        save_state(tmp / "engine.h5", eng, rng=ins.rng)
        chunks = plane._chunks
        with h5py.File(tmp / "scene.h5", "w") as f:
            f.attrs["format"], f.attrs["format_version"] = FORMAT, FORMAT_VERSION
            f.attrs["case_sha256"] = case_digest(case.text)
            f.attrs["case_resolved"] = resolved_json(case)
            f.attrs["scene"] = json.dumps({
                "loop": loop, "spent": spent, "driver_t0_s": float(driver_t0_s),
                "peak_overlap": float(eng.peak_overlap[0]),   # not in the engine state (a run statistic)
                "insertion": {"t0_s": ins.t0_s, "drawn_kg": ins.drawn_kg, "inserted_kg": ins.inserted_kg,
                              "backlog_k": list(ins.backlog_k), "next_k": ins._next_k},
                "plane": {"t_prev": plane._t_prev, "z_m": plane.z_m}})
            g = f.create_group("plane")
            g["chunk_sizes"] = np.asarray([len(c["mass_kg"]) for c in chunks], np.int64)
            g["armed"] = plane._armed.astype(np.uint8)
            for name in RECORD:
                parts = [np.asarray(c[name]) for c in chunks]
                g[name] = np.concatenate(parts) if parts else np.zeros((0, 3) if name == "velocity_m_s" else 0)
        if final.exists():
            shutil.rmtree(final)
        os.rename(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    for old in folder.glob("ckpt-*"):
        if old != final:
            shutil.rmtree(old, ignore_errors=True)
    return final


def restore(path: Path, case, eng, ins, plane, template) -> tuple:
    """(engine, loop, spent, driver_t0_s) of checkpoint ``path`` of lab case ``case`` (refused,
    CheckpointError, if it is of another case text, or of the same text read with other
    defaults, naming the keys); ``ins`` and ``plane`` (fresh
    from ``delivery.build``) take their saved state, ``eng`` (fresh too) gives the registry and
    the walls the saved engine is restored into, ``template`` the stream's particles."""
    path = Path(path)
    from .atomic import unreadable_h5
    for name in ("scene.h5", "engine.h5"):
        why = unreadable_h5(path / name)
        if why is not None:        # the older checkpoints are removed as each is written: none to fall back on
            raise CheckpointError(f"{path / name}: the checkpoint cannot be read ({why}); start over with --force")
    with h5py.File(path / "scene.h5", "r") as f:
        if f.attrs.get("format") != FORMAT or int(f.attrs.get("format_version", -1)) != FORMAT_VERSION:
            raise CheckpointError(f"{path}: not a delivery checkpoint of this version")
        if f.attrs["case_sha256"] != case_digest(case.text):
            raise CheckpointError(f"{path}: the checkpoint is of another case text; start over with --force")
        if "case_resolved" in f.attrs:       # checkpoints from before 2026-12-24 hold the digest only
            ran, now = flat_keys(str(f.attrs["case_resolved"])), flat_keys(resolved_json(case))
            changed = changed_keys(ran, now)
            if changed:
                raise CheckpointError(f"{path}: the checkpoint was {default_changed(ran, now, changed)}")
        s = json.loads(f.attrs["scene"])
        g = f["plane"]
        sizes = g["chunk_sizes"][()]
        cols = {name: g[name][()] for name in RECORD}
        armed = g["armed"][()].astype(bool)
    new = restore_engine(path / "engine.h5", eng.registry, walls=eng.walls, template=template,
                         parallel=eng.parallel)       # this run's thread setting (same bits either way)
    new.peak_overlap[0] = s["peak_overlap"]
    ins.engine = new
    ins.rng = load_rng(path / "engine.h5")
    i = s["insertion"]
    ins.t0_s, ins.drawn_kg, ins.inserted_kg = i["t0_s"], i["drawn_kg"], i["inserted_kg"]
    ins.backlog_k, ins._next_k = [int(k) for k in i["backlog_k"]], i["next_k"]
    edges = np.concatenate([[0], np.cumsum(sizes)])
    plane._chunks = [{name: cols[name][a:b].copy() for name in RECORD} for a, b in zip(edges[:-1], edges[1:])]
    plane._armed = armed
    plane._t_prev = s["plane"]["t_prev"]
    return new, s["loop"], s["spent"], s["driver_t0_s"]
