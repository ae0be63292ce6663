"""Particle output for ParaView: one ``.vtp`` per frame and a ``.pvd`` time series.

    writer = ParticleWriter("out/dem", every_s=0.01)     # or every_steps=500
    writer.run(engine, 20000)        # advances the engine, writing a frame whenever one is due
    # or, in a scene's own loop:   engine.run(k); writer.maybe_write(engine)

Layout (the folder may be moved: the .pvd names its pieces relative to itself)::

    out/dem/particles.pvd
    out/dem/particles_frames/particles_000000.vtp, particles_000001.vtp, ...

Each ``.vtp`` is a PolyData of the particle centres (one vertex per particle), in pid order
(creation order, the same in every frame), with point arrays

    radius_m (m), velocity_m_s (m/s, 3 components), omega_rad_s (rad/s, 3 components),
    material (int32, index into ContactRegistry.materials), dump_id (int32), pid (int64),
    frozen (uint8, 1 = not integrated)

and field arrays ``time_s`` (simulated time, s) and ``step`` (steps done).  The ``.pvd``
lists every frame with its simulated time in seconds (``timestep`` attribute).  Both are
written atomically (temporary file + ``os.replace``): the ``.vtp`` first, then the
``.pvd`` that names it, so a reader never finds a frame listed that is not complete.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pyvista as pv
from vtkmodules.util.numpy_support import numpy_to_vtk

from .atomic import atomic_write, atomic_write_text

#: point arrays of a frame: name -> (Particles attribute, dtype)
POINT_ARRAYS = {
    "radius_m": ("radius_m", np.float64),
    "velocity_m_s": ("velocity_m_s", np.float64),
    "omega_rad_s": ("omega_rad_s", np.float64),
    "material": ("material", np.int32),
    "dump_id": ("dump_id", np.int32),
    "pid": ("pid", np.int64),
    "frozen": ("frozen", np.uint8),
}


def particles_polydata(particles, time_s: float = 0.0, step: int = 0) -> pv.PolyData:
    """The particles as PolyData of vertices with the POINT_ARRAYS, in pid order."""
    order = np.argsort(particles.pid, kind="stable")
    mesh = pv.PolyData(np.ascontiguousarray(particles.position_m[order], dtype=np.float64))
    for name, (attr, dtype) in POINT_ARRAYS.items():
        values = np.ascontiguousarray(getattr(particles, attr)[order], dtype=dtype)
        if len(values):
            mesh.point_data[name] = values
        else:   # pyvista refuses empty arrays; VTK takes them (an empty frame keeps its arrays)
            arr = numpy_to_vtk(values, deep=True)
            arr.SetName(name)
            mesh.GetPointData().AddArray(arr)
    mesh.field_data["time_s"] = np.array([float(time_s)])
    mesh.field_data["step"] = np.array([int(step)], np.int64)
    return mesh


def write_vtp(path: str | os.PathLike, particles, time_s: float = 0.0, step: int = 0) -> Path:
    """One frame, written atomically."""
    mesh = particles_polydata(particles, time_s, step)
    return atomic_write(Path(path), lambda tmp: mesh.save(tmp, binary=True))


def pvd_text(entries: list[tuple[float, str]]) -> str:
    """A ParaView collection listing (time [s], relative file) pairs."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    for t, rel in entries:
        lines.append(f'    <DataSet timestep="{float(t)!r}" group="" part="0" file="{rel}"/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    return "\n".join(lines)


def read_pvd(path: str | os.PathLike) -> list[tuple[float, str]]:
    """(time [s], file as written, relative to the .pvd) of every entry of a collection."""
    root = ET.parse(path).getroot()
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


class ParticleWriter:
    """Frames of an engine's particles on a schedule, gathered in one .pvd.

    ``every_steps`` N: a frame at every step count k·N (k = 0, 1, ...).  ``every_s`` Δt: a
    frame at the first step whose time reaches k·Δt.  Give one of them (or neither, and
    call ``write`` yourself).  ``resume=True`` keeps the entries of an existing .pvd that
    lie before the engine's time at the first write (a restarted run continues its
    series; frames at or after that time are replaced).
    """

    def __init__(self, folder: str | os.PathLike, name: str = "particles", every_steps: int | None = None,
                 every_s: float | None = None, resume: bool = False):
        if every_steps is not None and every_s is not None:
            raise ValueError("ParticleWriter: give every_steps or every_s, not both")
        if every_steps is not None and not (int(every_steps) == every_steps and every_steps >= 1):
            raise ValueError(f"ParticleWriter: every_steps = {every_steps} must be an integer >= 1")
        if every_s is not None and not (math.isfinite(every_s) and every_s > 0.0):
            raise ValueError(f"ParticleWriter: every_s = {every_s} must be finite and > 0")
        if not name or "/" in name or "\\" in name:
            raise ValueError(f"ParticleWriter: name = {name!r} must be a plain file stem")
        self.folder = Path(folder)
        self.name = name
        self.every_steps = None if every_steps is None else int(every_steps)
        self.every_s = None if every_s is None else float(every_s)
        self.pvd_path = self.folder / f"{name}.pvd"
        self.frames_dir = f"{name}_frames"
        self.entries: list[tuple[float, str]] = []
        self._steps: list[int] = []
        self._pending_resume = bool(resume) and self.pvd_path.exists()
        if self._pending_resume:
            self.entries = read_pvd(self.pvd_path)
            self._steps = [-1] * len(self.entries)
        self._k: int | None = None   # index of the next scheduled frame

    # ---- schedule ----------------------------------------------------------------------
    def _due_step(self, k: int, dt_s: float) -> int | None:
        if self.every_steps is not None:
            return k * self.every_steps
        if self.every_s is not None:
            return max(0, math.ceil(k * self.every_s / dt_s * (1.0 - 1e-12)))
        return None

    def next_step(self, engine) -> int | None:
        """Step count at which the next frame is due (None: no schedule)."""
        if self.every_steps is None and self.every_s is None:
            return None
        if self._k is None:   # first call: the first instant at or after the engine's step
            k = 0
            while self._due_step(k, engine.dt_s) < engine.steps_done:
                k += 1
            self._k = k
        return self._due_step(self._k, engine.dt_s)

    def due(self, engine) -> bool:
        nxt = self.next_step(engine)
        return nxt is not None and engine.steps_done >= nxt

    def maybe_write(self, engine) -> Path | None:
        """Write a frame if one is due; returns its path or None."""
        return self.write(engine) if self.due(engine) else None

    def run(self, engine, steps: int) -> None:
        """``engine.run(steps)`` in pieces that end on the scheduled steps, writing each frame."""
        end = engine.steps_done + int(steps)
        self.maybe_write(engine)
        while engine.steps_done < end:
            nxt = self.next_step(engine)
            stop = end if nxt is None else min(end, max(nxt, engine.steps_done + 1))
            engine.run(stop - engine.steps_done)
            self.maybe_write(engine)

    # ---- frames ------------------------------------------------------------------------
    def write(self, engine) -> Path:
        """A frame of the engine's particles now, then the updated .pvd (both atomic)."""
        t, step = float(engine.time_s), int(engine.steps_done)
        if self._pending_resume:   # a restarted run replaces the frames from its time on
            keep = [k for k, (tk, _) in enumerate(self.entries) if tk < t - 0.5 * engine.dt_s]
            self.entries = [self.entries[k] for k in keep]
            self._steps = [self._steps[k] for k in keep]
            self._pending_resume = False
        if self._steps and self._steps[-1] == step:   # same step again: replace that frame
            self.entries.pop()
            self._steps.pop()
        rel = f"{self.frames_dir}/{self.name}_{len(self.entries):06d}.vtp"
        path = write_vtp(self.folder / rel, engine.particles, t, step)
        self.entries.append((t, rel))
        self._steps.append(step)
        atomic_write_text(self.pvd_path, pvd_text(self.entries))
        if self.every_steps is not None or self.every_s is not None:
            self.next_step(engine)
            while self._due_step(self._k, engine.dt_s) <= step:
                self._k += 1
        return path
