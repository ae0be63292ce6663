"""The throat model: every physics object a run needs, built and checked from a case.

`build_model` turns a validated `Case` into the stages (materials, geometry,
charging model, descent law, cell grid) and refuses, as a `CaseError` naming
the key, what only a model can see: a descent law with negative speed, a
singular rod position, a dump that cannot fit in the throat, a notch at which
the burden stops on the chute.  It writes nothing, so a refused case leaves
no output behind.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from cases import Case, CaseError
from charging.geometry import Throat
from charging.dem_charger import DemCharger
from charging.profile import ProfileCharger
from charging.setup import initial_burden, material_table
from charging.trajectory import chute_exit
from descent import DescentLawError, StockrodLaw, charging_speed_m_s

from .grid import CellGrid

CHARGERS = {"profile": ProfileCharger, "dem": DemCharger}


@dataclass
class ThroatModel:
    case: Case
    throat: Throat
    materials: list
    index: dict
    charger: object
    law: StockrodLaw | None
    grid: CellGrid
    gas: object | None = None  # GasStage when the case solves the gas flow

    def new_burden(self):
        return initial_burden(self.case, self.throat, self.materials, self.index)


def _err(case: Case, key: str, value, msg: str) -> CaseError:
    return CaseError(msg, file=case.path, key=key, value=value)


def _charger_err(case: Case, msg: str) -> CaseError:
    """A charger's ValueError (one that names no key: a refusal that does names it raises its
    own CaseError, charging.dem_charger._refused) as a refusal of the charging model."""
    return _err(case, "model.charging", case.model.charging, msg)


def _check_dem_size(case: Case, throat: Throat, charger, index) -> None:
    """Refuse a DEM case whose parcel count would exceed dem.max_particles, before any work."""
    from charging.dem_setup import estimate_parcels
    first = case.program.dumps[0].material if case.program.dumps else next(iter(case.materials))
    bed = throat.area_m2 * charger.initial_bed_depth_m
    n = estimate_parcels(case, charger.classes, index, bed, index[first])
    if n > case.dem.max_particles:
        raise _err(case, "dem.max_particles", case.dem.max_particles,
                   f"the case needs about {n:,} parcels; raise dem.coarse_grain (parcels ~ 1/l^3), use a sector "
                   "(dem.sector_deg), fewer cycles, or raise dem.max_particles")


def flight_gas(case: Case, throat: Throat, materials, index, classes: dict | None = None):
    """The gas of `model.flight_drag` (charging/flight_drag.py): [gas]'s density at the top
    pressure and its viscosity, rising at model.flight_gas_velocity_m_s or, by default, at the
    superficial velocity of gas.flow_nm3_min over the throat area.  A gas that would carry a
    charged material up (its terminal speed at or below the gas velocity) is refused: a lump of
    its Sauter diameter, or with the DEM's parcel ``classes`` (charging.dem_setup.parcel_classes)
    the finest of them."""
    from charging.flight_drag import FlightGas, terminal_speed_m_s
    from gasflow import mass_flux_from_normal_flow
    from .gas_stage import gas_properties
    gp = gas_properties(case.gas)
    rho = float(gp.density_kg_m3(case.gas.top_pressure_bar_abs * 1e5))
    w = case.model.flight_gas_velocity_m_s
    key, value = "model.flight_gas_velocity_m_s", w
    if w is None:
        w = mass_flux_from_normal_flow(case.gas.flow_nm3_min, throat.area_m2, gp) / rho
        key, value = "gas.flow_nm3_min", case.gas.flow_nm3_min
    fg = FlightGas(rho, gp.viscosity, w, case.model.flight_drag_law)
    for name in sorted({d.material for d in case.program.dumps}):
        mat = materials[index[name]]
        if classes is not None:     # every parcel flies at its own size: the finest must fall
            d_m = min(c.true_diameter_m for c in classes[index[name]])
            lump, what = replace(fg.on(mat), diameter_m=d_m), f"lumps of its finest size, {d_m * 1e3:g} mm"
        else:
            lump, what = fg.on(mat), "lumps of its Sauter diameter"
        v_t = terminal_speed_m_s(lump)
        if v_t <= w:
            raise _err(case, key, value, f"the gas rises at {w:.3g} m/s over the stock line, faster than {name} "
                       f"({what}, model.flight_drag_law = '{fg.law}') falls through it "
                       f"({v_t:.3g} m/s): the gas would carry it up; lower the gas velocity or set "
                       "model.flight_drag = false")
    return fg


def build_model(case: Case) -> ThroatModel:
    throat = Throat.from_case(case.furnace)
    materials, index = material_table(case)
    try:
        charger = CHARGERS[case.model.charging](case, throat, materials, index)
    except ValueError as exc:
        raise _charger_err(case, str(exc)) from None
    if case.model.charging == "dem":
        _check_dem_size(case, throat, charger, index)
        if case.dem.chute == "walls":
            from charging.dem_charger import spout_check
            for name in sorted({d.material for d in case.program.dumps}):
                try:
                    spout_check(case.dem.spout_radius_m, charger.classes[index[name]], name)
                except ValueError as exc:
                    raise _err(case, "dem.spout_radius_m", case.dem.spout_radius_m, str(exc)) from None
    law = None
    dumps = case.program.dumps
    if dumps:
        # a dump that overfills the throat first: its mass also skews the descent law checked next
        room = throat.area_m2 * (case.furnace.throat_top_m - case.furnace.stockline_setpoint_m)
        for i, d in enumerate(dumps):
            vol = d.mass_t * 1e3 / case.materials[d.material].bulk_density_kg_m3
            if vol > room:
                raise _err(case, f"program.dumps[{i + 1}].mass_t", d.mass_t,
                           f"is {vol:.0f} m3 of burden, more than the {room:.0f} m3 of throat between the set point "
                           f"and the throat top: the dump overfills the throat")
        cycle_volume = sum(d.mass_t * 1e3 / case.materials[d.material].bulk_density_kg_m3 for d in dumps)
        ore_t = sum(d.mass_t for d in dumps if case.materials[d.material].kind == "ore")
        try:
            u_ch = charging_speed_m_s(cycle_volume, throat.area_m2, case.descent, ore_t)
            rod = case.descent.rod_speed_mm_s
            u_rod = u_ch if rod is None else rod * 1e-3
            law = StockrodLaw.from_speeds(u_ch, u_rod, case.descent.stockrod_radius_m, throat.radius_m)
        except DescentLawError as exc:
            raise _err(case, exc.key, exc.value, str(exc)) from None
        for i, d in enumerate(dumps):
            mat = materials[index[d.material]]
            for j, ring in enumerate(d.rings):
                tilt = case.chute.notch_angles_deg[ring.notch - 1]
                try:
                    chute_exit(case.chute.length_m, tilt, case.chute.rpm, max(mat.chute_friction, mat.burden_friction),
                               charger.feed_speed_m_s, case.chute.pivot_height_m)
                except ValueError as exc:
                    raise _err(case, f"program.dumps[{i + 1}].rings[{j + 1}].notch", ring.notch,
                               f"at {tilt:g} deg {exc}") from None
    if case.model.flight_drag:
        charger.flight_gas = flight_gas(case, throat, materials, index,
                                        charger.classes if case.model.charging == "dem" else None)
    grid = CellGrid.for_throat(throat, case.grid.nr, case.grid.nz)
    gas = None
    if case.gas.enabled:
        from .gas_stage import GasStage
        try:
            gas = GasStage(case, grid)
        except ValueError as exc:
            raise _err(case, "gas", "", str(exc)) from None
    return ThroatModel(case, throat, materials, index, charger, law, grid, gas)

