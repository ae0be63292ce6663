"""VTK output for ParaView: axisymmetric cell fields, stock lines, particles, .pvd series.

Geometry convention: the axisymmetric (r, z) half-plane is written with r along x,
z along z and y = 0. Every file is written atomically (temporary file in the target
folder, then ``os.replace``), so a reader never sees a half-written file.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pyvista as pv

from .atomic import atomic_write as _atomic

__all__ = ["write_cells", "write_polylines", "write_pvd", "PvdSeries", "write_points"]

_VTK_EXTS = {".vtk", ".vtu", ".vts", ".vtp", ".vtr", ".vti", ".pvd", ""}


# --------------------------------------------------------------------------- helpers


def _with_ext(path: str | os.PathLike, ext: str) -> Path:
    """Force the extension ``ext``; a non-VTK suffix (``run.t1.5``) is kept and ``ext`` appended."""
    p = Path(path)
    if p.suffix.lower() == ext:
        return p
    if p.suffix.lower() in _VTK_EXTS:
        return p.with_suffix(ext)
    return p.with_name(p.name + ext)


def _save(mesh: pv.DataSet, path: Path) -> Path:
    return _atomic(path, lambda tmp: mesh.save(tmp, binary=True))


def _as_array(name: str, values) -> np.ndarray:
    """Array for VTK: bool -> uint8, integers/floats keep their dtype, no object arrays."""
    a = np.asarray(values)
    if a.dtype == bool:
        a = a.astype(np.uint8)
    if not (np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)):
        raise TypeError(f"field {name!r}: unsupported dtype {a.dtype}")
    return np.ascontiguousarray(a)


def _edges(name: str, edges) -> np.ndarray:
    e = np.asarray(edges, dtype=float)
    if e.ndim != 1 or e.size < 2 or not np.all(np.isfinite(e)) or np.any(np.diff(e) <= 0):
        raise ValueError(f"{name} must be a 1-D, finite, strictly increasing array of >= 2 edges")
    return e


# --------------------------------------------------------------------------- cell fields


def write_cells(
    path: str | os.PathLike,
    r_edges_m,
    z_edges_m,
    cell_fields: Mapping[str, np.ndarray],
    revolve_segments: int = 0,
    revolve_deg: float = 360.0,
) -> Path:
    """Write cell fields of an axisymmetric (r, z) grid; return the real path written.

    ``cell_fields`` values are (nr, nz) scalars or (nr, nz, 2) vectors in (r, z) components.
    ``revolve_segments == 0``: ``.vtu`` of the half-plane (x = r, y = 0, z), vectors as
    (v_r, 0, v_z). ``revolve_segments = n > 0``: ``.vts`` of the grid revolved about z over
    ``revolve_deg`` in n segments; scalars repeated, vectors rotated to
    (v_r cos t, v_r sin t, v_z) at each segment's centre angle t.
    """
    r_e = _edges("r_edges_m", r_edges_m)
    z_e = _edges("z_edges_m", z_edges_m)
    if r_e[0] < 0:
        raise ValueError("r_edges_m must be >= 0")
    nr, nz = r_e.size - 1, z_e.size - 1

    fields: dict[str, np.ndarray] = {}
    for name, values in cell_fields.items():
        a = _as_array(name, values)
        if a.shape not in ((nr, nz), (nr, nz, 2)):
            raise ValueError(f"field {name!r}: shape {a.shape}, expected ({nr}, {nz}) or ({nr}, {nz}, 2)")
        fields[name] = a

    n = int(revolve_segments)
    if n < 0:
        raise ValueError("revolve_segments must be >= 0")

    if n == 0:
        path = _with_ext(path, ".vtu")
        # Points (i, k) -> index i + (nr+1)*k; quads counter-clockwise seen from -y.
        rr, zz = np.meshgrid(r_e, z_e, indexing="ij")
        pts = np.column_stack([rr.ravel(order="F"), np.zeros(rr.size), zz.ravel(order="F")])
        i, k = np.meshgrid(np.arange(nr), np.arange(nz), indexing="ij")
        i, k = i.ravel(order="F"), k.ravel(order="F")
        p0 = i + (nr + 1) * k
        quads = np.column_stack([np.full(p0.size, 4), p0, p0 + 1, p0 + 1 + (nr + 1), p0 + (nr + 1)])
        mesh = pv.UnstructuredGrid(quads.ravel(), np.full(p0.size, pv.CellType.QUAD, np.uint8), pts)
        for name, a in fields.items():
            if a.ndim == 3:
                v = np.zeros((nr, nz, 3), dtype=np.result_type(a.dtype, np.float32))
                v[..., 0], v[..., 2] = a[..., 0], a[..., 1]
                mesh.cell_data[name] = v.reshape(-1, 3, order="F")
            else:
                mesh.cell_data[name] = a.ravel(order="F")
        return _save(mesh, path)

    if not 0.0 < revolve_deg <= 360.0:
        raise ValueError("revolve_deg must be in (0, 360]")
    path = _with_ext(path, ".vts")
    t_e = np.linspace(0.0, np.deg2rad(revolve_deg), n + 1)
    t_c = 0.5 * (t_e[:-1] + t_e[1:])
    R, T, Z = np.meshgrid(r_e, t_e, z_e, indexing="ij")  # (nr+1, n+1, nz+1), i fastest in VTK
    mesh = pv.StructuredGrid(R * np.cos(T), R * np.sin(T), Z)
    for name, a in fields.items():
        if a.ndim == 3:
            v = np.empty((nr, n, nz, 3), dtype=np.result_type(a.dtype, np.float32))
            vr, vz = a[:, None, :, 0], a[:, None, :, 1]
            v[..., 0] = vr * np.cos(t_c)[None, :, None]
            v[..., 1] = vr * np.sin(t_c)[None, :, None]
            v[..., 2] = vz
            mesh.cell_data[name] = v.reshape(-1, 3, order="F")
        else:
            mesh.cell_data[name] = np.broadcast_to(a[:, None, :], (nr, n, nz)).ravel(order="F")
    return _save(mesh, path)


# --------------------------------------------------------------------------- polylines / points


def write_polylines(
    path: str | os.PathLike,
    lines: Sequence[tuple[np.ndarray, np.ndarray]],
    line_data: Mapping[str, np.ndarray] | None = None,
    point_data: Mapping[str, Sequence[np.ndarray]] | None = None,
) -> Path:
    """Write one polyline per (r_m, z_m) pair (points at (r, 0, z)) to a ``.vtp``.

    ``line_data`` arrays have one value (or row) per line (cell data); ``point_data``
    gives, per name, one array per line with one value (or row) per point.
    """
    path = _with_ext(path, ".vtp")
    pts, conn, counts = [], [], []
    start = 0
    for j, (r, z) in enumerate(lines):
        r = np.asarray(r, dtype=float).ravel()
        z = np.asarray(z, dtype=float).ravel()
        if r.shape != z.shape or r.size == 0:
            raise ValueError(f"line {j}: r and z must be non-empty and the same length")
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(z))):
            raise ValueError(f"line {j}: non-finite coordinates")
        pts.append(np.column_stack([r, np.zeros_like(r), z]))
        conn.append(np.concatenate([[r.size], np.arange(start, start + r.size)]))
        counts.append(r.size)
        start += r.size

    if pts:
        mesh = pv.PolyData(np.vstack(pts), lines=np.concatenate(conn).astype(np.int64))
    else:
        mesh = pv.PolyData()
    for name, values in (line_data or {}).items():
        a = _as_array(name, values)
        if a.shape[:1] != (len(counts),):
            raise ValueError(f"line_data {name!r}: {a.shape[:1]} values for {len(counts)} lines")
        mesh.cell_data[name] = a
    for name, per_line in (point_data or {}).items():
        if len(per_line) != len(counts):
            raise ValueError(f"point_data {name!r}: {len(per_line)} arrays for {len(counts)} lines")
        parts = [_as_array(name, v) for v in per_line]
        for j, (a, c) in enumerate(zip(parts, counts)):
            if a.shape[:1] != (c,):
                raise ValueError(f"point_data {name!r}, line {j}: {a.shape[:1]} values for {c} points")
        if parts:
            mesh.point_data[name] = np.concatenate(parts)
    return _save(mesh, path)


def write_points(
    path: str | os.PathLike,
    xyz_m,
    point_data: Mapping[str, np.ndarray] | None = None,
) -> Path:
    """Write particles as a ``.vtp`` of vertices at ``xyz_m`` (n, 3) with point data
    (e.g. ``radius_m`` (n,), ``velocity_m_s`` (n, 3), ``material_id`` (n,) int)."""
    path = _with_ext(path, ".vtp")
    xyz = np.asarray(xyz_m, dtype=float).reshape(-1, 3)
    mesh = pv.PolyData(xyz) if len(xyz) else pv.PolyData()
    for name, values in (point_data or {}).items():
        a = _as_array(name, values)
        if a.shape[:1] != (len(xyz),):
            raise ValueError(f"point_data {name!r}: {a.shape[:1]} values for {len(xyz)} points")
        if len(xyz):
            mesh.point_data[name] = a
    return _save(mesh, path)


# --------------------------------------------------------------------------- .pvd collections


def _rel(pvd: Path, file: str | os.PathLike) -> str:
    """File name as stored in the pvd: relative to the pvd's folder, forward slashes."""
    f = Path(file)
    if f.is_absolute():
        f = Path(os.path.relpath(f, pvd.parent.resolve()))
    return f.as_posix()


def write_pvd(path: str | os.PathLike, entries: Sequence[tuple[float, str]]) -> Path:
    """Write a ParaView Collection (``.pvd``) of (time_s, file) entries, in the given order.

    Files are relative to the pvd's folder (absolute paths are made relative).
    """
    path = _with_ext(path, ".pvd")
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    for t, f in entries:
        ET.SubElement(coll, "DataSet", timestep=repr(float(t)), group="", part="0", file=_rel(path, f))
    ET.indent(root)
    data = ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"
    return _atomic(path, lambda tmp: tmp.write_text(data, encoding="utf-8"))


def read_pvd(path: str | os.PathLike) -> list[tuple[float, str]]:
    """The (time_s, file) entries of a ``.pvd`` (``[]`` if it does not exist)."""
    path = Path(path)
    if not path.exists():
        return []
    root = ET.parse(path).getroot()
    return [(float(d.get("timestep", "0")), d.get("file", "")) for d in root.iter("DataSet")]


class PvdSeries:
    """A ``.pvd`` held in memory: entries are added as files are written and the collection is
    rewritten (atomically) when its writer chooses, not after every entry: a rewrite costs
    O(entries), so rewriting after each would cost O(n^2) over a run (coupling/schedule.py)."""

    def __init__(self, path: str | os.PathLike):
        self.path = _with_ext(path, ".pvd")
        self.entries = {f: t for t, f in read_pvd(self.path)}   # file (relative) -> time_s
        self.dirty = False

    def add(self, time: float, file: str | os.PathLike) -> None:
        """Add (time, file), replacing an entry with the same file name."""
        name = _rel(self.path, file)
        self.entries.pop(name, None)
        self.entries[name] = float(time)
        self.dirty = True

    def write(self) -> Path:
        """Rewrite the collection, entries sorted by time."""
        self.dirty = False
        return write_pvd(self.path, sorted(((t, f) for f, t in self.entries.items()), key=lambda e: e[0]))
