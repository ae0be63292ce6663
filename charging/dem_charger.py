"""The DEM charging model of the whole cycle (model.charging = "dem").

Each dump is charged particle by particle onto the current bed and the resulting
surface becomes the dump's layer top in the `Burden`, so mapping, gas, descent and every
output work as on the fast path:

1. The first dump turns the top `dem.initial_bed_depth_m` of the initial (profile) bed
   into frozen parcels (`dem_setup.lattice_bed`).
2. A dump's parcels (`dem_setup.dump_parcels`, exact mass) leave the chute tip in the
   order of the dump schedule (charging.program): with `dem.chute = "trajectory"` they
   start at the tip with the chute-exit velocity of the profile model's ODE
   (charging.trajectory.chute_exit, including the rotation's tangential speed), in
   batches laid on a square grid across the stream; a batch leaves when the previous one
   has moved one slot spacing on (so no two overlap).
3. The engine runs in chunks of one batch interval; between chunks, parcels slower than
   `dem.freeze_speed_m_s` for `dem.freeze_time_s` and deeper than `dem.freeze_depth_m`
   below the local surface are frozen (they still give contacts).  After the stream,
   `dem.settle_time_s` of settling (shorter if every parcel is at rest).
4. The surface z(r) of the parcels (charging.dem_surface) is the layer top of the dump.
5. Between dumps `descend` moves every parcel with the kinematic field of the descent
   model (relative radius kept, stretched depth ζ lowered by u(ξR)·t, descent.kinematic);
   parcels whose centre leaves the domain bottom are removed and their mass counted.

With `model.flight_drag` the rising gas drags the parcels in free flight, each at its own true
diameter (charging/dem/gas_drag.py).

The freezing and the bank: charging.dem_bed.  Checkpoints: charging.dem_restart.

Mass accounting: parcels in the engine + in the bank + removed = initial bed parcels +
parcels inserted, exactly (the parcels are the mass).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from cases.schema import MAX_RIBS
from cases.spec import CaseError

from . import exact
from .burden import Burden, LayerInfo
from .dem import Cone, Cylinder, Engine, Plane
from .dem.chute import ChuteDriver, TiltProgram, UChute
from .dem.gas_drag import drag_table
from .dem.insertion import place_kernel
from .dem.particles import Particles
from .dem.sector import Sector
from .dem_setup import (build_registry, dump_parcels, gated_release_times, lightest_densities, parcel_classes, rolling_alphas,
                        template_particles)
from .dem_support import lattice_bed, support_diameter_m
from .dem_bed import FrozenBed
from .dem_restart import DemDumpStats, DumpProgress, Restartable, ResumeRefused
from .dem_surface import dump_cell_thickness, filled_below_m, surface_at_nodes
from .profile import DumpResult, OverfillError, ProfileCharger
from .program import dump_schedule
from .trajectory import chute_exit

G = 9.81


def _refused(case, key: str, value, rule: str) -> CaseError:
    """A refusal of the case's `key` (its file, key, value and rule: exit status 2)."""
    return CaseError(rule, file=case.path, key=key, value=value)


def spout_check(spout_radius_m: float, classes, material: str = "") -> None:
    """dem.chute = 'walls': the stream is inserted in a cylinder of the spout radius, so the
    largest parcel class (ParcelClass.diameter_m, the coarse-grained size) must fit through it;
    else ValueError naming both."""
    d_max = max(c.diameter_m for c in classes)
    if not spout_radius_m > 0.5 * d_max:
        of = f" of {material!r}" if material else ""
        raise ValueError(f"the spout ({spout_radius_m:g} m radius) cannot pass the largest parcel{of} ({d_max:.3g} m "
                         f"diameter): dem.spout_radius_m must exceed {0.5 * d_max:.3g} m, or lower the coarse-graining")


class DemCharger(FrozenBed, Restartable, ProfileCharger):
    """Charges dumps with the DEM; see the module docstring."""

    nudge_m = 0.0   # the next parcel released moves this far along x, once (_nudged; bfsim scatter)
    stream_seed = None   # the next dump and those after it draw from this stream instead (bfsim scatter)

    def __init__(self, case, throat, materials, material_index):
        super().__init__(case, throat, materials, material_index)
        d = case.dem
        self.uchute = None
        if d.chute == "walls":
            ch = case.chute
            if d.rib_height_m > d.chute_side_height_m and ch.liner != "straight":
                raise _refused(case, "dem.rib_height_m", d.rib_height_m,
                               f"must not exceed dem.chute_side_height_m = {d.chute_side_height_m}")
            self.uchute = UChute(ch.length_m, ch.width_m, d.chute_side_height_m, ch.pivot_height_m, ch.liner,
                                 rib_height_m=d.rib_height_m, rib_spacing_m=d.rib_spacing_m,
                                 rib_fraction=ch.hybrid_rib_fraction)
        self.sector = None
        self.r_axis_m = 0.0
        if d.sector_deg < 360.0:
            if d.chute == "walls":
                raise _refused(case, "dem.sector_deg", d.sector_deg, "a periodic sector needs walls symmetric about "
                               "the axis; the DEM chute is not; use dem.chute = 'trajectory' or 360 deg")
            self.sector = Sector(d.sector_deg)
        self.registry = build_registry(case)
        self.classes = parcel_classes(case, material_index, self.registry)
        self.engine: Engine | None = None
        self.bank = Particles.empty()                   # deep frozen parcels out of the engine
        self.rng = np.random.default_rng(np.random.SeedSequence([case.case.seed, 0xDE5]))
        self.case_material = np.zeros(0, np.int64)      # case material index by pid
        self.slow_s = np.zeros(0)                       # time each pid has been at rest [s]
        self.support = np.zeros(0, bool)                # by pid: the support's held parcels (never thawed or banked)
        self.mass_initial_kg = 0.0
        self.mass_inserted_kg = 0.0
        self.mass_removed_kg = 0.0
        self.azimuth_rad = 0.0
        self.stats: list[DemDumpStats] = []
        d_big = max(c.diameter_m for cl in self.classes.values() for c in cl)
        if d_big > 0.5 * throat.radius_m:   # fewer than two parcels across the radius: no surface to read
            name = next(n for n, i in material_index.items() if i in self.classes
                        and max(c.diameter_m for c in self.classes[i]) == d_big)
            own = case.materials[name].coarse_grain
            key, factor = (f"materials.{name}.coarse_grain", own) if own is not None else ("dem.coarse_grain",
                                                                                           d.coarse_grain)
            raise _refused(case, key, factor, f"makes {name} parcels of {d_big:.3g} m, over half the throat "
                           f"radius ({throat.radius_m:g} m): fewer than two parcels across it give no burden "
                           "surface to read; lower the coarse-graining")
        if self.uchute is not None and case.chute.liner != "straight":
            if d.rib_spacing_m < d_big:
                raise _refused(case, "dem.rib_spacing_m", d.rib_spacing_m,
                               f"must be at least the largest parcel's diameter ({d_big:.4g} m): a rock box narrower "
                               "than a parcel holds none, and each rib is one more wall")
            n_ribs = len(self.uchute.rib_positions_m())
            if n_ribs > MAX_RIBS:
                raise _refused(case, "dem.rib_spacing_m", d.rib_spacing_m,
                               f"puts {n_ribs} ribs on the chute, more than {MAX_RIBS}: "
                               "each is a wall every parcel is checked against")
        self.freeze_depth_m = d.freeze_depth_m if d.freeze_depth_m is not None else 2.0 * d_big
        self.bank_depth_m = self.freeze_depth_m + 2.0 * d_big    # deeper than this: banked
        self.unbank_depth_m = self.freeze_depth_m + d_big        # shallower than this: back
        if self.sector is not None:   # the axis region a periodic sector must leave out (sector.py)
            self.r_axis_m = self.sector.r_min_m(2.0 * 0.5 * d_big + 0.4 * 0.5 * d_big) + 0.5 * d_big
            used = {ring.notch for dump in case.program.dumps for ring in dump.rings}
            tips = [case.chute.length_m * math.sin(math.radians(case.chute.notch_angles_deg[k - 1])) for k in used] or [math.inf]
            if self.r_axis_m >= 0.5 * throat.radius_m:
                raise _refused(case, "dem.sector_deg", d.sector_deg, "the axis region the sector must leave out "
                               f"(r < {self.r_axis_m:.2f} m, set by the largest parcel) is over half the throat "
                               "radius; use a wider sector or smaller parcels")
            if min(tips) <= self.r_axis_m:
                raise _refused(case, "dem.sector_deg", d.sector_deg, f"a notch puts the chute tip at r = "
                               f"{min(tips):.2f} m, inside the axis region the sector leaves out "
                               f"(r < {self.r_axis_m:.2f} m)")
        #: the surface estimate leaves out the bins within the pole's radius + the largest parcel radius (dem_surface)
        self.surface_r_min_m = self.r_axis_m + 0.5 * d_big if self.sector is not None else 0.0
        #: inside this radius z(r) is a flat copy of the first bin kept (summary: surface.filled_below_m)
        self.surface_filled_below_m = filled_below_m(throat.radius_m, d.surface_bins, self.surface_r_min_m)
        self.support_diameter_m = support_diameter_m(self.classes, d.support_diameter_ratio)
        self.initial_bed_depth_m = (d.initial_bed_depth_m if d.initial_bed_depth_m is not None
                                    else self.freeze_depth_m + 3.0 * self.support_diameter_m)
        #: called about once a second of wall time during a dump with a dict: simulated_s,
        #: stream_s (the dump's flowing time), parcels, frozen, inserted, to_insert, wall_s
        self.progress = None
        self._last_progress = 0.0
        #: in-dump checkpoints (set by the run): path stem, every [s of wall time], and a
        #: wall-clock deadline (time.perf_counter) at which a dump checkpoints and stops
        self.mid_stem = None
        self.mid_every_s = 60.0 * d.checkpoint_every_min
        self.deadline = None
        self._last_mid = time.perf_counter()
        self._resume: DumpProgress | None = None
        self._current = None

    # ---- set-up --------------------------------------------------------------------
    def _walls(self):
        t = self.throat
        chute = []
        if self.uchute is not None:   # the chute's plates first (ChuteDriver: first_wall = 0)
            chute = self.uchute.plates(self.case.chute.notch_angles_deg[0], 0.0)
        walls = chute + [Cylinder(t.radius_m, material="steel", z_min_m=t.throat_bottom_m, z_max_m=t.top_m + 50.0),
                 Plane((0.0, 0.0, t.domain_bottom_m), (0.0, 0.0, 1.0), material="steel")]
        if self.sector is not None:
            walls.append(Cylinder(self.r_axis_m, material="pole", inside=False))
        if t.max_radius_m > t.radius_m + 1e-9:
            walls.append(Cone(t.radius_m, t.throat_bottom_m, t.max_radius_m, t.domain_bottom_m, material="steel"))
        return walls

    def _drag_table(self):
        """model.flight_drag: the gas's drag on the parcels in free flight (charging/dem/gas_drag.py),
        each material at its coarse-graining and, unless the law is the sphere's, its shape factor
        as sphericity; None without drag."""
        fg = getattr(self, "flight_gas", None)
        if fg is None:
            return None
        rows = {}
        for mi, classes in self.classes.items():
            c = classes[0]      # a material's classes share its coarse-graining
            rows[c.dem_material] = (c.diameter_m / c.true_diameter_m,
                                    None if fg.law == "sphere" else float(self.materials[mi].shape_factor))
        return drag_table(len(self.registry.materials), rows, fg.density_kg_m3, fg.viscosity_pa_s, fg.velocity_m_s)

    def _template(self):
        """The engine's template: every class at the lightest density the program's dumps give it."""
        share = self.case.dem.sector_deg / 360.0
        dumps = [(self.index[dp.material], dp.mass_t * 1000.0 * share) for dp in self.case.program.dumps]
        return template_particles(self.classes, lightest_densities(self.classes, dumps))

    def _start(self, burden: Burden) -> None:
        d = self.case.dem
        bed, mats, held = lattice_bed(burden, self.classes, self.initial_bed_depth_m, d.sector_deg,
                                      r_axis_m=self.r_axis_m, diameter_m=self.support_diameter_m)
        bed.rolling_coef[:] = rolling_alphas(self.case, mats, self.rng)   # seed 002's α_i (area_torque only)
        # the support's held parcels (seal, axis spheres) never thaw: nothing is under the seal but
        # the shaft (charging.dem_support); by pid, taken before the engine sorts the parcels
        self.support = np.zeros(len(mats), bool)
        self.support[bed.pid] = held
        tmpl = self._template()
        # skin = the largest parcel radius: a stream at ~10 m/s would rebuild the list (all parcels,
        # the frozen bed included) every few steps with the engine's default 0.4·R_max
        self.engine = Engine(bed, self.registry, walls=self._walls(), template=tmpl, dt_s=None,
                             overlap_guard=d.overlap_guard, max_impact_speed_m_s=d.max_impact_speed_m_s,
                             sector=self.sector, skin_m=float(tmpl.radius_m.max()), drag=self._drag_table())
        self.engine.dt_s *= d.time_step_fraction   # below the recommended value: safe
        self.case_material = mats.copy()
        self.slow_s = np.zeros(len(mats))
        self.mass_initial_kg = float(bed.mass_kg.sum()) if len(bed) else 0.0
        self._bank_deep(min_count=1)

    # ---- one dump ------------------------------------------------------------------
    def charge_dump(self, burden: Burden, dump, dump_no: int, cycle_no: int) -> DumpResult:
        pg = self._resume if self._resume is not None and self._resume.dump_no == dump_no else None
        self._resume = None
        if self.engine is None:
            self._start(burden)
        if self.stream_seed is not None:   # a fresh random stream from this dump on, the bed kept
            self.rng = np.random.default_rng(np.random.SeedSequence([self.case.case.seed, 0xDE5, 0x5CA7,
                                                                     int(self.stream_seed)]))
            self.stream_seed = None
        case, d = self.case, self.case.dem
        eng = self.engine
        wall0 = time.perf_counter() - (pg.wall_before_s if pg else 0.0)
        self._last_mid = time.perf_counter()
        mi = self.index[dump.material]
        mat = self.materials[mi]
        mass_kg = dump.mass_t * 1000.0
        share = d.sector_deg / 360.0
        subs, rate = dump_schedule(dump.rings, case.chute.notch_angles_deg, case.chute.rpm, mass_kg,
                                   case.chute.tilt_rate_deg_s, case.model.tilt_step_deg)
        classes = self.classes[mi]
        if pg is None:
            order, dens = dump_parcels(classes, mass_kg * share, self.rng,
                                       case.materials[dump.material].size_drift)
            pg = DumpProgress(dump_no, "chute" if self.uchute is not None else "stream", order, dens,
                              steps0=eng.steps_done, stream_az0_rad=self.azimuth_rad)
            self._unfreeze_top(burden)
        eng.peak_overlap[0] = pg.peak_overlap     # 0 at a dump's start, or as at the in-dump checkpoint
        order, dens = pg.order, pg.dens
        masses = np.array([dens[k] * math.pi / 6.0 * classes[k].diameter_m**3 for k in range(len(classes))])
        self._current = (pg, masses)   # a dump in progress: its released parcels count as supplied
        omega = 2.0 * math.pi * case.chute.rpm / 60.0
        if self.sector is not None and d.sector_stream == "gated":   # the full rate while the chute is over the sector
            release = gated_release_times(np.cumsum(masses[order]) / rate, pg.stream_az0_rad, omega,
                                          self.sector.theta_rad)
        else:
            release = np.cumsum(masses[order]) / (rate * share)       # time each parcel has left the hopper [s]
        sub_end = np.cumsum([s.duration_s for s in subs])
        d_max = max(c.diameter_m for c in classes)
        spacing = 1.1 * d_max
        mu = 0.5 * (mat.chute_friction + mat.burden_friction) if case.chute.liner == "hybrid" else (
            mat.burden_friction if case.chute.liner == "rockbox" else mat.chute_friction)
        exits = {}

        def exit_at(tilt):   # the chute exit of the case's ODE at this tilt, computed once per dump
            if tilt not in exits:
                exits[tilt] = chute_exit(case.chute.length_m, tilt, case.chute.rpm, mu, self.feed_speed_m_s,
                                         case.chute.pivot_height_m)
            return exits[tilt]
        n = len(order)
        if pg.phase == "chute":
            self._stream_on_chute(dump, subs, pg, classes, release, mi, dump_no, wall0, d)
            pg.phase = "stream"
        t, k, psteps = pg.t, pg.k, pg.psteps
        while pg.phase == "stream" and k < n:
            s = min(int(np.searchsorted(sub_end, t, side="right")), len(subs) - 1)
            tilt = subs[s].tilt_deg
            ex = exit_at(tilt)
            speed = math.sqrt(ex.v_radial_m_s**2 + ex.v_tangential_m_s**2 + ex.v_vertical_m_s**2)
            interval = max(spacing / max(speed, 0.5), eng.dt_s)
            due = int(np.searchsorted(release, t + interval, side="right"))
            if due > k:
                self.check_chute_clear(burden, tilt)
                if self._release(ex, order[k:due], classes, dens, mi, dump_no, spacing):
                    k, pg.held_s = due, 0.0
                else:   # a parcel still sits where the batch would go: it waits (the hopper keeps feeding)
                    pg.held_s += interval
                    pg.holds += 1
                    if pg.held_s > self.MAX_HOLD_S:
                        raise RuntimeError(
                            f"dump {dump_no}: the stream could not be released for {pg.held_s:.1f} s of furnace time: "
                            f"parcels stay in the release zone at the chute tip (r = {ex.tip_r_m:.2f} m, z = "
                            f"{ex.tip_z_m:.2f} m, tilt {tilt:g} deg): the burden reaches the tip; lower "
                            "furnace.stockline_setpoint_m or raise chute.pivot_height_m")
            steps = max(1, int(round(interval / eng.dt_s)))
            psteps += steps * int(np.sum(eng.particles.frozen == 0))
            eng.run(steps)
            t += steps * eng.dt_s
            self.azimuth_rad = (self.azimuth_rad + omega * steps * eng.dt_s) % (2.0 * math.pi)
            self._freeze(steps * eng.dt_s)
            self._report(t, float(sub_end[-1]) + d.settle_time_s, k, n, wall0)
            pg.t, pg.k, pg.psteps = t, k, psteps
            self._maybe_mid(pg, wall0)
        if pg.phase != "settle":
            pg.phase, pg.stream_s = "settle", t
        settle_end = pg.stream_s + d.settle_time_s
        chunk = max(1, int(round(0.05 / eng.dt_s)))
        while t < settle_end:
            moving = eng.particles.frozen == 0
            if not moving.any():
                break
            v = np.linalg.norm(eng.particles.velocity_m_s[moving], axis=1)
            if v.max() < d.freeze_speed_m_s:
                break
            steps = min(chunk, max(1, int(round((settle_end - t) / eng.dt_s))))
            psteps += steps * int(moving.sum())
            eng.run(steps)
            t += steps * eng.dt_s
            self._freeze(steps * eng.dt_s)
            self._report(t, float(sub_end[-1]) + d.settle_time_s, k, n, wall0)
            pg.t, pg.k, pg.psteps = t, k, psteps
            self._maybe_mid(pg, wall0)
        self.mass_inserted_kg += float(np.sum(masses[order]))
        self._current = None
        self._bank_deep(min_count=1)
        top = self.surface(burden)
        before = burden.surface().copy()
        burden.add_layer(top, LayerInfo(mi, dump_no, cycle_no, 0))
        layer_volume = burden.volume_between(before, burden.surface())
        self.stats.append(DemDumpStats(n, eng.steps_done - pg.steps0, psteps, time.perf_counter() - wall0,
                                       int(np.sum(eng.particles.frozen)) + len(self.bank), t, pg.holds,
                                       float(eng.peak_overlap[0])))
        # the chute tip's radius per tilt of the dump (trajectory stream), whatever part ran since a resume
        landing = ([float(exit_at(t).tip_r_m) for t in dict.fromkeys(sub.tilt_deg for sub in subs)]
                   if self.uchute is None else [])
        return DumpResult(mass_kg, mass_kg / mat.bulk_density_kg_m3, layer_volume, sum(s.duration_s for s in subs),
                          landing, len(subs), None)

    def _stream_on_chute(self, dump, subs, pg: DumpProgress, classes, release, mi, dump_no, wall0, d):
        """dem.chute = 'walls': parcels fall from the spout onto the moving DEM chute.

        The spout exit is a vertical cylinder of radius dem.spout_radius_m on the axis,
        dem.spout_gap_m above the pivot; parcels leave it downwards at the feed speed of
        seed 000 Eq. 1, placed without overlap (charging.dem.insertion.place_kernel).  The
        chute follows the dump's rings at the tilt rate and turns at rpm (ChuteDriver)."""
        case, eng = self.case, self.engine
        ch = case.chute
        prog = TiltProgram.from_rings(dump.rings, ch.notch_angles_deg, ch.rpm, ch.tilt_rate_deg_s)
        order, dens = pg.order, pg.dens
        if math.isnan(pg.driver_t0_s):
            last = getattr(self, "chute_tilt_deg", float(ch.notch_angles_deg[0]))
            if abs(prog.tilts_deg[0] - last) > 1e-9:   # to the first notch with the hopper closed
                move = TiltProgram((last, prog.tilts_deg[0]), (0.0, 0.0), ch.tilt_rate_deg_s)
                pre = ChuteDriver(eng, self.uchute, move, ch.rpm, azimuth0_deg=math.degrees(self.azimuth_rad))
                pre.advance(move.duration_s())
                self.azimuth_rad = math.radians(pre.state(eng.time_s)[2]) % (2.0 * math.pi)
            pg.driver_t0_s, pg.driver_az0_deg = eng.time_s, math.degrees(self.azimuth_rad)
        # the chute's step per chunk: the driver's 0.1·skin = 0.1·R_max (skin = R_max here), not capped
        # at chute.wall_step_bound_m as a delivery scene's is: that bound follows dem.overlap_guard, and a
        # run resumed with a raised guard must be the run made with it from the start (coupling.cli).
        # With dem.chute = "walls", mio-1to3's and yu-1to10's parcels step 1.3 and 1.5 times the bound,
        # where tata-d1-hybrid still ran at twice it (docs/dem-chute.md)
        driver = ChuteDriver(eng, self.uchute, prog, ch.rpm, azimuth0_deg=pg.driver_az0_deg)
        driver.t0_s = pg.driver_t0_s
        per = driver.chunk_steps()
        d_max = max(c.diameter_m for c in classes)
        height = max(2.5 * d_max, 0.1)
        centre = np.array([0.0, 0.0, ch.pivot_height_m + d.spout_gap_m])
        spout_check(d.spout_radius_m, classes, dump.material)
        v = np.array([0.0, 0.0, -self.feed_speed_m_s])
        t, k, n, backlog = pg.t, pg.k, len(order), pg.backlog
        while k < n:
            driver.set_walls(eng.time_s + 0.5 * per * eng.dt_s)
            eng.run(per)
            t += per * eng.dt_s
            due = int(np.searchsorted(release, t, side="right"))
            if due > k:
                idx = order[k:due]
                rad = np.array([0.5 * classes[j].diameter_m for j in idx])
                p = eng.particles
                near = np.all(np.abs(p.position_m - (centre + [0.0, 0.0, 0.5 * height])) <=
                              [d.spout_radius_m + d_max, d.spout_radius_m + d_max, 0.5 * height + d_max], axis=1)
                u = self.rng.random((len(idx), 30, 3))
                pos, ok = place_kernel(np.ascontiguousarray(p.position_m[near]), np.ascontiguousarray(p.radius_m[near]),
                                       rad, u, centre, d.spout_radius_m, height, 2.0 * d_max, eng.wall_kind,
                                       eng.wall_geom)
                ok = ok.astype(bool)
                run_ok = int(np.argmin(ok)) if not ok.all() else len(ok)   # keep the release order
                if run_ok:
                    sel = idx[:run_ok]
                    new = Particles.create(pos[:run_ok], radius_m=rad[:run_ok],
                                           density_kg_m3=np.array([dens[j] for j in sel]),
                                           material=np.array([classes[j].dem_material for j in sel], np.int32),
                                           velocity_m_s=v, dump_id=dump_no,
                                           rolling_coef=rolling_alphas(case, np.full(run_ok, mi), self.rng))
                    self._grow(eng.add_particles(self._nudged(new)), mi)
                    k += run_ok
                backlog = due - k
            self.azimuth_rad = math.radians(driver.state(eng.time_s)[2]) % (2.0 * math.pi)
            self._freeze(per * eng.dt_s)
            self._report(t, float(release[-1]) + d.settle_time_s, k, n, wall0)
            pg.t, pg.k, pg.backlog = t, k, backlog
            pg.psteps += per * int(np.sum(eng.particles.frozen == 0))
            self._maybe_mid(pg, wall0)
        self.max_backlog = max(getattr(self, "max_backlog", 0), backlog)
        self.chute_tilt_deg = float(driver.state(eng.time_s)[0])
        # the chute stays where the program left it while the bed settles

    def _report(self, t_s, total_s, inserted, to_insert, wall0) -> None:
        now = time.perf_counter()
        if self.progress is None or now - self._last_progress < 1.0:
            return
        self._last_progress = now
        p = self.engine.particles
        self.progress({"simulated_s": t_s, "dump_s": total_s, "parcels": len(p) + len(self.bank),
                       "frozen": int(np.sum(p.frozen)) + len(self.bank),
                       "inserted": inserted, "to_insert": to_insert, "wall_s": now - wall0})

    def check_progress(self, prog: dict, dump_no: int, eng_path: Path, ch_path: Path) -> None:
        """Refuse (ResumeRefused) an in-dump checkpoint this case cannot continue: a gated sector
        stream's release times need the chute's azimuth at the dump's start, which checkpoints
        written before the gated stream existed do not hold."""
        if (self.sector is not None and self.case.dem.sector_stream == "gated"
                and not math.isfinite(prog.get("stream_az0_rad", math.nan))):
            raise ResumeRefused(
                f"{ch_path}: this in-dump checkpoint of dump {dump_no} was written before the gated sector "
                "stream (dem.sector_stream, the default since 2026-12-24) and holds no start azimuth for it; "
                "continue from the last complete dump instead: delete "
                f"{eng_path.name} and {ch_path.name} and run --resume again (dump {dump_no} is then "
                "charged afresh, with the gated stream)")

    MAX_HOLD_S = 2.0    # the stream may wait this long [s of furnace time] for its release zone to clear

    def _release(self, ex, cls_idx, classes, dens, mi, dump_no, spacing) -> bool:
        """Place one batch at the chute tip: a square grid across the stream, random slots.

        The batch goes in only if none of its parcels would overlap a parcel already there
        (the previous batch, slowed by a tilt change or by the rotation carrying the tip
        under it); otherwise nothing is placed and False is returned: the caller holds the
        stream one release interval and tries again with the parcels due by then.  Without
        this, a batch released into the previous one starts with an overlap of up to the
        parcels' whole radius (tilt 20 deg/s in a mio-1to3 trial: 1.34 R, the engine's
        overlap guard stopped the run)."""
        m = len(cls_idx)
        phi = self.azimuth_rad
        if self.sector is not None:   # the chute seen in the sector: its azimuth modulo Θ
            phi = math.fmod(phi, self.sector.theta_rad)
        c, s = math.cos(phi), math.sin(phi)
        er, et = np.array([c, s, 0.0]), np.array([-s, c, 0.0])
        v = ex.v_radial_m_s * er + ex.v_tangential_m_s * et + np.array([0.0, 0.0, ex.v_vertical_m_s])
        tip = ex.tip_r_m * er + np.array([0.0, 0.0, ex.tip_z_m])
        vhat = v / exact.norm(v)
        a = np.cross(vhat, [0.0, 0.0, 1.0])
        a = et if exact.norm(a) < 1e-9 else a / exact.norm(a)
        b = np.cross(vhat, a)
        side = int(math.ceil(math.sqrt(m)))
        slots = self.rng.permutation(side * side)[:m]
        u = (slots % side - 0.5 * (side - 1)) * spacing
        w = (slots // side - 0.5 * (side - 1)) * spacing
        pos = tip + u[:, None] * a + w[:, None] * b
        rad = np.array([0.5 * classes[j].diameter_m for j in cls_idx])
        if self._occupied(pos, rad):
            return False
        rho = np.array([dens[j] for j in cls_idx])
        dm = np.array([classes[j].dem_material for j in cls_idx], np.int32)
        new = Particles.create(pos, radius_m=rad, density_kg_m3=rho, material=dm, velocity_m_s=v, dump_id=dump_no,
                               rolling_coef=rolling_alphas(self.case, np.full(m, mi), self.rng))
        pids = self.engine.add_particles(self._nudged(new))
        self._grow(pids, mi)
        return True

    def _nudged(self, new: Particles) -> Particles:
        """``new`` with its first parcel moved `nudge_m` along x, once (then `nudge_m` is 0): the
        smallest change of a run, whose outcome measures the chaos of the heap (coupling/scatter.py)."""
        if self.nudge_m:
            new.position_m[0, 0] += self.nudge_m
            self.nudge_m = 0.0
        return new

    def _occupied(self, pos_m: np.ndarray, radius_m: np.ndarray) -> bool:
        """Whether any sphere (pos_m, radius_m) overlaps a parcel in the engine (|x_i - x_j| < r_i + r_j)."""
        p = self.engine.particles
        if len(p) == 0:
            return False
        centre = pos_m.mean(axis=0)
        reach = float(np.max(np.linalg.norm(pos_m - centre, axis=1)) + radius_m.max() + p.radius_m.max())
        near = np.flatnonzero(np.linalg.norm(p.position_m - centre, axis=1) < reach)
        if len(near) == 0:
            return False
        gap = np.linalg.norm(pos_m[:, None, :] - p.position_m[near][None, :, :], axis=2)
        return bool(np.any(gap < radius_m[:, None] + p.radius_m[near][None, :]))

    def _grow(self, pids: np.ndarray, mi: int) -> None:
        top = int(pids.max()) + 1
        if top > len(self.case_material):
            self.case_material = np.concatenate([self.case_material, np.full(top - len(self.case_material), -1)])
            self.slow_s = np.concatenate([self.slow_s, np.zeros(top - len(self.slow_s))])
            self.support = np.concatenate([self.support, np.zeros(top - len(self.support), bool)])
        self.case_material[pids] = mi
        self.slow_s[pids] = 0.0


    # ---- the surface and descent ---------------------------------------------------
    def all_particles(self) -> Particles:
        """The engine's parcels and the bank's (module docstring), in one structure."""
        if self.engine is None:
            return Particles.empty()
        return Particles.concat([self.engine.particles, self.bank]) if len(self.bank) else self.engine.particles

    def in_bed(self) -> Particles:
        """The parcels in the furnace below the throat top (not those held on the chute's ribs)."""
        p = self.all_particles()
        return p.subset(p.position_m[:, 2] - p.radius_m < self.throat.top_m)

    def surface(self, burden: Burden) -> np.ndarray:
        """The parcels' surface at the burden's nodes, never below the current surface (the
        support's held parcels left out, as in FrozenBed._polar_tops)."""
        p = self.in_bed()
        p = p.subset(~self.support[p.pid])
        z_old = burden.surface()
        r_nodes = burden.radii(z_old)
        z = surface_at_nodes(p.position_m, p.radius_m, r_nodes, self.throat.radius_m, self.case.dem.surface_bins,
                             self.case.dem.sector_deg, r_min_m=self.surface_r_min_m)
        z = np.minimum(z, self.throat.top_m)
        if np.any(z >= self.throat.top_m):
            raise OverfillError(f"the parcels reach the throat top (z = {self.throat.top_m:g} m)")
        return np.maximum(z, z_old)

    def cycle_cells(self, burden: Burden, cycle: int) -> tuple[np.ndarray, np.ndarray]:
        """The cycle's ore and coke thickness per polar cell of the stock-line estimate, read off
        the parcels now (after its last dump): (bins, cells) each [m], NaN where a cell has no
        parcel (charging.dem_surface.dump_cell_thickness; the support's held parcels left out,
        as in `surface`).  A dump counts toward the ore by its material's ore solid fraction."""
        mine = sorted({info.dump: info.material for info in burden.info if info.cycle == cycle}.items())
        p = self.in_bed()
        p = p.subset(~self.support[p.pid])
        h = dump_cell_thickness(p.position_m, p.radius_m, p.dump_id, [k for k, _ in mine], self.throat.radius_m,
                                self.case.dem.surface_bins, self.case.dem.sector_deg, r_min_m=self.surface_r_min_m)
        f = np.array([burden.materials[m].ore_solid_fraction for _, m in mine])[:, None, None]
        return np.sum(f * h, axis=0), np.sum((1.0 - f) * h, axis=0)

    def descend(self, law, duration_s: float) -> float:
        """Move the parcels with the kinematic field for `duration_s`; returns the mass removed [kg]."""
        if self._resume is not None:   # an in-dump checkpoint holds the parcels after this descent
            return 0.0
        if self.engine is None or duration_s <= 0.0 or len(self.engine.particles) + len(self.bank) == 0:
            return 0.0
        gone_bank = self._move_down(self.bank, law, duration_s)
        removed = float(self.bank.mass_kg[gone_bank].sum()) if gone_bank.any() else 0.0
        if gone_bank.any():
            self.bank = self.bank.subset(~gone_bank)
        p = self.engine.particles
        gone = self._move_down(p, law, duration_s)
        if gone.any():
            removed += float(p.mass_kg[gone].sum())
            self.engine.remove(gone)
        else:
            self.engine.rebuild()
        self.mass_removed_kg += removed
        return removed

    def _move_down(self, p: Particles, law, duration_s: float) -> np.ndarray:
        """Move `p` in place with the descent field; returns the mask of parcels that left."""
        t = self.throat
        if len(p) == 0:
            return np.zeros(0, bool)
        inside = p.position_m[:, 2] - p.radius_m < t.top_m     # not the parcels held on the chute's ribs
        x, y, z = p.position_m[inside, 0], p.position_m[inside, 1], p.position_m[inside, 2]
        r = np.hypot(x, y)
        rw = t.wall_radius(z)
        xi = np.minimum(r / rw, 1.0)
        zeta = t.zeta(z) - law.speed(xi * t.radius_m) * duration_s
        gone = np.zeros(len(p), bool)
        z_new = t.z_of_zeta(np.maximum(zeta, float(t.zeta(t.domain_bottom_m))))
        gone[inside] = z_new - p.radius_m[inside] <= t.domain_bottom_m   # reached the domain bottom
        scale = np.where(r > 0.0, xi * t.wall_radius(z_new) / np.where(r > 0.0, r, 1.0), 1.0)
        p.position_m[inside, 0] *= scale
        p.position_m[inside, 1] *= scale
        p.position_m[inside, 2] = z_new
        p.velocity_m_s[inside] = 0.0
        p.omega_rad_s[inside] = 0.0
        return gone

    # ---- for the cell grid ---------------------------------------------------------
    def particle_arrays(self) -> dict:
        """Parcels with what the cell binning needs (coupling.particle_fields)."""
        p = self.in_bed() if self.engine is not None else Particles.empty()
        p = p.subset(p.dump_id > 0)          # the initial bed's parcels are a support, not the bed
        mats = self.case_material[p.pid] if len(p) else np.zeros(0, np.int64)
        cg = np.ones(len(self.materials))
        for mi, cl in self.classes.items():
            cg[mi] = cl[0].diameter_m / cl[0].true_diameter_m
        props = self.materials
        return {"position_m": p.position_m, "radius_m": p.radius_m, "material": mats,
                "true_diameter_m": 2.0 * p.radius_m / cg[mats] if len(p) else np.zeros(0),
                "shape_factor": np.array([props[m].shape_factor for m in mats]),
                "ore_fraction": np.array([props[m].ore_solid_fraction for m in mats]),
                "particle_density_kg_m3": np.array([props[m].particle_density_kg_m3 for m in mats]),
                "material_porosity": np.array([m.porosity for m in props]),
                "n_materials": len(props), "sector_deg": self.case.dem.sector_deg}


    # ---- figures -------------------------------------------------------------------
    def conservation(self) -> dict:
        p = self.all_particles()
        held = float(p.mass_kg.sum())
        supplied = self.mass_initial_kg + self.mass_inserted_kg
        if self._current is not None:   # stopped inside a dump: the parcels released so far
            pg, masses = self._current
            supplied += float(np.sum(masses[pg.order[:pg.k]]))
        return {"parcel_mass_rel_error": abs(held + self.mass_removed_kg - supplied) / max(supplied, 1e-300),
                "parcel_mass_supplied_kg": supplied, "parcel_mass_in_bed_kg": held,
                "parcel_mass_removed_kg": self.mass_removed_kg, "parcels": len(p),
                "parcels_frozen": int(np.sum(p.frozen)) if len(p) else 0, "parcels_banked": len(self.bank)}
