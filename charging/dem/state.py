"""The whole engine state in one HDF5 file, for restart (written atomically).

    save_state("run/dem_state.h5", engine, rng=scene_rng)
    engine = restore_engine("run/dem_state.h5", registry, walls)   # same registry and walls
    rng = load_rng("run/dem_state.h5")                              # None if none was saved

Guarantee: an engine restored from a state saved after N steps and run M steps is bit for
bit the engine run N + M steps without interruption (tests/test_dem_output.py).  That
holds because the file keeps *everything* the step loop reads: every particle array in
its current slot order (including the forces of the last evaluation, the predicted
velocities the dashpots saw and the positions at the last neighbour-list build, which
decide the next rebuild), the neighbour list as it is (CSR rows by slot, so the sums run
in the same order) with its contact history, the wall contact history and geometry, and
the step count; the restored engine is handed exactly these arrays, without a rebuild or
a force evaluation.  The list is also stored by pid (owner and partner pid of every
entry), which restore checks against the slots, so the contacts are those of the same
particle pairs.  Only scratch is not stored (the partner slots and reverse index of the
prange kernels, rebuilt from the list; the per-row sums, zeroed at every evaluation).

Layout (format ``bfsim-dem-state``, version 1; every dataset has a ``units`` attribute)::

    /                  attrs: format, format_version, steps_done, time_s, dt_s, next_pid,
                       rebuilds, gravity_m_s2, skin_m, overlap_guard, parallel,
                       viscous_kg_s, max_impact_speed_m_s, rng_state (JSON, optional)
    /particles/<name>  every Particles array (particles.ARRAYS), slot order
    /neighbours/       start, partner (slots), owner_pid, partner_pid, hist (ξ_t, ξ_r), touch
    /walls/            kind, material, geometry (walls.pack layout), hist, touch; attrs: repr
    /registry/         codes, params, attrs: material_names (checked on restore)
    /scratch/worst     largest overlap/radius per slot at the last evaluation
    /drag              the gas-drag table of the parcels in free flight (gas_drag.py), where the
                       engine has one (a state without it restores an engine without drag)
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

from . import neighbours as nbm
from .atomic import atomic_write
from .engine import Engine, NeighbourList
from .particles import ARRAYS, Particles

FORMAT = "bfsim-dem-state"
FORMAT_VERSION = 1

#: dtype and unit of every particle array
PARTICLE_ARRAYS = {
    "position_m": (np.float64, "m"), "velocity_m_s": (np.float64, "m/s"), "omega_rad_s": (np.float64, "rad/s"),
    "force_n": (np.float64, "N"), "torque_n_m": (np.float64, "N·m"), "radius_m": (np.float64, "m"),
    "mass_kg": (np.float64, "kg"), "inertia_kg_m2": (np.float64, "kg·m²"), "material": (np.int32, "-"),
    "rolling_coef": (np.float64, "1"), "frozen": (np.uint8, "-"), "position_at_build_m": (np.float64, "m"),
    "velocity_pred_m_s": (np.float64, "m/s"), "omega_pred_rad_s": (np.float64, "rad/s"),
    "dump_id": (np.int32, "-"), "pid": (np.int64, "-"),
}
assert tuple(PARTICLE_ARRAYS) == ARRAYS

_ENGINE_ATTRS = ("dt_s", "skin_m", "overlap_guard", "viscous_kg_s", "max_impact_speed_m_s")


class StateFormatError(ValueError):
    """The file is not a DEM state this code can restore, or does not fit the given registry/walls."""


def _put(g: h5py.Group, name: str, data, unit: str) -> None:
    ds = g.create_dataset(name, data=data)
    ds.attrs["units"] = unit


def rng_state_json(rng: np.random.Generator) -> str:
    """The generator's bit-generator state as JSON (its ints are exact in JSON)."""
    return json.dumps(rng.bit_generator.state)


def rng_from_json(text: str) -> np.random.Generator:
    state = json.loads(text)
    bitgen = getattr(np.random, state["bit_generator"])()
    bitgen.state = state
    return np.random.Generator(bitgen)


def save_state(path: str | os.PathLike, engine: Engine, rng: np.random.Generator | None = None) -> Path:
    """Write the engine's complete state (and a scene's rng state) to ``path``, atomically."""
    if engine._old_slot is not None:   # add/remove always rebuild at once; guard the invariant
        raise RuntimeError("save_state: the engine has a pending slot map (add/remove without rebuild)")
    p, nl = engine.particles, engine.nlist
    n = len(p)
    if not np.array_equal(engine._list_pid, p.pid):
        raise RuntimeError("save_state: the neighbour list does not match the particle slots")

    def write(tmp: Path) -> None:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["steps_done"] = int(engine.steps_done)
            f.attrs["time_s"] = float(engine.time_s)
            f.attrs["next_pid"] = int(engine.next_pid)
            f.attrs["rebuilds"] = int(engine.rebuilds)
            f.attrs["parallel"] = int(engine.parallel)
            f.attrs["gravity_m_s2"] = np.asarray(engine.gravity_m_s2, np.float64)
            for a in _ENGINE_ATTRS:
                f.attrs[a] = float(getattr(engine, a))
            f.attrs["units"] = json.dumps({"time_s": "s", "dt_s": "s", "gravity_m_s2": "m/s²", "skin_m": "m",
                                           "overlap_guard": "1 (× smaller radius)", "viscous_kg_s": "kg/s",
                                           "max_impact_speed_m_s": "m/s"})
            if rng is not None:
                f.attrs["rng_state"] = rng_state_json(rng)
            g = f.create_group("particles")
            g.attrs["count"] = n
            for name, (dtype, unit) in PARTICLE_ARRAYS.items():
                _put(g, name, np.asarray(getattr(p, name), dtype), unit)
            g = f.create_group("neighbours")
            owner = np.repeat(np.arange(n, dtype=np.int64), np.diff(nl.start))
            _put(g, "start", nl.start.astype(np.int64), "-")
            _put(g, "partner", nl.partner.astype(np.int32), "-")
            _put(g, "owner_pid", p.pid[owner], "-")
            _put(g, "partner_pid", p.pid[nl.partner], "-")
            _put(g, "hist", nl.hist, "m")
            g["hist"].attrs["columns"] = "xi_t_x, xi_t_y, xi_t_z (tangential spring), xi_r_x, xi_r_y, xi_r_z (rolling)"
            _put(g, "touch", nl.touch.astype(np.uint8), "-")
            g = f.create_group("walls")
            g.attrs["count"] = len(engine.walls)
            g.attrs["repr"] = json.dumps([repr(w) for w in engine.walls])
            _put(g, "kind", engine.wall_kind.astype(np.int32), "-")
            _put(g, "material", engine.wall_material.astype(np.int32), "-")
            _put(g, "geometry", np.asarray(engine.wall_geom, np.float64), "m, m/s, rad/s (walls.pack layout)")
            _put(g, "hist", engine.wall_hist, "m")
            _put(g, "touch", engine.wall_touch.astype(np.uint8), "-")
            g = f.create_group("registry")
            g.attrs["material_names"] = json.dumps([m.name for m in engine.registry.materials])
            _put(g, "codes", engine.registry.codes, "-")
            _put(g, "params", engine.registry.params, "SI (registry P_* slots)")
            g = f.create_group("scratch")
            _put(g, "worst", engine.worst, "1")
            if len(engine.drag):
                _put(f, "drag", engine.drag, "SI (gas_drag C_* columns)")
            if engine.sector is not None:   # the periodic sector's seam list and its springs
                g = f.create_group("sector")
                g.attrs["theta_deg"] = float(engine.sector.theta_deg)
                g.attrs["wraps"] = int(engine.sector.wraps)
                _put(g, "i", engine.seam.i.astype(np.int32), "-")
                _put(g, "j", engine.seam.j.astype(np.int32), "-")
                _put(g, "hist", engine.seam.hist, "m")
                _put(g, "touch", engine.seam.touch.astype(np.uint8), "-")
                _put(g, "i_pid", np.asarray(engine._seam_pid[0], np.int64), "-")
                _put(g, "j_pid", np.asarray(engine._seam_pid[1], np.int64), "-")

    return atomic_write(Path(path), write)


def read_header(path: str | os.PathLike) -> dict:
    """The root attributes of a state file (steps, time, Δt, ...), checked for format."""
    with h5py.File(path, "r") as f:
        return _header(f, path)


def _header(f: h5py.File, path) -> dict:
    fmt = f.attrs.get("format")
    if fmt != FORMAT:
        raise StateFormatError(f"{path}: not a DEM state file (format = {fmt!r}, expected {FORMAT!r})")
    ver = int(f.attrs.get("format_version", -1))
    if not 1 <= ver <= FORMAT_VERSION:
        raise StateFormatError(f"{path}: format_version {ver} is not in [1, {FORMAT_VERSION}] (this code)")
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in f.attrs.items()}


def load_rng(path: str | os.PathLike) -> np.random.Generator | None:
    """The scene's generator as it was when the state was saved (None if none was saved)."""
    with h5py.File(path, "r") as f:
        _header(f, path)
        text = f.attrs.get("rng_state")
    return None if text is None else rng_from_json(text)


def _pad_parts(saved: np.ndarray, shape: tuple) -> np.ndarray:
    """A state saved before the registry gained a part (the twisting code, codes[..., 4], and
    its slot, params[..., 9]) has fewer entries on the last axis; the missing ones are the
    new part switched off (0), so they are padded with zeros and then compared as usual."""
    if saved.ndim == len(shape) and saved.shape[:-1] == tuple(shape[:-1]) and saved.shape[-1] < shape[-1]:
        pad = np.zeros(saved.shape[:-1] + (shape[-1] - saved.shape[-1],), saved.dtype)
        return np.concatenate([saved, pad], axis=-1)
    return saved


def _check_registry(f: h5py.File, registry, path) -> None:
    names = json.loads(f["registry"].attrs["material_names"])
    have = [m.name for m in registry.materials]
    if names != have:
        raise StateFormatError(f"{path}: saved with materials {names}, the registry given has {have}")
    for key in ("codes", "params"):
        saved = _pad_parts(f["registry"][key][()], getattr(registry, key).shape)
        given = getattr(registry, key)
        if saved.shape != given.shape or not np.array_equal(saved, given):
            bad = np.argwhere(saved != given)[0] if saved.shape == given.shape else "shape"
            raise StateFormatError(f"{path}: the registry's {key} differ from the saved ones (first at {bad}): "
                                   "restore needs the registry the state was saved with")


def _check_walls(f: h5py.File, walls, registry, path) -> np.ndarray:
    g = f["walls"]
    kind, mat = g["kind"][()], g["material"][()]
    if len(walls) != len(kind):
        raise StateFormatError(f"{path}: saved with {len(kind)} walls, {len(walls)} given")
    for k, w in enumerate(walls):
        wk, _ = w.pack()
        if wk != kind[k] or registry.index(w.material) != mat[k]:
            raise StateFormatError(f"{path}: wall {k} ({w!r}) differs in kind or material from the saved one "
                                   f"({json.loads(g.attrs['repr'])[k]})")
    return np.ascontiguousarray(g["geometry"][()], np.float64)


def restore_engine(path: str | os.PathLike, registry, walls=(), template: Particles | None = None,
                   parallel: bool | None = None, sector=None) -> Engine:
    """An Engine in exactly the saved state (see the module docstring for the guarantee).

    ``registry`` must be the one the state was saved with (checked: materials, codes and
    parameters); ``walls`` the same kinds and materials in the same order (checked); their
    geometry comes from the file (walls moved by ``set_wall``/``set_wall_geometry`` are
    where they were).  ``template``: particles still to come (only needed when the saved
    engine holds none).  ``parallel`` None keeps the saved choice (both give the same bits).
    """
    walls = list(walls)
    with h5py.File(path, "r") as f:
        h = _header(f, path)
        _check_registry(f, registry, path)
        geom = _check_walls(f, walls, registry, path)
        parts = Particles(**{name: np.ascontiguousarray(f["particles"][name][()], dtype)
                             for name, (dtype, _u) in PARTICLE_ARRAYS.items()})
        gn = f["neighbours"]
        start = np.ascontiguousarray(gn["start"][()], np.int64)
        partner = np.ascontiguousarray(gn["partner"][()], np.int32)
        owner_pid, partner_pid = gn["owner_pid"][()], gn["partner_pid"][()]
        hist = np.ascontiguousarray(gn["hist"][()], np.float64).reshape(-1, 6)
        touch = np.ascontiguousarray(gn["touch"][()], np.uint8)
        whist = np.ascontiguousarray(f["walls"]["hist"][()], np.float64).reshape(-1, 6)
        wtouch = np.ascontiguousarray(f["walls"]["touch"][()], np.uint8)
        worst = np.ascontiguousarray(f["scratch"]["worst"][()], np.float64)
        drag = np.ascontiguousarray(f["drag"][()], np.float64) if "drag" in f else None
        seam = None
        if "sector" in f:
            gs = f["sector"]
            if sector is None or abs(float(gs.attrs["theta_deg"]) - sector.theta_deg) > 1e-12:
                raise StateFormatError(f"{path}: the state is of a {float(gs.attrs['theta_deg']):g} deg periodic "
                                       "sector; restore it with the same sector=")
            seam = (np.ascontiguousarray(gs["i"][()], np.int32), np.ascontiguousarray(gs["j"][()], np.int32),
                    np.ascontiguousarray(gs["hist"][()], np.float64).reshape(-1, 6),
                    np.ascontiguousarray(gs["touch"][()], np.uint8), int(gs.attrs["wraps"]),
                    (np.asarray(gs["i_pid"][()], np.int64), np.asarray(gs["j_pid"][()], np.int64)))
        elif sector is not None:
            raise StateFormatError(f"{path}: the state has no periodic sector; restore it without sector=")
    n, nw, e = len(parts), len(walls), len(partner)
    if len(start) != n + 1 or start[0] != 0 or start[-1] != e or np.any(np.diff(start) < 0) \
            or len(hist) != e or len(touch) != e or (e and (partner.min() < 0 or partner.max() >= n)):
        raise StateFormatError(f"{path}: the neighbour list does not fit {n} particles")
    if e and (not np.array_equal(parts.pid[partner], partner_pid)
              or not np.array_equal(np.repeat(parts.pid, np.diff(start)), owner_pid)):
        raise StateFormatError(f"{path}: the neighbour list's pids do not match its slots")
    if whist.shape != (n * nw, 6) or wtouch.shape != (n * nw,) or worst.shape != (n,):
        raise StateFormatError(f"{path}: the wall history does not fit {n} particles × {nw} walls")
    if n == 0 and template is None:
        raise StateFormatError(f"{path}: the saved engine holds no particles; give template= particles "
                               "(the sizes and materials to come) for its time step")
    probe = parts if template is None else Particles.concat([parts, template])
    par = bool(h["parallel"]) if parallel is None else bool(parallel)
    eng = Engine(Particles.empty(), registry, walls, dt_s=float(h["dt_s"]),
                 gravity_m_s2=tuple(h["gravity_m_s2"]), skin_m=float(h["skin_m"]),
                 overlap_guard=float(h["overlap_guard"]), parallel=par, viscous_kg_s=float(h["viscous_kg_s"]),
                 max_impact_speed_m_s=float(h["max_impact_speed_m_s"]), template=probe, sector=sector,
                 drag=drag)
    # hand the engine the saved arrays as they are: no rebuild, no force evaluation
    if par:
        rstart, rentry = nbm.reverse_index(start, partner, n)
        jside = np.zeros((e, 6))
    else:
        rstart, rentry, jside = np.zeros(1, np.int64), np.zeros(0, np.int32), np.zeros((0, 6))
    eng.particles = parts
    eng.nlist = NeighbourList(start, partner, hist, touch, jside, rstart, rentry, np.zeros((n, 6)),
                              np.zeros((n, 6)))
    eng._list_pid = parts.pid.copy()
    eng._old_slot = None
    if geom.shape != eng.wall_geom.shape:
        raise StateFormatError(f"{path}: wall geometry of shape {geom.shape}, expected {eng.wall_geom.shape}")
    eng.wall_geom = geom
    eng.wall_hist, eng.wall_touch, eng.worst = whist, wtouch, worst
    eng.next_pid = int(h["next_pid"])
    eng.steps_done = int(h["steps_done"])
    eng.time_s = float(h["time_s"])
    eng.rebuilds = int(h["rebuilds"])
    if seam is not None:
        from .sector import SeamList
        eng.seam = SeamList(*seam[:4])
        sector.wraps = seam[4]
        eng._seam_pid = seam[5]
    return eng
