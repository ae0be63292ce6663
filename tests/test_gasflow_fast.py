"""The fast path of the gas solve (own scipy.sparse assembly, numba parallel split) against FiPy's."""

import numpy as np
import pytest

from gasflow import GasProperties, mass_flux_from_normal_flow, solve_gas
from gasflow.resistance import ResistanceModel
from gasflow.scenes import cosine_inflow, inclined_layered_throat

GAS = GasProperties.top_gas(420.0)


def _layered_throat(nr=24, nz=40):
    sc = inclined_layered_throat(nr, nz)
    flux = cosine_inflow(sc["r_edges_m"], mass_flux_from_normal_flow(7000.0, np.pi * 5.4**2, GAS), 0.6)
    return dict(sc, inlet_mass_flux_kg_m2_s=flux, top_pressure_pa=2.5e5, gas=GAS)


def _demo_bed():
    """cases/demo.toml after two cycles: its mapped 40×90 grid with the layer stack, as the cycle solves it."""
    from cases import loads_case
    from coupling import records
    from coupling.model import build_model
    from coupling.simulation import Simulation

    from .conftest import DEMO, no_gas
    case = loads_case(no_gas(DEMO.read_text()).replace("cycles = 10", "cycles = 2"), str(DEMO))
    sim = Simulation(build_model(case))
    sim.run()
    gas_case = loads_case(DEMO.read_text(), str(DEMO))
    from coupling.gas_stage import GasStage
    stage = GasStage(gas_case, sim.model.grid)
    layers = {}
    cells = sim.map(layers)
    surface = records.surface_at(sim.state.burden, sim.state.burden.surface(), sim.model.grid.centres()[0])
    return stage.arguments(cells, layers, surface)


def _compare(args, **kw):
    ref = solve_gas(**args, assembly="fipy", keep_linear_system=True, **kw)
    fast = solve_gas(**args, keep_linear_system=True, **kw)
    assert ref.converged and fast.converged
    assert fast.iterations == ref.iterations and fast.method == ref.method
    # the same linear system (FiPy's matrix and right-hand side) ...
    a_ref, b_ref, _ = ref.linear_system
    a_fast, b_fast, _ = fast.linear_system
    assert abs(a_ref - a_fast).max() <= 1e-12 * abs(a_ref).max()
    assert np.max(np.abs(b_ref - b_fast)) <= 1e-12 * np.max(np.abs(b_ref))
    # ... and the same solution, to 1e-10
    drop = ref.pressure_drop_pa
    assert np.max(np.abs(fast.pressure_pa - ref.pressure_pa)) <= 1e-10 * drop
    assert abs(fast.pressure_drop_pa - drop) <= 1e-10 * drop
    for name in ("mass_flux_z_kg_m2_s", "mass_flux_r_kg_m2_s", "u_z_m_s", "probe_u_z_m_s"):
        x, y = getattr(fast, name), getattr(ref, name)
        assert np.max(np.abs(x - y)) <= 1e-10 * np.max(np.abs(y)), name
    assert abs(fast.centre_flow_index - ref.centre_flow_index) <= 1e-10
    assert fast.mass_balance_rel_error < 1e-12 and ref.mass_balance_rel_error < 1e-12
    return fast, ref


def test_fast_path_equals_fipy_on_the_demo_bed():
    fast, ref = _compare(_demo_bed())
    assert fast.flow_mask.sum() < fast.flow_mask.size      # cells outside the wall are pinned


@pytest.mark.parametrize("anisotropic", [True, False])
def test_fast_path_equals_fipy_on_a_layered_bed(anisotropic):
    _compare(_layered_throat(), anisotropic=anisotropic)


def test_fast_path_equals_fipy_with_fixed_density_and_fipy_lu():
    args = _layered_throat(12, 20)
    args["gas"] = GasProperties(420.0, 0.03, viscosity_pa_s=2.2e-5, fixed_density_kg_m3=2.1)
    _compare(args, tol=1e-10, linear_solver="fipy")


def test_parallel_split_kernel_equals_numpy():
    sc = _layered_throat(12, 20)
    sol = solve_gas(**sc)
    from gasflow.medium import build_medium
    shape = sc["porosity"].shape
    med = build_medium(shape, sc["porosity"], sc["diameter_m"], sc["shape_factor"], sc["burden_fraction"],
                       sc["interior_fraction"], GAS.viscosity, layer_fractions=sc["layer_fractions"],
                       layer_porosity=sc["layer_porosity"], layer_diameter_m=sc["layer_diameter_m"],
                       layer_shape_factor=sc["layer_shape_factor"])
    dr = np.diff(sc["r_edges_m"])
    dz = np.diff(sc["z_edges_m"])
    fast, slow = ResistanceModel(med, dr, dz, True, 1e-10), ResistanceModel(med, dr, dz, True, 1e-10)
    assert fast.n_multi > 10
    n = sol.mass_flux_r_kg_m2_s[:-1][fast.idx]
    t = sol.mass_flux_z_kg_m2_s[:, :-1][fast.idx]
    for iters in (3, 3, 5):               # first call (cold state: 8 iterations), then warm ones
        r1, rt1, x1 = fast._parallel("i", n, t, iters)
        r2, rt2, x2 = slow._parallel_numpy("i", n, t, iters)
        for p, q in ((r1, r2), (rt1, rt2), (x1, x2)):
            assert np.max(np.abs(p - q)) <= 1e-13 * np.max(np.abs(q))


@pytest.mark.parametrize("anisotropic", [True, False])
def test_face_resistance_kernel_equals_numpy(anisotropic):
    """evaluate(burden=False) runs the numba cell loop, evaluate(burden=True) the numpy one: same faces."""
    import copy
    sc = _layered_throat(12, 20)
    sol = solve_gas(**sc, anisotropic=anisotropic)
    from gasflow.medium import build_medium
    med = build_medium(sc["porosity"].shape, sc["porosity"], sc["diameter_m"], sc["shape_factor"],
                       sc["burden_fraction"], sc["interior_fraction"], GAS.viscosity,
                       layer_fractions=sc["layer_fractions"], layer_porosity=sc["layer_porosity"],
                       layer_diameter_m=sc["layer_diameter_m"], layer_shape_factor=sc["layer_shape_factor"])
    model = ResistanceModel(med, np.diff(sc["r_edges_m"]), np.diff(sc["z_edges_m"]), anisotropic, 1e-10)
    assert (model.n_multi > 10) == anisotropic
    mr, mz = sol.mass_flux_r_kg_m2_s, sol.mass_flux_z_kg_m2_s
    for _ in range(2):                     # cold, then warm parallel-split state
        ref = copy.deepcopy(model).evaluate(mr, mz, 3, burden=True)
        fast = model.evaluate(mr, mz, 3, burden=False)
        for name in ("rz", "rz_t", "rr", "rr_t"):
            x, y = getattr(fast, name), getattr(ref, name)
            assert np.array_equal(np.isfinite(x), np.isfinite(y)), name
            fin = np.isfinite(y)
            assert np.max(np.abs(x[fin] - y[fin]) / np.abs(y[fin])) <= 1e-13, name
