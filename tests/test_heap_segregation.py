"""The profile path's radial size segregation (charging/heap_segregation.py, material key
`heap_segregation`): the ring's size shift against a plain-loop reference, the class masses it
keeps (exactly, by the divisions' own quadrature), the fractions at the extreme s = 1, the cell
fields' specific surface, the checkpoint, and the refusals."""


import numpy as np
import pytest

from cases import CaseError, loads_case
from charging.burden import Burden
from charging.heap_segregation import ring_shift, volume_integral
from coupling.grid import CellGrid, map_burden
from coupling.model import build_model
from coupling.simulation import Simulation

from .conftest import DEMO, ROOT, no_gas

SINTER_MM = (6, 8, 10, 12, 14, 16, 18, 20)            # seed 002's sinter classes
SINTER_F = (0.028, 0.087, 0.254, 0.190, 0.272, 0.113, 0.048, 0.008)


def ring_shift_numpy(xi, r_m, r_crest_m, h, s, d, f, sub=32):
    """The kernel's arithmetic in numpy (the first form of charging/heap_segregation.py)."""
    h = np.maximum(np.asarray(h, float), 0.0)
    vol = volume_integral(xi, h, np.ones_like(h))
    q = (np.arange(sub) + 0.5) / sub
    held = (h[:-1] > 0.0) | (h[1:] > 0.0)
    a, dxi = xi[:-1][held], np.diff(xi)[held]
    xs = (a[:, None] + q[None, :] * dxi[:, None]).ravel()
    w = np.interp(xs, xi, h) * xs * np.repeat(dxi, sub)
    ts = np.abs(np.interp(xs, xi, r_m) - r_crest_m)
    order = np.argsort(ts, kind="stable")
    cum = np.concatenate([[0.0], np.cumsum(w[order])])
    u = cum[np.searchsorted(ts[order], np.abs(r_m - r_crest_m), side="left")] / cum[-1]
    mid = np.cumsum(f) - 0.5 * f
    raw = np.array([s * (np.interp(u, mid, 1.0 / d) - float(f @ (1.0 / d))), s * (np.interp(u, mid, d) - float(f @ d))])
    support = h > 0.0
    support[:-1] |= h[1:] > 0.0
    support[1:] |= h[:-1] > 0.0
    raw = np.where(support, raw, 0.0)
    for row in raw:
        row -= np.where(support, volume_integral(xi, h, row) / vol, 0.0)
    return raw


def reference_shift(xi, r, r_c, h, s, d, f, sub=400):
    """ring_shift by plain loops: the mass coordinate by a finer midpoint rule, the sorted
    diameter by walking the class intervals, the means by the same fine rule."""
    n = len(xi)
    h = [max(float(v), 0.0) for v in h]
    samples = []                                  # (ξ, weight h·ξ·dξ) on a fine midpoint grid
    for i in range(n - 1):
        for j in range(sub):
            u = (j + 0.5) / sub
            x = xi[i] + u * (xi[i + 1] - xi[i])
            samples.append((i, u, x, (h[i] + u * (h[i + 1] - h[i])) * x * (xi[i + 1] - xi[i]) / sub))
    total = sum(w for *_, w in samples)
    if s <= 0.0 or total <= 0.0:
        return None
    rr = [r[i] + u * (r[i + 1] - r[i]) for i, u, _, _ in samples]
    mids, cum = [], 0.0
    for fk in f:
        mids.append(cum + 0.5 * fk)
        cum += fk

    def interp(u, ys):
        if u <= mids[0]:
            return ys[0]
        for k in range(len(mids) - 1):
            if u <= mids[k + 1]:
                return ys[k] + (u - mids[k]) / (mids[k + 1] - mids[k]) * (ys[k + 1] - ys[k])
        return ys[-1]
    inv_mean = sum(fk / dk for fk, dk in zip(f, d))
    d_mean = sum(fk * dk for fk, dk in zip(f, d))
    out = np.zeros((2, n))
    on = [h[i] > 0 or (i > 0 and h[i - 1] > 0) or (i + 1 < n and h[i + 1] > 0) for i in range(n)]
    for i in range(n):
        if on[i]:
            t = abs(r[i] - r_c)
            u = sum(w for (_, _, _, w), rs in zip(samples, rr) if abs(rs - r_c) < t) / total
            out[0, i] = s * (interp(u, [1 / dk for dk in d]) - inv_mean)
            out[1, i] = s * (interp(u, list(d)) - d_mean)
    for row in out:
        mean = sum(w * (row[i] + u * (row[i + 1] - row[i])) for i, u, _, w in samples) / total
        for i in range(n):
            if on[i]:
                row[i] -= mean
    return out


def tent(xi, r_c, half_width):
    return np.maximum(1.0 - np.abs(xi - r_c) / half_width, 0.0)


D_SINTER = np.array(SINTER_MM) * 1e-3
F_SINTER = np.array(SINTER_F) / sum(SINTER_F)


@pytest.mark.parametrize("seed", range(4))
def test_ring_shift_matches_a_plain_loop_reference(seed):
    rng = np.random.default_rng(seed)
    xi = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 9)]))
    h = np.where(rng.uniform(size=11) < 0.3, 0.0, rng.uniform(0, 1, 11))
    r_c, s = rng.uniform(0, 1), rng.uniform(0.05, 1.0)
    got = ring_shift(xi, 5.0 * xi, 5.0 * r_c, h, s, D_SINTER, F_SINTER)
    np.testing.assert_allclose(got, ring_shift_numpy(xi, 5.0 * xi, 5.0 * r_c, h, s, D_SINTER, F_SINTER),
                               rtol=1e-12, atol=1e-12 * np.abs(got).max())      # the kernel against numpy
    want = reference_shift(xi, 5.0 * xi, 5.0 * r_c, h, s, D_SINTER, F_SINTER)
    # the mass coordinate from 32 against 400 points a piece: within 2 % of the classes' span
    np.testing.assert_allclose(got[1], want[1], rtol=0, atol=0.02 * s * (D_SINTER[-1] - D_SINTER[0]))
    np.testing.assert_allclose(got[0], want[0], rtol=0, atol=0.02 * s * (1 / D_SINTER[0] - 1 / D_SINTER[-1]))


def test_the_ring_keeps_its_mean_size_and_specific_surface():
    """⟨δ⟩ = 0 over the ring's volume for both rows (exact), 0 off the ring; fines under the
    crest, coarse at the toes; at s = 1 the local sizes stay inside the classes' range but for
    the mean removed to make ⟨δ⟩ = 0 (the smoothing's and the nodes' bias)."""
    xi = np.linspace(0.0, 1.0, 41)
    h = tent(xi, 0.55, 0.3)
    vol = volume_integral(xi, h, np.ones_like(h))
    for s in (0.3, 1.0):
        sh = ring_shift(xi, 4.0 * xi, 4.0 * 0.55, h, s, D_SINTER, F_SINTER)
        for row in sh:
            assert abs(volume_integral(xi, h, row)) < 1e-14 * vol * np.abs(row).max()
        assert np.all(sh[:, xi < 0.2] == 0.0) and np.all(sh[:, xi > 0.9] == 0.0)
        on = h > 0
        crest = np.argmin(np.abs(xi - 0.55))
        d_bar = F_SINTER @ D_SINTER
        assert sh[1, crest] == sh[1, on].min() < 0.0 < sh[1, on][0]       # finest under the crest
        assert sh[1, on][-1] > 0.0 and sh[0, crest] > 0.0 > sh[0, on][0]   # coarse at the toes
        # inside the classes' range but for the mean removed (at 41 nodes and s = 1: d̄ 0.05 mm
        # beyond 20 mm; 1/d32 at the toes 47.5 against the coarsest class's 50 1/m, the bias of
        # interpolating 1/d_k between the classes' midpoints)
        slack = 0.01 * (D_SINTER[-1] - D_SINTER[0])
        assert np.all(d_bar + sh[1] >= D_SINTER[0] - slack) and np.all(d_bar + sh[1] <= D_SINTER[-1] + slack)
        inv = F_SINTER @ (1 / D_SINTER) + sh[0]
        slack = 0.04 * (1 / D_SINTER[0] - 1 / D_SINTER[-1])
        assert np.all(inv >= 1 / D_SINTER[-1] - slack) and np.all(inv <= 1 / D_SINTER[0] + slack)


@pytest.mark.parametrize("h", [np.zeros(5), np.array([0.0, 0.0, 1.0, 0.0, 0.0])])
def test_nothing_to_shift(h):
    xi = np.linspace(0.0, 1.0, 5)
    assert ring_shift(xi, xi, 0.5, h, 0.0, D_SINTER, F_SINTER) is None
    assert ring_shift(xi, xi, 0.5, h + 1.0, 1.0, [0.01], [1.0]) is None    # one class: nothing to sort
    if not h.any():
        assert ring_shift(xi, xi, 0.5, h, 1.0, D_SINTER, F_SINTER) is None


def seg_text(s: float, gas: bool = False, cycles: int = 1) -> str:
    text = DEMO.read_text() if gas else no_gas(DEMO.read_text())
    text = text.replace("cycles = 10", f"cycles = {cycles}", 1)
    for name in ("[materials.coke]", "[materials.sinter]"):
        text = text.replace(name, f"{name}\nheap_segregation = {s}", 1)
    # divisions over the whole throat, so that they hold every tonne of the cycle
    case = loads_case(text, str(DEMO))
    width = case.furnace.throat_radius_m / 7
    return text.replace("[output]", f"[output]\ndivision_width_m = {width!r}\ndivision_count = 7", 1)


def run_sim(text: str) -> Simulation:
    sim = Simulation(build_model(loads_case(text, str(DEMO))))
    sim.run()
    return sim


@pytest.mark.parametrize("s", [0.3, 1.0])
def test_a_cycle_keeps_the_ore_mean_diameter_over_the_throat(s):
    """Every ring keeps its classes' masses, so the cycle's ore (and coke) in the seven divisions, which
    cover the throat, has the sinter's mean diameter (exact quadrature: to round-off), while
    the divisions' own means spread around it."""
    sim = run_sim(seg_text(s))
    rec = sim.state.dumps[-1]
    ore = np.array(rec["division_ore_kg"])
    d = np.array([0.0 if v is None else v for v in rec["division_ore_d_mean_mm"]])
    assert rec["division_outside_kg"] < 1e-9 * ore.sum()
    sinter = sim.model.materials[sim.model.index["sinter"]]
    assert (ore @ d) / ore.sum() == pytest.approx(sinter.ore_mean_diameter_m * 1e3, rel=1e-11)
    # the coke's too, but for the coke that coke collapse moves into the mixed layer: it takes the
    # coke's mean size there, not the sizes of the slice it came from (0.05 % at s = 0.3)
    coke_d = sim.model.materials[sim.model.index["coke"]].coke_mean_diameter_m * 1e3
    for collapse, rel in ((True, 2e-3 * s), (False, 1e-11)):
        r = rec if collapse else run_sim(seg_text(s).replace("coke_collapse = true", "coke_collapse = false", 1)).state.dumps[-1]
        coke = np.array(r["division_coke_kg"])
        dc = np.array([0.0 if v is None else v for v in r["division_coke_d_mean_mm"]])
        assert (coke @ dc) / coke.sum() == pytest.approx(coke_d, rel=rel), collapse
        dn = [v for v in r["coke_d_norm_divisions"] if v is not None]
        assert max(dn) - min(dn) > 0.02 * s
    dn = [v for v in rec["d_norm_divisions"] if v is not None]
    assert max(dn) - min(dn) > 0.02 * s
    assert any(info.size_shift is not None for info in sim.state.burden.info)


def test_without_segregation_nothing_is_shifted():
    sim = run_sim(seg_text(0.0))
    assert all(info.size_shift is None for info in sim.state.burden.info)
    rec = sim.state.dumps[-1]
    assert all(v == pytest.approx(1.0, abs=1e-14) for v in rec["d_norm_divisions"] if v is not None)


def test_cell_fields_keep_the_specific_surface():
    """The cells' Σ solid/d32 with s = 1 equals that of the same bed unsegregated (the rings
    keep their classes) to the grid's resolution, while the cells' diameters spread both ways
    around the material's."""
    sim = run_sim(seg_text(1.0))
    b = sim.state.burden
    grid = CellGrid.for_throat(b.throat, 60, 80)
    seg = map_burden(b, grid)
    flat = Burden.from_arrays(b.throat, b.materials, {**b.to_arrays(), "layer_size_shift": np.zeros((len(b.tops), len(b.xi)))})
    ref = map_burden(flat, grid)

    def surface(c):
        solid = c["burden_volume_m3"] * (1 - c["porosity"])
        return np.sum(np.where(c["sauter_diameter_m"] > 0, solid / np.where(c["sauter_diameter_m"] > 0,
                                                                              c["sauter_diameter_m"], 1), 0))
    assert surface(seg) == pytest.approx(surface(ref), rel=5e-4)   # 5e-5 at 60 x 80 cells
    sinter = b.materials[sim.model.index["sinter"]]
    only = (seg["material"] == sim.model.index["sinter"]) & (seg["burden_fraction"] > 0.99)
    d = seg["sauter_diameter_m"][only]
    assert d.min() < 0.97 * sinter.sauter_diameter_m and d.max() > 1.03 * sinter.sauter_diameter_m
    stack = {}
    map_burden(b, grid, stack)
    assert stack["diameter_m"].shape[1:] == grid.shape and np.all(stack["diameter_m"] > 0)


def test_the_shift_survives_a_checkpoint(tmp_path):
    from coupling.h5io import read_state
    import h5py
    sim = run_sim(seg_text(0.5))
    a = sim.state.burden.to_arrays()
    with h5py.File(tmp_path / "s.h5", "w") as f:
        g = f.create_group("state")
        for k, v in a.items():
            g[k] = v
    with h5py.File(tmp_path / "s.h5", "r") as f:
        back = Burden.from_arrays(sim.model.throat, sim.model.materials, read_state(f["state"]))
    for p, q in zip(sim.state.burden.info, back.info):
        assert (p.size_shift is None) == (q.size_shift is None)
        if p.size_shift is not None:
            assert np.array_equal(p.size_shift, q.size_shift)
    grid = sim.model.grid
    assert np.array_equal(map_burden(back, grid)["sauter_diameter_m"],
                          map_burden(sim.state.burden, grid)["sauter_diameter_m"])


def test_a_segregated_run_resumes_to_the_bit(tmp_path):
    """2 cycles in one go, and 1 cycle then --resume to 2: the same Δp and divisions."""
    from .helpers import run_text
    text = seg_text(0.5, gas=True, cycles=2)
    a = run_text(tmp_path, "whole", text)
    for png in ("d_norm.png", "d_norm_coke.png"):                        # the sizes vary with radius
        assert (tmp_path / "whole" / png).stat().st_size > 0
    run_text(tmp_path, "cut", text.replace("cycles = 2", "cycles = 1", 1))
    b = run_text(tmp_path, "cut", text, resume=True)
    assert len(b["cycles"]) == 2
    assert a["cycles"][-1]["pressure_drop_pa"] == b["cycles"][-1]["pressure_drop_pa"]
    assert a["dumps"][-1]["d_norm_divisions"] == b["dumps"][-1]["d_norm_divisions"]


def test_refused_on_one_size_class():
    from coupling.tradeoff import with_keys
    with pytest.raises(CaseError, match=r"materials.coke.heap_segregation.*one size class"):
        with_keys(DEMO.read_text(), str(DEMO), {"materials.coke.sizes_mm": [45.0], "materials.coke.mass_fractions": [1.0],
                                                 "materials.coke.heap_segregation": 0.5})


def test_refused_on_the_dem_path():
    text = (ROOT / "cases" / "demo-dem-quick.toml").read_text()
    assert "[materials.sinter]" in text
    text = text.replace("[materials.sinter]", "[materials.sinter]\nheap_segregation = 0.3", 1)
    with pytest.raises(CaseError, match="heap_segregation.*DEM's particles segregate on their own"):
        loads_case(text, str(ROOT / "cases" / "demo-dem-quick.toml"))
