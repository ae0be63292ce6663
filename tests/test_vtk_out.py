"""Read-back tests for coupling.vtk_out (pyvista)."""

import numpy as np
import pytest
import pyvista as pv

from coupling import vtk_out

R_EDGES = np.array([0.0, 0.5, 1.2, 2.0, 3.1])  # non-uniform, nr = 4
Z_EDGES = np.array([0.0, 0.3, 0.8, 1.0, 1.6, 2.5, 3.0])  # nz = 6
NR, NZ = R_EDGES.size - 1, Z_EDGES.size - 1
RC = 0.5 * (R_EDGES[:-1] + R_EDGES[1:])
ZC = 0.5 * (Z_EDGES[:-1] + Z_EDGES[1:])
RCG, ZCG = np.meshgrid(RC, ZC, indexing="ij")  # (nr, nz)


def _fields():
    return {
        "code": RCG * 1000.0 + ZCG,
        "material_id": (np.arange(NR)[:, None] * 10 + np.arange(NZ)[None, :]).astype(np.int32),
        "velocity_m_s": np.stack([RCG, -ZCG], axis=-1),  # (v_r, v_z)
    }


def _no_temp_files(folder):
    assert not [p.name for p in folder.iterdir() if ".tmp" in p.name]


def test_half_plane_cells_land_on_right_cells(tmp_path):
    out = vtk_out.write_cells(tmp_path / "cells.vtk", R_EDGES, Z_EDGES, _fields())
    assert out == tmp_path / "cells.vtu" and out.exists()
    _no_temp_files(tmp_path)
    m = pv.read(out)
    assert isinstance(m, pv.UnstructuredGrid)
    assert m.n_cells == NR * NZ
    c = m.cell_centers().points
    np.testing.assert_allclose(c[:, 1], 0.0)
    # the field encodes its own cell centre: x must be r, z must be z
    code = m.cell_data["code"]
    np.testing.assert_allclose(code, c[:, 0] * 1000.0 + c[:, 2])
    mid = m.cell_data["material_id"]
    assert np.issubdtype(mid.dtype, np.integer)
    i = np.searchsorted(R_EDGES, c[:, 0]) - 1
    k = np.searchsorted(Z_EDGES, c[:, 2]) - 1
    np.testing.assert_array_equal(mid, i * 10 + k)
    v = m.cell_data["velocity_m_s"]
    assert v.shape == (NR * NZ, 3)
    np.testing.assert_allclose(v, np.column_stack([c[:, 0], 0 * c[:, 0], -c[:, 2]]))
    # increasing with r means increasing with x
    assert np.corrcoef(c[:, 0], code)[0, 1] > 0.99
    np.testing.assert_allclose(m.bounds, [0.0, 3.1, 0.0, 0.0, 0.0, 3.0])
    assert np.all(m.compute_cell_sizes(length=False, volume=False)["Area"] > 0)


def test_revolved_grid_cells_volume_and_vectors(tmp_path):
    n = 64
    out = vtk_out.write_cells(tmp_path / "rev", R_EDGES, Z_EDGES, _fields(), revolve_segments=n)
    assert out == tmp_path / "rev.vts"
    _no_temp_files(tmp_path)
    m = pv.read(out)
    assert isinstance(m, pv.StructuredGrid)
    assert m.n_cells == NR * n * NZ
    vol = m.compute_cell_sizes(length=False, area=False)["Volume"]
    assert np.all(vol >= 0)
    expected = np.pi * R_EDGES[-1] ** 2 * (Z_EDGES[-1] - Z_EDGES[0])
    assert abs(vol.sum() - expected) / expected < 0.02
    c = m.cell_centers().points
    rc = np.hypot(c[:, 0], c[:, 1])
    # cell centres of polygonal cells sit slightly inside r_centre: compare by cell index
    i = np.searchsorted(R_EDGES, rc) - 1
    k = np.searchsorted(Z_EDGES, c[:, 2]) - 1
    np.testing.assert_allclose(m.cell_data["code"], RC[i] * 1000.0 + ZC[k])
    assert np.issubdtype(m.cell_data["material_id"].dtype, np.integer)
    np.testing.assert_array_equal(m.cell_data["material_id"], i * 10 + k)
    v = m.cell_data["velocity_m_s"]
    t = np.arctan2(c[:, 1], c[:, 0])
    np.testing.assert_allclose(v[:, 0], RC[i] * np.cos(t), atol=1e-9)
    np.testing.assert_allclose(v[:, 1], RC[i] * np.sin(t), atol=1e-9)
    np.testing.assert_allclose(v[:, 2], -ZC[k])


def test_revolved_sector(tmp_path):
    out = vtk_out.write_cells(tmp_path / "sec.vtu", R_EDGES, Z_EDGES, {"code": _fields()["code"]},
                              revolve_segments=8, revolve_deg=90.0)
    assert out.suffix == ".vts"
    m = pv.read(out)
    assert m.n_cells == NR * 8 * NZ
    c = m.cell_centers().points
    assert np.all(c[:, 0] > 0) and np.all(c[:, 1] > 0)


def test_write_cells_rejects_bad_shape(tmp_path):
    with pytest.raises(ValueError):
        vtk_out.write_cells(tmp_path / "x", R_EDGES, Z_EDGES, {"bad": np.zeros((NZ, NR))})
    with pytest.raises(ValueError):
        vtk_out.write_cells(tmp_path / "x", R_EDGES[::-1], Z_EDGES, {})
    assert list(tmp_path.iterdir()) == []


def test_polylines(tmp_path):
    lines = [
        (np.array([0.0, 1.0, 2.0]), np.array([2.0, 2.1, 2.3])),
        (np.array([0.0, 0.5, 1.5, 2.5]), np.array([2.5, 2.4, 2.6, 2.9])),
    ]
    out = vtk_out.write_polylines(
        tmp_path / "stock",
        lines,
        line_data={"material_id": np.array([1, 2]), "dump": np.array([0, 1]), "layer": [3, 4]},
        point_data={"thickness_m": [np.array([0.1, 0.2, 0.3]), np.array([1.0, 2.0, 3.0, 4.0])]},
    )
    assert out == tmp_path / "stock.vtp"
    _no_temp_files(tmp_path)
    m = pv.read(out)
    assert m.n_cells == 2 and m.n_points == 7 and m.n_lines == 2
    np.testing.assert_array_equal(m.cell_data["material_id"], [1, 2])
    assert np.issubdtype(m.cell_data["dump"].dtype, np.integer)
    np.testing.assert_allclose(m.points[:3], [[0, 0, 2.0], [1, 0, 2.1], [2, 0, 2.3]])
    np.testing.assert_allclose(m.point_data["thickness_m"], [0.1, 0.2, 0.3, 1, 2, 3, 4])
    # second cell uses points 3..6
    conn = m.lines
    assert list(conn) == [3, 0, 1, 2, 4, 3, 4, 5, 6]
    with pytest.raises(ValueError):
        vtk_out.write_polylines(tmp_path / "bad", lines, line_data={"x": np.arange(3)})


def test_points(tmp_path):
    rng = np.random.default_rng(0)
    xyz = rng.random((50, 3))
    vel = rng.random((50, 3))
    out = vtk_out.write_points(
        tmp_path / "particles_0001.vtp",
        xyz,
        {"radius_m": np.full(50, 0.01), "velocity_m_s": vel, "material_id": np.arange(50) % 3},
    )
    _no_temp_files(tmp_path)
    m = pv.read(out)
    assert m.n_points == 50 and m.n_verts == 50
    np.testing.assert_allclose(m.points, xyz)
    np.testing.assert_allclose(m.point_data["velocity_m_s"], vel)
    assert np.issubdtype(m.point_data["material_id"].dtype, np.integer)
    empty = vtk_out.write_points(tmp_path / "empty", np.zeros((0, 3)), {"radius_m": np.zeros(0)})
    assert pv.read(empty).n_points == 0


def test_pvd_series_reads_back_with_times(tmp_path):
    sub = tmp_path / "cells"
    files = []
    for j in range(3):
        f = vtk_out.write_cells(sub / f"cells_{j:04d}", R_EDGES, Z_EDGES, {"code": _fields()["code"] + j})
        files.append(f.relative_to(tmp_path).as_posix())
    times = [0.0, 0.5, 1.25]
    pvd = vtk_out.write_pvd(tmp_path / "cells.pvd", list(zip(times, files)))
    _no_temp_files(tmp_path)
    reader = pv.get_reader(pvd)
    np.testing.assert_allclose(reader.time_values, times)
    reader.set_active_time_value(1.25)
    m = reader.read()
    block = m[0] if isinstance(m, pv.MultiBlock) else m
    np.testing.assert_allclose(block.cell_data["code"], (RCG * 1000.0 + ZCG).ravel(order="F") + 2)


def test_pvd_series(tmp_path):
    """Entries added to a PvdSeries, written, and read back by a new one (a resumed run) and
    by ParaView's reader."""
    pvd = tmp_path / "series.pvd"
    series = vtk_out.PvdSeries(pvd)
    for j, t in enumerate([0.0, 1.0, 2.0]):
        f = vtk_out.write_points(tmp_path / "p" / f"p_{j}", np.full((2, 3), t), {})
        series.add(t, f)  # absolute file -> stored relative
    assert series.dirty and not pvd.exists()       # nothing written until asked
    series.write()
    again = vtk_out.PvdSeries(pvd)
    again.add(1.5, "p/p_1.vtp")  # same file name: replaced, not duplicated
    again.write()
    _no_temp_files(tmp_path)
    entries = vtk_out.read_pvd(pvd)
    assert entries == [(0.0, "p/p_0.vtp"), (1.5, "p/p_1.vtp"), (2.0, "p/p_2.vtp")]
    np.testing.assert_allclose(pv.get_reader(pvd).time_values, [0.0, 1.5, 2.0])
    assert "<Collection>" in pvd.read_text() and 'type="Collection"' in pvd.read_text()


def test_atomic_write_replaces_and_cleans_up(tmp_path, monkeypatch):
    target = vtk_out.write_points(tmp_path / "a.vtp", np.zeros((1, 3)), {})
    before = target.read_bytes()

    def boom(self, *a, **k):
        open(a[0], "wb").write(b"partial")
        raise RuntimeError("disk full")

    monkeypatch.setattr(pv.PolyData, "save", boom)
    with pytest.raises(RuntimeError):
        vtk_out.write_points(tmp_path / "a.vtp", np.ones((3, 3)), {})
    assert target.read_bytes() == before  # old file intact
    assert [p.name for p in tmp_path.iterdir()] == ["a.vtp"]
