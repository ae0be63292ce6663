"""The gas stage of the cycle: the cell grid handed to `gasflow.solve_gas`, and its figures.

The bottom inflow is the case's normal flow (Nm³/min) spread over the bottom of the
modelled region, uniformly or by the radial weights of `gas.inlet_profile_*`
(scaled so the total is kept); the top pressure acts on the top of the grid, above
the free board.  What a solve gives the run: the pressure drop over the burden, the
vertical superficial gas velocity `gas.probe_depth_m` under the local surface at the
radial stations, the centre (r/R < 0.2) and wall (r/R > 0.8) flow indices, the
iteration count, residual and mass balance, and the cells flagged as fluidised,
where the upward pressure gradient exceeds the bed's buoyant weight
(1 − ε)·(ρ_p − ρ_g)·g.
"""

from __future__ import annotations

import math

import numpy as np

import gasflow


def gas_properties(g) -> "gasflow.GasProperties":
    """The gas of the case: composition (Wilke over Sutherland species), or a constant or
    single Sutherland viscosity and a given molar mass; ideal unless the density is fixed."""
    comp = {"N2": g.n2_mole_fraction, "CO": g.co_mole_fraction, "CO2": g.co2_mole_fraction, "H2": g.h2_mole_fraction}
    comp = {k: v for k, v in comp.items() if v > 0.0}
    mix = gasflow.GasProperties.top_gas(g.temperature_k, mole_fractions=comp)
    kw = dict(temperature_k=g.temperature_k, molar_mass_kg_mol=g.molar_mass_kg_mol or mix.molar_mass_kg_mol,
              fixed_density_kg_m3=g.fixed_density_kg_m3)
    if g.viscosity_pa_s is not None:
        kw["viscosity_pa_s"] = g.viscosity_pa_s
    elif g.sutherland_mu0_pa_s is not None:
        kw["viscosity_law"] = gasflow.Sutherland(g.sutherland_mu0_pa_s, g.sutherland_t0_k, g.sutherland_s_k)
    else:
        kw["viscosity_law"] = mix.viscosity_law
    return gasflow.GasProperties(**kw)


class GasStage:
    """Solves the gas flow on a mapped grid and records what the run reports."""

    def __init__(self, case, grid):
        self.case = case
        self.grid = grid
        self.props = gas_properties(case.gas)

    def inlet_mass_flux(self, interior_bottom: np.ndarray) -> np.ndarray:
        """Mass flux (kg/m²/s) per bottom face such that the open bottom carries the case's flow."""
        g = self.case.gas
        r_e = self.grid.r_edges_m
        rc = 0.5 * (r_e[1:] + r_e[:-1])
        weight = np.ones_like(rc)
        if g.inlet_profile_r_m:
            weight = np.interp(rc, g.inlet_profile_r_m, g.inlet_profile_weight)
        area = math.pi * np.diff(r_e**2) * interior_bottom
        mass_kg_s = g.flow_nm3_min / 60.0 * self.props.normal_density_kg_m3()
        total = float(np.sum(weight * area))
        if total <= 0.0:
            raise ValueError("gas.inlet_profile_weight: no flow enters the open bottom of the grid")
        return weight * mass_kg_s / total

    def arguments(self, cells: dict, layers: dict | None, surface_z_at_centres: np.ndarray) -> dict:
        """The keyword arguments of `gasflow.solve_gas` for a mapped grid."""
        g = self.case.gas
        kw = {}
        if layers is not None:  # the layer stack: series across layers (and parallel along them if anisotropic)
            kw = dict(layer_fractions=layers["fractions"], layer_porosity=layers["porosity"],
                      layer_diameter_m=layers["diameter_m"], layer_shape_factor=layers["shape_factor"])
        return dict(
            r_edges_m=self.grid.r_edges_m, z_edges_m=self.grid.z_edges_m, porosity=cells["porosity"],
            diameter_m=cells["sauter_diameter_m"], shape_factor=cells["shape_factor"],
            burden_fraction=cells["burden_fraction"], interior_fraction=cells["interior_fraction"],
            inlet_mass_flux_kg_m2_s=self.inlet_mass_flux(cells["interior_fraction"][:, 0]),
            top_pressure_pa=g.top_pressure_bar_abs * 1e5, gas=self.props,
            anisotropic=g.anisotropic, tol=g.tolerance, max_iter=g.max_iterations, probe_depth_m=g.probe_depth_m,
            surface_z_m=surface_z_at_centres, particle_density_kg_m3=cells["particle_density_kg_m3"], **kw)

    def solve(self, cells: dict, layers: dict | None, surface_z_at_centres: np.ndarray, radii_m: np.ndarray):
        sol = gasflow.solve_gas(**self.arguments(cells, layers, surface_z_at_centres))
        # no warm start from the previous solve: each solve depends on its bed alone, so a resumed run gives
        # the same figures to the last bit (a warm start from the last cycle saves one of ten iterations on
        # cases/demo.toml, measured for issue 6: not worth carrying the fluxes in the checkpoint)
        rc = sol.r_centres_m
        u_probe = np.interp(radii_m, rc, sol.probe_u_z_m_s)
        fluid = sol.fluidised if sol.fluidised is not None else np.zeros(self.grid.shape, bool)
        record = {
            "pressure_drop_pa": float(sol.pressure_drop_pa),
            "gas_velocity_m_s": u_probe.tolist(),
            "centre_flow_index": float(sol.centre_flow_index),
            "wall_flow_index": float(sol.wall_flow_index),
            "gas_iterations": int(sol.iterations), "gas_residual": float(sol.residual),
            "gas_converged": bool(sol.converged), "gas_mass_balance_rel_error": float(sol.mass_balance_rel_error),
            "fluidised_cells": int(np.count_nonzero(fluid)),
        }
        fields = {"pressure_pa": sol.pressure_pa, "gas_velocity_m_s": np.stack([sol.u_r_m_s, sol.u_z_m_s], axis=-1),
                  "fluidised": fluid.astype(np.uint8)}
        warnings = []
        if not sol.converged:
            warnings.append(f"the gas solve did not converge in {sol.iterations} iterations "
                            f"(residual {sol.residual:.2e}); its figures are from the last iterate")
        if record["fluidised_cells"]:
            warnings.append(f"{record['fluidised_cells']} cells have an upward pressure gradient above the bed's "
                            "buoyant weight (fluidisation): see the 'fluidised' cell field")
        return record, fields, warnings
