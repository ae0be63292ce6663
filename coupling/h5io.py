"""HDF5 files: the per-dump checkpoint and the consolidated run file.

Every dataset carries a `units` attribute; the root carries the code version,
the case text and its SHA-256, the RNG seed and the package versions.  A
checkpoint holds one dump: its record (JSON), the stock line, the cell fields
and the whole state needed to go on (`/state`).  The run file `run.h5` holds
a group per dump (`/dumps/00001`, ...), a group per cycle and the final
`/state`, so it restarts a run too.  Files are written to a temporary name
and renamed into place, so a killed run never leaves half a file.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import tempfile
from pathlib import Path

import h5py
import numpy as np

from charging.dem.atomic import fault_point  # noqa: F401  (h5io.fault_point: the restart tests' hook)
from cases.loader import resolved_json

from .records import nan_for_none

UNIT_SUFFIXES = {"_m": "m", "_m2": "m2", "_m3": "m3", "_kg": "kg", "_s": "s", "_kg_m3": "kg/m3", "_pa": "Pa",
                 "_m_s": "m/s", "_deg": "deg"}
DIMENSIONLESS = {"porosity", "shape_factor", "ore_fraction", "burden_fraction", "interior_fraction", "xi",
                 "lo_lc", "o_c", "lo_lc_se"}


def unit_of(name: str) -> str:
    """The unit of a dataset from its name's suffix (names carry units, DESIGN.md)."""
    for suffix in sorted(UNIT_SUFFIXES, key=len, reverse=True):
        if name.endswith(suffix):
            return UNIT_SUFFIXES[suffix]
    if name in DIMENSIONLESS:
        return "1"
    return "-"  # ids and counts


def package_versions() -> dict[str, str]:
    return dict(_package_versions())


@functools.lru_cache(maxsize=1)
def _package_versions() -> dict[str, str]:
    # read once per process: importlib.metadata parses every package's METADATA, about 16 ms a
    # checkpoint, which was a sixth of a sweep point's time
    import importlib.metadata as md
    out = {}
    for pkg in ("bfsim", "numpy", "scipy", "numba", "h5py", "pyvista", "fipy"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def case_sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def write_root_attrs(f: h5py.File, case, version: str) -> None:
    f.attrs["code_version"] = version
    f.attrs["case_text"] = case.text
    f.attrs["case_resolved"] = resolved_json(case)   # the case as this code read it (defaults filled in)
    f.attrs["case_sha256"] = case_sha256(case.text)
    f.attrs["case_path"] = case.path
    f.attrs["seed"] = case.case.seed
    f.attrs["package_versions"] = json.dumps(package_versions())


def put(group: h5py.Group, name: str, data) -> None:
    arr = np.asarray(data)
    kw = {}
    if arr.ndim >= 1 and arr.size >= 64:
        kw = dict(compression="gzip", shuffle=True, chunks=arr.shape)
    ds = group.create_dataset(name, data=arr, **kw)
    ds.attrs["units"] = unit_of(name)


def put_dict(group: h5py.Group, arrays: dict) -> None:
    for k, v in arrays.items():
        put(group, k, v)


def atomic_h5(path: Path):
    """Context manager: an h5py.File on a temporary name, renamed onto `path` on success."""
    return _AtomicH5(Path(path))


class _AtomicH5:
    def __init__(self, path: Path):
        self.path = path

    def __enter__(self) -> h5py.File:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".tmp", dir=self.path.parent)
        os.close(fd)
        self.tmp = Path(tmp)
        self.f = h5py.File(self.tmp, "w")
        return self.f

    def __exit__(self, exc_type, exc, tb):
        try:
            self.f.close()             # a full disk can fail here, at the last flush
        except BaseException:
            self.tmp.unlink(missing_ok=True)
            raise
        if exc_type is not None:
            self.tmp.unlink(missing_ok=True)
            return False
        fault_point("before_rename")
        try:
            os.replace(self.tmp, self.path)
        except BaseException:
            self.tmp.unlink(missing_ok=True)
            raise
        return False


def write_checkpoint(path: Path, case, version: str, record: dict, state: dict, cells: dict | None,
                     grid_edges: tuple | None, extra: dict | None = None) -> None:
    with atomic_h5(path) as f:
        write_root_attrs(f, case, version)
        f.attrs["record"] = json.dumps(record)
        f.attrs["extra"] = json.dumps(extra or {})
        _write_state(f.create_group("state"), state)
        if cells is not None:
            g = f.create_group("cells")
            put(g, "r_edges_m", grid_edges[0])
            put(g, "z_edges_m", grid_edges[1])
            put_dict(g, cells)


def _write_state(g: h5py.Group, state: dict) -> None:
    for k, v in state.items():
        if isinstance(v, (dict, list, str)) or v is None:
            g.attrs[k] = json.dumps(v)
        else:
            put(g, k, v)


def read_state(g: h5py.Group) -> dict:
    out = {k: json.loads(v) for k, v in g.attrs.items()}
    for k in g:
        out[k] = g[k][()]
    return out


def read_checkpoint(path: Path) -> dict:
    with h5py.File(path, "r") as f:
        return {"case_sha256": f.attrs["case_sha256"], "record": json.loads(f.attrs["record"]),
                "extra": json.loads(f.attrs["extra"]), "state": read_state(f["state"])}


def consolidate(path: Path, case, version: str, checkpoints: list[Path], cycles: list[dict], final_state: dict,
                summary: dict, static_cells: tuple | None = None) -> None:
    """Write run.h5: a group per dump copied from the checkpoints, per-cycle figures, the final state."""
    with atomic_h5(path) as out:
        write_root_attrs(out, case, version)
        out.attrs["summary"] = json.dumps(summary)
        dumps = out.create_group("dumps")
        for cp in checkpoints:
            with h5py.File(cp, "r") as f:
                rec = json.loads(f.attrs["record"])
                g = dumps.create_group(f"{rec['dump']:05d}")
                g.attrs["record"] = f.attrs["record"]
                for name in ("cycle", "dump", "material", "mass_kg", "volume_m3", "layer_volume_m3", "time_s"):
                    g.attrs[name] = rec[name]
                put(g, "surface_radii_m", rec["surface"]["radii_m"])
                put(g, "surface_z_m", rec["surface"]["z_m"])
                if "filled_below_m" in rec["surface"]:  # checkpoints written before 76ffd83 lack it
                    put(g, "surface_filled_below_m", rec["surface"]["filled_below_m"])
                for k in ("tops_z_m", "layer_material", "layer_dump", "layer_cycle"):
                    f.copy(f["state"][k], g, name=k)
                shift = f["state"].get("layer_size_shift")
                if shift is not None and np.any(shift[()] != 0.0):   # heap segregation's σ (layers × nodes)
                    f.copy(shift, g, name="layer_size_shift")
                if "cells" in f:
                    f.copy(f["cells"], g, name="cells")
        cyc = out.create_group("cycles")
        for rec in cycles:
            g = cyc.create_group(f"{rec['cycle']:05d}")
            g.attrs["record"] = json.dumps(rec)
            put(g, "radii_m", summary["radii_m"])
            put(g, "lo_lc", nan_for_none(rec["lo_lc"]))
            put(g, "o_c", nan_for_none(rec["o_c"]))
            if "lo_lc_se" in rec:     # the DEM path: Lo/Lc's standard error from the polar cells
                put(g, "lo_lc_se", nan_for_none(rec["lo_lc_se"]))
            g.attrs["missing"] = ("NaN where the cycle's coke at that radius is thinner than summary.json's "
                                  "lo_lc_min_coke_m (1 mm; on the DEM path also dem.lo_lc_min_coke_parcels coke "
                                  "parcel diameters)")
        if static_cells is not None and static_cells[2] is not None:
            g = out.create_group("static/cells")
            put(g, "r_edges_m", static_cells[0])
            put(g, "z_edges_m", static_cells[1])
            put_dict(g, static_cells[2])
        _write_state(out.create_group("state"), final_state)
