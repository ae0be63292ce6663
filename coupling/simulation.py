"""The cycle driver: wait → charge → map → [gas] → record, dump after dump.

The model (coupling.model) holds the physics; the `Simulation` owns the loop
and the state; everything periodic — checkpoint, VTK, summary, progress — is
a writer called after each dump (and at the end), as in Oceananigans'
callbacks.  A run is deterministic: the state after dump k is a function of
the case alone, and a run resumed from the checkpoint of dump k ends with the
same figures as one that never stopped.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from charging.burden import Burden
from charging import stop_request
from charging.dem_restart import DumpInterrupted
from descent import descend, time_to_setpoint

from . import divisions, lo_lc_error, periodic, records
from .grid import map_burden
from .particle_fields import bin_particles, bed_floor, merge_with_layers
from .model import ThroatModel


def particle_cells(burden, grid, layer_cells: dict, a: dict, bed_porosity: str = "parcels") -> dict:
    """The DEM's cell fields (coupling.particle_fields) over the layer-mapped ones; their porosity
    the parcels' packing or the materials' bed porosity (`dem.bed_porosity`)."""
    rc = grid.centres()[0]
    surf = records.surface_at(burden, burden.surface(), rc)
    dem = bin_particles(grid.r_edges_m, grid.z_edges_m, a["position_m"], a["radius_m"], a["true_diameter_m"],
                        a["shape_factor"], a["ore_fraction"], a["particle_density_kg_m3"], a["material"],
                        a["n_materials"], surf, a["sector_deg"],
                        material_porosity=a["material_porosity"] if bed_porosity == "materials" else None)
    floor = bed_floor(a["position_m"], a["radius_m"], grid.r_edges_m)
    return merge_with_layers(layer_cells, dem, grid.z_edges_m, floor, int(dem["window_cells"][1]), bed_porosity)


@dataclass
class RunState:
    burden: Burden
    cycle: int = 1  # cycle of the next dump (1-based)
    next_dump: int = 0  # index of the next dump within the cycle
    dumps_done: int = 0
    time_s: float = 0.0
    initial_kg: np.ndarray | None = None
    charged_kg: np.ndarray | None = None
    dumps: list = field(default_factory=list)
    cycles: list = field(default_factory=list)
    rng_state: dict | None = None
    charger_state: dict | None = None   # the DEM charger's arrays and scalars (dem_*)
    spin_up: dict | None = None         # the spin-up's record (coupling/spin_up.py); None: none
    from_run: dict | None = None        # the source run's record (coupling/from_run.py); None: none

    def to_dict(self, history: bool = True) -> dict:
        """The state as arrays and JSON-able values.  ``history=False`` leaves out the dump and
        cycle records (a dump checkpoint holds only its new ones: CheckpointWriter), so that a
        checkpoint's size does not grow with the run's length."""
        d = self.burden.to_arrays()
        d.update(self.charger_state or {})
        d.update(cycle=self.cycle, next_dump=self.next_dump, dumps_done=self.dumps_done, time_s=self.time_s,
                 initial_mass_kg=self.initial_kg, charged_mass_kg=self.charged_kg, rng_state=self.rng_state,
                 spin_up=self.spin_up, from_run=self.from_run)
        if history:
            d.update(dump_records=self.dumps, cycle_records=self.cycles)
        return d

    @classmethod
    def from_dict(cls, model: ThroatModel, d: dict) -> "RunState":
        burden = Burden.from_arrays(model.throat, model.materials, d)
        extra = {k: v for k, v in d.items() if k.startswith("dem_")}
        return cls(burden, int(d["cycle"]), int(d["next_dump"]), int(d["dumps_done"]), float(d["time_s"]),
                   np.asarray(d["initial_mass_kg"], float), np.asarray(d["charged_mass_kg"], float),
                   list(d["dump_records"]), list(d["cycle_records"]), d["rng_state"], extra or None,
                   d.get("spin_up"), d.get("from_run"))    # a checkpoint made before these has none


def fresh_state(model: ThroatModel, report=None) -> RunState:
    """The state a run starts from: the case's initial burden or another run's bed
    (coupling/from_run.py), or the bed its spin-up leaves from there (coupling/spin_up.py;
    ``report`` gets its progress).  A source bed that cannot be taken raises its CaseError; a
    spin-up that cannot charge the program raises the profile path's error (its OverfillError:
    the chute tip buried), a ValueError; one stopped by a stop request raises
    spin_up.SpinUpStopped."""
    ib = model.case.initial_burden
    spin, source = None, None
    if ib.from_run:
        from .from_run import source_bed
        burden, source = source_bed(model)
    else:
        burden = model.new_burden()
    if ib.spin_up_cycles:
        from .spin_up import spin_up
        burden, spin = spin_up(model, ib.spin_up_cycles, report, start=(burden, source))
    return start_state(model, burden, spin, source)


def start_state(model: ThroatModel, burden: Burden, spin: dict | None = None, source: dict | None = None) -> RunState:
    """A run's state before its first dump, on ``burden`` (records of its spin-up and source run)."""
    rng = np.random.default_rng(np.random.SeedSequence(model.case.case.seed))
    return RunState(burden, initial_kg=burden.mass_by_material(), charged_kg=np.zeros(len(model.materials)),
                    rng_state=rng.bit_generator.state, spin_up=spin, from_run=source)


def _flight_gas_record(charger) -> dict | None:
    """The gas the free flight was dragged by (model.flight_drag; None: drag-free)."""
    fg = getattr(charger, "flight_gas", None)
    return None if fg is None else {"density_kg_m3": fg.density_kg_m3, "viscosity_pa_s": fg.viscosity_pa_s,
                                    "velocity_m_s": fg.velocity_m_s, "law": fg.law}


class Simulation:
    """Runs a case's cycles on a model; writers are called after every dump."""

    def __init__(self, model: ThroatModel, writers=(), state: RunState | None = None):
        """``state``: where to go on from (a checkpoint's; default: `fresh_state`)."""
        self.model = model
        self.writers = list(writers)
        self.state = state or fresh_state(model)
        self.radii = records.stations(self.state.burden, model.case.output.radial_stations)
        self.min_coke_m = records.lo_lc_min_coke_m(model.case)
        self.last_cells = None
        self.stopped_at_wall_limit = False
        self.stop_reason = None        # "the wall-time limit", "SIGTERM", "Ctrl-C": why an incomplete run stopped
        self.interrupted_dump = None   # the dump a wall-time stop left inside (its in-dump checkpoint)
        self._volume_checked = (0, 0.0)   # (dumps checked, largest volume error): conservation()
        self._periodic_tol = periodic.tolerances(model.case.output)
        self._periodic_from = periodic.from_cycle(self.state.cycles, self._periodic_tol)   # kept as cycles end

    @property
    def total_dumps(self) -> int:
        return self.model.case.case.cycles * len(self.model.case.program.dumps)

    @property
    def finished(self) -> bool:
        return self.state.dumps_done >= self.total_dumps

    # -- stages ----------------------------------------------------------------
    def wait(self) -> tuple[float, np.ndarray]:
        case, st = self.model.case, self.state
        t = time_to_setpoint(st.burden, self.model.law, case.descent.stockrod_radius_m,
                             case.furnace.stockline_setpoint_m)
        removed = descend(st.burden, self.model.law, t)
        mover = getattr(self.model.charger, "descend", None)
        if mover is not None:
            mover(self.model.law, t)   # the DEM's parcels follow the same kinematic field
        return t, removed

    def charge(self, dump, dump_no: int):
        return self.model.charger.charge_dump(self.state.burden, dump, dump_no, self.state.cycle)

    def map(self, layers: dict | None = None) -> dict:
        cells = map_burden(self.state.burden, self.model.grid, layers)
        parcels = getattr(self.model.charger, "particle_arrays", None)
        if parcels is not None and self.model.charger.engine is not None:
            cells = particle_cells(self.state.burden, self.model.grid, cells, parcels(),
                                   self.model.case.dem.bed_porosity)
            if layers is not None:
                layers.clear()   # the parcels' cells replace the layer stack (docs/physics.md)
        return cells

    def divisions(self, first_dump: int) -> dict:
        """O/C and d_norm in the radial divisions of output.division_* (coupling.divisions), over the
        current cycle's dumps: from the parcels on the DEM path, from the layers on the profile path."""
        out = self.model.case.output
        count = out.division_count or divisions.default_count(out.division_width_m, self.model.throat.radius_m)
        edges = divisions.division_edges(out.division_width_m, count)
        charger = self.model.charger
        if getattr(charger, "engine", None) is not None:
            return divisions.dem_divisions(charger, first_dump, edges)
        return divisions.layer_divisions(self.state.burden, self.state.cycle, edges)

    def gas(self) -> tuple[dict, dict, list]:
        """Map with the layer stack and solve the gas flow: (figures, cell fields, warnings)."""
        layers = {}
        cells = self.map(layers)
        rc = self.model.grid.centres()[0]
        surface = records.surface_at(self.state.burden, self.state.burden.surface(), rc)
        fig, fields, warnings = self.model.gas.solve(cells, layers or None, surface, self.radii)
        cells.update(fields)
        return fig, cells, warnings

    # -- loop ------------------------------------------------------------------
    def step(self) -> dict:
        """One dump: wait for the set point, charge, map, record."""
        case, st = self.model.case, self.state
        dumps = case.program.dumps
        dump = dumps[st.next_dump]
        t0 = time.perf_counter()
        wait_s, removed = self.wait()
        dump_no = st.dumps_done + 1
        res = self.charge(dump, dump_no)
        mi = self.model.index[dump.material]
        st.charged_kg = st.charged_kg.copy()
        st.charged_kg[mi] += res.mass_kg
        last_of_cycle = st.next_dump == len(dumps) - 1
        cells = None
        gas_fig, gas_warnings = None, []
        if self.model.gas is not None and (case.gas.solve_every == "dump" or last_of_cycle):
            gas_fig, cells, gas_warnings = self.gas()
        elif case.grid.map_every == "dump" or last_of_cycle:
            cells = self.map()
        wall = time.perf_counter() - t0
        st.time_s += wait_s
        mat = self.model.materials[mi]
        warnings = list(gas_warnings)
        if gas_fig is not None:     # a sector's centre flow index reads its pole's fill
            caveat = records.sector_centre_warning(self.model.charger.surface_filled_below_m, self.model.throat.radius_m)
            warnings += [caveat] if caveat else []
        surf = st.burden.surface()
        if surf.max() >= self.model.throat.top_m - 1e-9:
            full = st.burden.radii(surf)[surf >= self.model.throat.top_m - 1e-9]
            warnings.append(f"the stock line reached the throat top (z = {self.model.throat.top_m:g} m) "
                            f"between r = {full.min():.2f} and {full.max():.2f} m: the throat is full there")
        ore_in_mix = res.mixed["ore_mass_kg"] if res.mixed else 0.0
        record = {
            "cycle": st.cycle, "dump": dump_no, "dump_in_cycle": st.next_dump + 1, "material": dump.material,
            "mass_kg": res.mass_kg, "volume_m3": res.volume_m3, "layer_volume_m3": res.layer_volume_m3,
            "mixed_layer_ore_volume_m3": ore_in_mix / mat.bulk_density_kg_m3,
            "wall_s": wall, "time_s": st.time_s, "wait_s": wait_s, "charging_s": res.duration_s,
            "sub_rings": res.sub_rings, "landing_r_m": res.landing_r_m, "mixed_layer": res.mixed,
            "removed_during_wait_kg": float(removed.sum()), "warnings": warnings,
            "surface": {"radii_m": self.radii.tolist(),
                        "z_m": records.surface_at(st.burden, st.burden.surface(), self.radii).tolist(),
                        # a DEM sector's pole: inside this radius z_m is a copy of the bin outside it
                        "filled_below_m": float(self.model.charger.surface_filled_below_m)},
        }
        record.update(self.divisions(dump_no - st.next_dump))
        if gas_fig is not None:
            record["gas"] = gas_fig
        dem_stats = getattr(self.model.charger, "stats", None)
        if dem_stats:
            record["dem"] = dict(vars(dem_stats[-1]), dt_s=self.model.charger.engine.dt_s,
                                 **self.model.charger.conservation())
        st.dumps.append(record)
        st.dumps_done = dump_no
        cycle_record = None
        if last_of_cycle:
            cycle_record = records.cycle_record(st.burden, st.cycle, self.radii, self.min_coke_m)
            layer_cells = getattr(self.model.charger, "cycle_cells", None)
            if layer_cells is not None:     # the DEM: each station's Lo/Lc error from its polar cells
                cycle_record["lo_lc_se"] = lo_lc_error.lo_lc_se(cycle_record, *layer_cells(st.burden, st.cycle),
                                                            self.min_coke_m, st.burden.throat.radius_m, self.radii)
            n = len(dumps)
            cycle_record["wall_s"] = sum(d["wall_s"] for d in st.dumps[-n:] if d["cycle"] == st.cycle)
            if gas_fig is not None:
                cycle_record.update(gas_fig)
            before = None      # the cycle before and its last dump (coupling/periodic.py)
            if st.cycles and len(st.dumps) > n:
                before = st.cycles[-1], st.dumps[-n - 1]
            elif not st.cycles:     # the spin-up's last cycle, or else the source run's
                start = next((r for r in (st.spin_up, st.from_run) if r), None)
                if start is not None and "last_cycle" in start:
                    before = start["last_cycle"], start["last_dump"]
            if before is not None:
                cycle_record["change_from_previous"] = periodic.change(before[0], cycle_record, before[1],
                                                                       st.dumps[-n:])
                self._periodic_from = periodic.advance(self._periodic_from, cycle_record, self._periodic_tol)
            st.cycles.append(cycle_record)
            st.cycle += 1
            st.next_dump = 0
        else:
            st.next_dump += 1
        self.last_cells = cells
        for w in self.writers:
            w.after_dump(self, record, cells, cycle_record)
        return record

    def static(self) -> dict:
        """A case without dumps: map the initial bed once, solve the gas, record it as cycle 0."""
        st = self.state
        t0 = time.perf_counter()
        gas_fig, warnings = None, []
        if self.model.gas is not None:
            gas_fig, cells, warnings = self.gas()
        else:
            cells = self.map()
        rec = records.cycle_record(st.burden, 0, self.radii, self.min_coke_m)
        rec["wall_s"] = time.perf_counter() - t0
        rec["warnings"] = warnings
        if gas_fig is not None:
            rec.update(gas_fig)
        st.cycles.append(rec)
        self.last_cells = cells
        return rec

    def run(self, max_wall_s: float | None = None) -> dict:
        """Run to the end, or (max_wall_s) stop at the first checkpoint past that much wall
        time: after a dump, or inside a DEM dump (its in-dump checkpoint); the same at the first
        checkpoint after a stop request (charging.stop_request: SIGTERM, Ctrl-C).
        `summary["complete"]` is false then, `stop_reason` says why, and the run continues
        with --resume."""
        t_start = time.perf_counter()
        for w in self.writers:
            w.start(self)
        if self.total_dumps == 0 and not self.state.cycles:
            rec = self.static()
            for w in self.writers:
                w.after_static(self, rec, self.last_cells)
        charger = self.model.charger
        if max_wall_s is not None and hasattr(charger, "deadline"):
            charger.deadline = t_start + max_wall_s   # a DEM dump checkpoints and stops inside
        while not self.finished:
            try:
                self.step()
            except DumpInterrupted:
                self.stopped_at_wall_limit = not stop_request.requested()
                self.stop_reason = stop_request.reason() or "the wall-time limit"
                self.interrupted_dump = self.state.dumps_done + 1
                break
            if not self.finished and stop_request.requested():
                self.stop_reason = stop_request.reason()
                break
            if max_wall_s is not None and not self.finished and time.perf_counter() - t_start >= max_wall_s:
                self.stopped_at_wall_limit = True
                self.stop_reason = "the wall-time limit"
                break
        summary = self.summary()
        for w in self.writers:
            w.finish(self, summary)
        return summary

    # -- figures ---------------------------------------------------------------
    def conservation(self) -> dict:
        st = self.state
        supplied = math.fsum(st.initial_kg) + math.fsum(st.charged_kg)
        held = math.fsum(st.burden.mass_by_material()) + math.fsum(st.burden.removed_mass_kg)
        checked, vol_err = self._volume_checked   # the dumps already checked: O(1) a dump, not O(n)
        for d in st.dumps[checked:]:
            expect = d["volume_m3"] - d["mixed_layer_ore_volume_m3"]
            vol_err = max(vol_err, abs(d["layer_volume_m3"] - expect) / d["volume_m3"])
        self._volume_checked = (len(st.dumps), vol_err)
        out = {"mass_rel_error": abs(held - supplied) / supplied, "volume_rel_error": vol_err,
               "mass_supplied_kg": supplied, "mass_in_burden_kg": math.fsum(st.burden.mass_by_material()),
               "mass_removed_kg": math.fsum(st.burden.removed_mass_kg)}
        dem = getattr(self.model.charger, "conservation", None)
        if dem is not None:
            # DEM: the parcels are the mass; the layers' bulk-density mass is what the surfaces
            # enclose at the case's bulk densities, which the parcels' packing need not match
            out["layer_mass_rel_error"] = out.pop("mass_rel_error")
            out["layer_volume_rel_error"] = out.pop("volume_rel_error")
            out.update(dem())
            out["mass_rel_error"] = out["parcel_mass_rel_error"]
        return out

    def summary(self) -> dict:
        from charging.dem import threads as dem_threads

        from . import __version__
        from .environment import environment
        case = self.model.case
        return {
            "case": case.case.name, "case_file": case.path, "seed": case.case.seed, "version": __version__,
            "environment": environment(),
            "complete": self.finished, "interrupted_dump": self.interrupted_dump,
            "charging_model": case.model.charging,
            "threads": dem_threads.count(),   # of the DEM kernels (bfsim run --threads); results do not depend on it
            "radii_m": self.radii.tolist(), "lo_lc_min_coke_m": self.min_coke_m, "dumps": self.state.dumps, "cycles": self.state.cycles,
            "conservation": self.conservation(), "time_s": self.state.time_s,
            "periodic": {"from_cycle": self._periodic_from, "tolerances": self._periodic_tol},
            "spin_up": self.state.spin_up, "from_run": self.state.from_run,
            "flight_gas": _flight_gas_record(self.model.charger),
            "units": {"radii_m": "m", "mass_kg": "kg", "volume_m3": "m3", "wall_s": "s (wall clock)",
                      "time_s": "s (furnace time)", "z_m": "m, height above the zero level",
                      "lo_lc": "1 (ore/coke vertical thickness)", "o_c": "1 (ore/coke mass per area)",
                      "lo_lc_min_coke_m": "m (thinnest coke a station's lo_lc and o_c are given at)",
                      "pressure_drop_pa": "Pa", "gas_velocity_m_s": "m/s (vertical superficial, under the surface)",
                      "centre_flow_index": "1", "wall_flow_index": "1", "change_from_previous": periodic.UNITS},
        }
