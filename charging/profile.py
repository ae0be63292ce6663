"""The fast stock-line charging model `profile` (seed 000 §2.3).

Each sub-ring of a dump lands where the centre line of its stream meets the
current surface (trajectory.py) and builds a pile there: a crest at height h
with the inner repose angle α toward the axis and the outer angle β toward
the wall,

    p(r; h) = h − tan α·(r_c − r)  (r ≤ r_c),   h − tan β·(r − r_c)  (r > r_c),

and the new stock line is z_new = max(z_old, min(p, z_top)).  The crest
height is raised until the ring's volume is matched exactly (seed 000
Eqs. 10–12, done here with the exact piecewise-linear quadrature):

    2π·R²·Σ_i w_i·(zeta(z_new,i) − zeta(z_old,i)) = m_ring / ρ_bulk.

The axis needs no special case (the inner flank reaches it, the pile is a
cone there) and the wall bounds the outer flank; a stream that would fly past
the wall slides down it and piles from the wall inward.  A ring that cannot
fit below the throat top is refused with the dump named (`OverfillError`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .burden import Burden, LayerInfo
from .heap_segregation import ring_shift
from .mixed_layer import coke_collapse
from .pile_kernel import crest_height, new_stock_line, pile_volume
from .program import dump_schedule
from .trajectory import chute_exit, stream_lines

G = 9.81


class OverfillError(RuntimeError):
    """A dump does not fit in the throat above the current surface."""


@dataclass
class DumpResult:
    mass_kg: float
    volume_m3: float  # mass / bulk density
    layer_volume_m3: float  # geometric volume of the dump's own ring layers (ore in a mixed layer excluded)
    duration_s: float
    landing_r_m: list[float]
    sub_rings: int
    mixed: dict | None


class ProfileCharger:
    """Charges dumps onto a `Burden` with the stock-line model."""

    #: the stock line is measured at every radius (a DEM sector's charger sets its pole's reach)
    surface_filled_below_m = 0.0

    def __init__(self, case, throat, materials, material_index: dict[str, int]):
        self.case = case
        self.throat = throat
        self.materials = materials
        self.index = material_index
        ch = case.chute
        self.feed_speed_m_s = math.sqrt(ch.hopper_exit_speed_m_s**2 + 2 * G * ch.spout_height_m) * ch.spout_correction
        self.flight_gas = None   # charging.flight_drag.FlightGas: the free flight's gas drag (model.flight_drag)

    # -- one ring ------------------------------------------------------------
    def _frictions(self, mat) -> tuple[float, float, float | None]:
        liner = self.case.chute.liner
        if liner == "straight":
            return mat.chute_friction, mat.burden_friction, None
        if liner == "rockbox":
            return mat.burden_friction, mat.burden_friction, None
        return mat.chute_friction, mat.burden_friction, self.case.chute.hybrid_rib_fraction * self.case.chute.length_m

    def landing(self, burden: Burden, mat, tilt_deg: float, mass_rate_kg_s: float, path: bool = False):
        """Where the stream's centre line lands on ``burden``'s surface (a Landing; with ``path``,
        its (r, z, Landing) from the chute tip: trajectory.flight_path)."""
        ch = self.case.chute
        mu_liner, mu_burden, split = self._frictions(mat)
        z = burden.surface()
        r = burden.radii(z)
        exit_ = chute_exit(ch.length_m, tilt_deg, ch.rpm, 0.5 * (mu_liner + mu_burden), self.feed_speed_m_s,
                           ch.pivot_height_m)
        thickness = mass_rate_kg_s / (mat.bulk_density_kg_m3 * max(exit_.speed_m_s, 0.1) * ch.width_m)
        lines = stream_lines(ch.length_m, tilt_deg, ch.rpm, mu_liner, mu_burden, self.feed_speed_m_s,
                             ch.pivot_height_m, thickness, r, z, float(r[-1]), friction_split_m=split,
                             which=("centre",), drag=self.flight_gas and self.flight_gas.on(mat), paths=path)
        return lines["centre"]

    def stream_paths(self, burden: Burden) -> list[dict]:
        """The centre stream line of each ring of the program (its notches, not the sub-rings of
        the tilt moves) onto ``burden``'s surface: material, notch, tilt, the chute's line from
        pivot to tip, and the path to the landing (trajectories.png)."""
        ch, case = self.case.chute, self.case
        out = []
        for d, dump in enumerate(case.program.dumps):
            mat = self.materials[self.index[dump.material]]
            _, rate = dump_schedule(dump.rings, ch.notch_angles_deg, ch.rpm, dump.mass_t * 1e3, ch.tilt_rate_deg_s,
                                    case.model.tilt_step_deg)
            for notch in dict.fromkeys(ring.notch for ring in dump.rings):
                tilt = float(ch.notch_angles_deg[notch - 1])
                pr, pz, land = self.landing(burden, mat, tilt, rate, path=True)
                a = math.radians(tilt)
                out.append({"dump": d + 1, "material": dump.material, "notch": notch, "tilt_deg": tilt,
                            "chute_r_m": [0.0, ch.length_m * math.sin(a)],
                            "chute_z_m": [ch.pivot_height_m, ch.pivot_height_m - ch.length_m * math.cos(a)],
                            "r_m": pr, "z_m": pz, "landing_r_m": land.r_m})
        return out

    def pile(self, burden: Burden, r_c: float, mat, volume_m3: float) -> np.ndarray:
        """New surface after one ring of `volume_m3` lands with its crest at r_c."""
        t = self.throat
        z_old = burden.surface()
        r = burden.radii(z_old)
        inner, outer = mat.repose_angles_deg(r_c, t.radius_m)
        tan_in, tan_out = math.tan(math.radians(inner)), math.tan(math.radians(outer))
        slope = np.where(r <= r_c, tan_in * (r_c - r), tan_out * (r - r_c))
        w = burden.weights
        scale = 2.0 * math.pi * t.radius_m**2
        target = volume_m3 / scale
        args = (z_old, slope, w, t.top_m, t.throat_bottom_m, t.radius_m, t.cot_shaft)
        h_lo = float(z_old.min())
        h_hi = t.top_m + max(tan_in, tan_out) * float(r[-1]) + 1.0
        room = pile_volume(h_hi, *args)
        if room < target:
            raise OverfillError(
                f"the ring needs {volume_m3:.1f} m3 but only {room * scale:.1f} m3 is left below the "
                f"throat top (z = {t.top_m:g} m)")
        h = crest_height(*args, target, h_lo, h_hi)
        # bisection ends at adjacent floats of h: allow that round-off (1e-14 m of mean thickness) beside rtol
        err = abs(pile_volume(h, *args) - target)
        if err > self.case.model.volume_rtol * target + 1e-14:
            raise RuntimeError(f"ring volume matched only to {err / target:.2e} relative (raise model.volume_rtol "
                               "or model.radial_nodes)")
        return new_stock_line(h, z_old, slope, t.top_m)

    def size_shift(self, burden: Burden, top: np.ndarray, r_c: float, mat) -> np.ndarray | None:
        """The ring's size shift (δ(1/d32), δd̄) at the nodes, its crest at r_c (charging/heap_segregation.py)."""
        if not mat.heap_segregation > 0.0:
            return None
        t = self.throat
        z_old = burden.surface()
        h = t.zeta(np.maximum(top, z_old)) - t.zeta(z_old)
        return ring_shift(burden.xi, burden.radii(z_old), r_c, h, mat.heap_segregation, mat.class_diameters_m,
                          mat.class_mass_fractions)

    def check_chute_clear(self, burden: Burden, tilt_deg: float) -> None:
        """Refuse a stock line that reaches the chute tip (the chute would be buried)."""
        ch = self.case.chute
        a = math.radians(tilt_deg)
        tip_r, tip_z = ch.length_m * math.sin(a), ch.pivot_height_m - ch.length_m * math.cos(a)
        z = burden.surface()
        z_tip = float(np.interp(tip_r, burden.radii(z), z))
        if z_tip >= tip_z:
            raise OverfillError(f"the burden rises to z = {z_tip:.3f} m under the chute tip "
                                f"(tip at r = {tip_r:.2f} m, z = {tip_z:.3f} m): the chute tip is buried")

    # -- one dump ------------------------------------------------------------
    def charge_dump(self, burden: Burden, dump, dump_no: int, cycle_no: int) -> DumpResult:
        case = self.case
        mi = self.index[dump.material]
        mat = self.materials[mi]
        mass_kg = dump.mass_t * 1000.0
        subs, rate = dump_schedule(dump.rings, case.chute.notch_angles_deg, case.chute.rpm, mass_kg,
                                   case.chute.tilt_rate_deg_s, case.model.tilt_step_deg)
        mixed = None
        ore_left_kg = mass_kg
        top_info = burden.info[-1] if burden.info else None
        if (case.model.coke_collapse and mat.kind == "ore" and top_info is not None
                and self.materials[top_info.material].kind == "coke"):
            first = self.landing(burden, mat, subs[0].tilt_deg, rate)
            mixed_name = f"mixed:{self.materials[top_info.material].name}+{mat.name}"
            mixed = coke_collapse(burden, mi, self.index[mixed_name], mass_kg, first, case.model.mixed_layer,
                                  dump_no, cycle_no)
            ore_left_kg -= mixed["ore_mass_kg"]
        landings = []
        ring_volume = 0.0
        scale = ore_left_kg / mass_kg
        for k, sub in enumerate(subs):
            vol = sub.mass_kg * scale / mat.bulk_density_kg_m3
            try:
                land = self.landing(burden, mat, sub.tilt_deg, rate)
                top = self.pile(burden, land.r_m, mat, vol)
                shift = self.size_shift(burden, top, land.r_m, mat)
                burden.add_layer(top, LayerInfo(mi, dump_no, cycle_no, k + 1, shift))
                self.check_chute_clear(burden, sub.tilt_deg)
            except (OverfillError, ValueError) as exc:
                raise OverfillError(f"dump {dump_no} (cycle {cycle_no}, {dump.material}, {dump.mass_t:g} t), "
                                    f"sub-ring {k + 1} ({sub.label}): {exc}") from None
            ring_volume += burden.volume_between(burden.bottom_of(len(burden.tops) - 1), top)
            landings.append(land.r_m)
        duration = sum(s.duration_s for s in subs)
        return DumpResult(mass_kg, mass_kg / mat.bulk_density_kg_m3, ring_volume, duration,
                          landings, len(subs), mixed)
