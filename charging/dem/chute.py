"""The rotating, tilting U-section chute of a bell-less top, built from Plate walls.

Frame and conventions are those of the profile model (charging/trajectory.py): z up, the
furnace axis is the z axis, the chute hangs from a pivot on the axis at ``pivot_z_m``, is
tilted by α from the *vertical* (operators' convention, cases/schema.py ``Chute``) and
turns about the axis at Ω = 2π·rpm/60 (counter-clockwise seen from above for rpm > 0, so
that the tip moves towards +y when the chute points along +x: trajectory.ChuteExit's
``v_tangential = Ω·L·sin α`` > 0).  With φ the azimuth of the chute,

    e_s = ( sin α cos φ,  sin α sin φ, −cos α)   along the chute, pivot → tip
    e_n = ( cos α cos φ,  cos α sin φ,  sin α)   up-outward, normal to the trough bottom
    e_t = (−sin φ,        cos φ,        0    )   across the trough, direction of rotation

(e_n is the "up-outward" stream-thickness direction of trajectory.landing_point, and the
Coriolis force −2Ω ẑ × s'·e_s = −2Ω·s'·sin α·e_t presses the burden on the side wall at −e_t:
the trajectory model's N2).  s is the distance from the pivot along e_s.

Geometry (all Plates, two-sided):

* bottom: the rectangle s ∈ [s_top, L], across ±W/2, in the plane through the pivot spanned
  by e_s and e_t (so burden centres slide at R_i·e_n above the chute axis line of the
  trajectory model);
* two side walls at ±W/2·e_t, height H above the bottom (a U-section taken rectangular);
* liner ribs (rock boxes): transverse plates of height h_rib standing on the bottom at
  s_k = k·spacing (k = 1, 2, ...), across the full width; ``rockbox``: along the whole chute
  (s_k < L), ``hybrid``: on the upper part only, s_k ≤ f·L (f = 2/3 by default: seed 003,
  "approximately two-thirds rock box and one third straight chute"); ``straight``: none
  (steel bottom).  The compartments between ribs fill with burden, so the stream slides on
  burden there (seed 003, Figs. 3–5).

Motion: the chute is a rigid body turning about the pivot o with

    ω = Ω·ẑ + α̇·(e_s × e_n) = Ω·ẑ − α̇·e_t,     v(q) = ω × (q − o)

(d e_s/dt = ω × e_s = Ω·sin α·e_t + α̇·e_n).  ``ChuteDriver`` follows a tilt program at a
finite tilt rate (seed 003: 1.5 deg/s, material keeps flowing during the change) and the
rotation, and rewrites the plates' packed geometry between short run chunks
(``Engine.set_wall_geometry``) at the chunk's mid time.  Within a chunk the plates stand
still while their material points carry the velocity above; the chunk length is chosen so
that no chute point moves more than ``max_wall_step_m`` per chunk.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import exact
from .walls import NGEOM, WALL_PLATE, Plate, plate_geometry

LINERS = ("straight", "rockbox", "hybrid")
MAX_TILT_DEG = 89.0   # as trajectory.chute_exit: beyond it the chute no longer slopes down


def chute_frame(tilt_deg: float, azimuth_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(e_s, e_n, e_t) of the module docstring."""
    a, p = math.radians(tilt_deg), math.radians(azimuth_deg)
    sa, ca, sp, cp = math.sin(a), math.cos(a), math.sin(p), math.cos(p)
    return (np.array([sa * cp, sa * sp, -ca]), np.array([ca * cp, ca * sp, sa]), np.array([-sp, cp, 0.0]))


def check_tilt(tilt_deg: float) -> float:
    t = float(tilt_deg)
    if not (math.isfinite(t) and 0.0 <= t <= MAX_TILT_DEG):
        raise ValueError(f"chute tilt {tilt_deg} deg is outside 0..{MAX_TILT_DEG:g} deg from the vertical "
                         "(at 90 deg and beyond the chute would not slope downwards)")
    return t


@dataclass(frozen=True)
class UChute:
    """A trough of length L (pivot to tip), width W and side height H, with a liner."""

    length_m: float
    width_m: float
    side_height_m: float
    pivot_z_m: float
    liner: str = "straight"
    rib_height_m: float = 0.05
    rib_spacing_m: float = 0.25
    rib_fraction: float = 2.0 / 3.0     # hybrid: share of the length, from the upper end, with ribs
    s_top_m: float = 0.0                # upper end of the trough along e_s (< 0: above the pivot)
    material: str = "steel"
    rib_material: str | None = None     # default: the chute's material

    def __post_init__(self):
        if self.liner not in LINERS:
            raise ValueError(f"liner {self.liner!r} is not one of {LINERS}")
        for name in ("length_m", "width_m", "side_height_m"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"UChute {name} = {getattr(self, name)} must be > 0")
        if not self.s_top_m < self.length_m:
            raise ValueError("UChute s_top_m must be below the tip (< length_m)")
        if self.liner != "straight":
            if not 0.0 < self.rib_height_m <= self.side_height_m:
                raise ValueError(f"rib_height_m = {self.rib_height_m} must be in (0, side_height_m]")
            if not self.rib_spacing_m > 0.0:
                raise ValueError("rib_spacing_m must be > 0")
        if self.liner == "hybrid" and not 0.0 < self.rib_fraction <= 1.0:
            raise ValueError("rib_fraction must be in (0, 1]")

    # ---- layout -------------------------------------------------------------------
    def rib_positions_m(self) -> np.ndarray:
        """s of the ribs: k·spacing for k ≥ 1, below the ribbed length, above the tip."""
        if self.liner == "straight":
            return np.zeros(0)
        ribbed = self.length_m if self.liner == "rockbox" else self.rib_fraction * self.length_m
        tol = 1e-9 * self.length_m
        k = np.arange(1, int(math.floor(ribbed / self.rib_spacing_m + 1e-9)) + 1)
        s = k * self.rib_spacing_m
        return s[(s <= ribbed + tol) & (s < self.length_m - tol) & (s > self.s_top_m + tol)]

    @property
    def n_plates(self) -> int:
        return 3 + len(self.rib_positions_m())

    def plate_names(self) -> list[str]:
        return ["bottom", "side-", "side+"] + [f"rib@{s:.4g}m" for s in self.rib_positions_m()]

    def pivot_m(self) -> np.ndarray:
        return np.array([0.0, 0.0, self.pivot_z_m])

    def reach_m(self) -> float:
        """Largest distance of a chute point from the pivot."""
        s = max(abs(self.s_top_m), self.length_m)
        return math.sqrt(s * s + 0.25 * self.width_m**2 + self.side_height_m**2)

    def point_m(self, s_m: float, tilt_deg: float, azimuth_deg: float, across_m: float = 0.0,
                up_m: float = 0.0) -> np.ndarray:
        """pivot + s·e_s + across·e_t + up·e_n (a point in the chute's frame)."""
        es, en, et = chute_frame(tilt_deg, azimuth_deg)
        return self.pivot_m() + s_m * es + across_m * et + up_m * en

    def omega_rad_s(self, tilt_deg: float, azimuth_deg: float, rpm: float, tilt_rate_deg_s: float) -> np.ndarray:
        """ω = Ω·ẑ − α̇·e_t (module docstring)."""
        _es, _en, et = chute_frame(tilt_deg, azimuth_deg)
        return np.array([0.0, 0.0, 2.0 * math.pi * rpm / 60.0]) - math.radians(tilt_rate_deg_s) * et

    # ---- walls ---------------------------------------------------------------------
    def geometry(self, tilt_deg: float, azimuth_deg: float = 0.0, rpm: float = 0.0,
                 tilt_rate_deg_s: float = 0.0, out: np.ndarray | None = None) -> np.ndarray:
        """Packed Plate rows (n_plates, NGEOM) at this tilt and azimuth, moving at rpm and α̇."""
        check_tilt(tilt_deg)
        es, en, et = chute_frame(tilt_deg, azimuth_deg)
        o = self.pivot_m()
        om = self.omega_rad_s(tilt_deg, azimuth_deg, rpm, tilt_rate_deg_s)
        g = np.zeros((self.n_plates, NGEOM)) if out is None else out
        zero = np.zeros(3)
        L, s0, hw, h = self.length_m, self.s_top_m, 0.5 * self.width_m, self.side_height_m
        mid = o + 0.5 * (L + s0) * es
        half_len = 0.5 * (L - s0)
        plate_geometry(mid, es, et, half_len, hw, zero, om, o, out=g[0])
        plate_geometry(mid - hw * et + 0.5 * h * en, es, en, half_len, 0.5 * h, zero, om, o, out=g[1])
        plate_geometry(mid + hw * et + 0.5 * h * en, es, en, half_len, 0.5 * h, zero, om, o, out=g[2])
        hr = 0.5 * self.rib_height_m
        for k, s in enumerate(self.rib_positions_m()):
            plate_geometry(o + s * es + hr * en, et, en, hw, hr, zero, om, o, out=g[3 + k])
        return g

    def plates(self, tilt_deg: float, azimuth_deg: float = 0.0, rpm: float = 0.0,
               tilt_rate_deg_s: float = 0.0) -> list[Plate]:
        """The chute as Plate walls (for ``Engine(walls=...)``), same rows as ``geometry``."""
        g = self.geometry(tilt_deg, azimuth_deg, rpm, tilt_rate_deg_s)
        rib_mat = self.rib_material or self.material
        out = []
        for k, row in enumerate(g):
            out.append(Plate(tuple(row[0:3]), tuple(row[3:6]), tuple(row[6:9]), float(row[18]), float(row[19]),
                             material=self.material if k < 3 else rib_mat, omega_rad_s=tuple(row[12:15]),
                             origin_m=tuple(row[15:18])))
        return out

    def to_chute_frame(self, x_m: np.ndarray, tilt_deg: float, azimuth_deg: float) -> np.ndarray:
        """(s, across, up) coordinates of points x (K, 3) in the chute's frame."""
        es, en, et = chute_frame(tilt_deg, azimuth_deg)
        p = np.asarray(x_m, float) - self.pivot_m()
        return np.column_stack([p @ es, p @ et, p @ en])


# ---- the tilt program -------------------------------------------------------------------
@dataclass(frozen=True)
class TiltProgram:
    """Notch tilts held for given times, changed at a finite tilt rate (seed 003: 1.5 deg/s).

    α(t): hold notch 0 for hold_s[0], move to notch 1 at ±tilt_rate, hold hold_s[1], ...;
    after the last hold the chute stays.  Matches charging/program.py's timing (a change
    |Δα| takes |Δα|/rate and material flows meanwhile).
    """

    tilts_deg: tuple
    hold_s: tuple
    tilt_rate_deg_s: float = 1.5

    def __post_init__(self):
        if len(self.tilts_deg) == 0 or len(self.tilts_deg) != len(self.hold_s):
            raise ValueError("TiltProgram: one hold time per notch tilt, at least one notch")
        for t in self.tilts_deg:
            check_tilt(t)
        if any(not h >= 0.0 for h in self.hold_s):
            raise ValueError("TiltProgram hold times must be >= 0")
        if not self.tilt_rate_deg_s > 0.0:
            raise ValueError("tilt_rate_deg_s must be > 0")

    @classmethod
    def from_rings(cls, rings, notch_angles_deg, rpm: float, tilt_rate_deg_s: float = 1.5) -> "TiltProgram":
        """From a dump's rings (objects with ``notch`` 1-based and ``revolutions``), as program.py."""
        if not rpm > 0.0:
            raise ValueError("from_rings needs rpm > 0 (the hold time is revolutions·60/rpm)")
        return cls(tuple(float(notch_angles_deg[r.notch - 1]) for r in rings),
                   tuple(r.revolutions * 60.0 / rpm for r in rings), tilt_rate_deg_s)

    def duration_s(self) -> float:
        moves = sum(abs(b - a) for a, b in zip(self.tilts_deg[:-1], self.tilts_deg[1:]))
        return float(sum(self.hold_s) + moves / self.tilt_rate_deg_s)

    def holds(self) -> list[tuple[float, float, float]]:
        """(α [deg], start [s], end [s]) of every hold, in program time (the moves between)."""
        out, t = [], 0.0
        for k, (a, hold) in enumerate(zip(self.tilts_deg, self.hold_s)):
            if k:
                t += abs(a - self.tilts_deg[k - 1]) / self.tilt_rate_deg_s
            out.append((float(a), t, t + float(hold)))
            t += float(hold)
        return out

    def at(self, t_s: float) -> tuple[float, float]:
        """(α [deg], α̇ [deg/s]) at program time t."""
        t = max(0.0, float(t_s))
        for k, (a, hold) in enumerate(zip(self.tilts_deg, self.hold_s)):
            if t < hold:
                return float(a), 0.0
            t -= hold
            if k + 1 == len(self.tilts_deg):
                break
            b = self.tilts_deg[k + 1]
            move = abs(b - a) / self.tilt_rate_deg_s
            if t < move:
                rate = math.copysign(self.tilt_rate_deg_s, b - a)
                return float(a + rate * t), rate
            t -= move
        return float(self.tilts_deg[-1]), 0.0


# ---- the driver ---------------------------------------------------------------------------
def wall_step_bound_m(radius_m, overlap_guard: float) -> float:
    """The largest chute motion per run chunk that keeps a plate's jump at a chunk boundary
    (overlap added at once to a parcel lying on it) to half the guard's overlap of the
    smallest parcel: 0.5·overlap_guard·r_min [m].  Measured on tata-d1-hybrid at 3× (docs/
    dem-chute.md): twice the bound ran, four times it stopped at the guard."""
    return 0.5 * float(overlap_guard) * float(np.min(radius_m))


class ChuteDriver:
    """Moves the chute's plates of an engine along a tilt program and a rotation.

    The engine must hold the chute's plates as walls ``first_wall .. first_wall + n_plates``
    (``UChute.plates``).  ``advance(duration)`` runs the engine in chunks; before each chunk
    the plates are set to the chute's position at the chunk's mid time, with the material
    velocity of the rotation and the tilt rate at that time; ``callback(driver)`` runs after
    each chunk (insertion, sampling).  Azimuth φ(t) = φ0 + 360°·rpm·t/60.
    """

    def __init__(self, engine, chute: UChute, program: TiltProgram, rpm: float, azimuth0_deg: float = 0.0,
                 first_wall: int = 0, max_wall_step_m: float | None = None, max_chunk_steps: int = 200):
        n = chute.n_plates
        if first_wall < 0 or first_wall + n > len(engine.walls) or np.any(
                engine.wall_kind[first_wall:first_wall + n] != WALL_PLATE):
            raise ValueError(f"engine walls {first_wall}..{first_wall + n - 1} must be the chute's {n} plates")
        if not math.isfinite(rpm):
            raise ValueError("rpm must be finite")
        self.engine, self.chute, self.program = engine, chute, program
        self.rpm, self.azimuth0_deg, self.first_wall = float(rpm), float(azimuth0_deg), int(first_wall)
        self.t0_s = engine.time_s
        self.max_wall_step_m = 0.1 * engine.skin_m if max_wall_step_m is None else float(max_wall_step_m)
        if not self.max_wall_step_m > 0.0:
            raise ValueError("max_wall_step_m must be > 0")
        self.max_chunk_steps = int(max_chunk_steps)
        self._geom = np.zeros((n, NGEOM))
        self.chunks = 0
        self.walls_time_s = math.nan   # the time the plates were last set for

    def state(self, time_s: float) -> tuple[float, float, float]:
        """(tilt [deg], tilt rate [deg/s], azimuth [deg]) at engine time."""
        t = time_s - self.t0_s
        tilt, rate = self.program.at(t)
        return tilt, rate, self.azimuth0_deg + 6.0 * self.rpm * t   # 360°/60 s per rpm

    def set_walls(self, time_s: float) -> None:
        tilt, rate, az = self.state(time_s)
        self.walls_time_s = time_s
        self.chute.geometry(tilt, az, self.rpm, rate, out=self._geom)
        for k in range(self.chute.n_plates):
            self.engine.set_wall_geometry(self.first_wall + k, self._geom[k])

    def chunk_steps(self) -> int:
        """Steps per chunk: no chute point moves more than max_wall_step_m in a chunk."""
        w_max = abs(2.0 * math.pi * self.rpm / 60.0) + math.radians(self.program.tilt_rate_deg_s)
        speed = w_max * self.chute.reach_m()
        if speed == 0.0:
            return self.max_chunk_steps
        return max(1, min(self.max_chunk_steps, int(self.max_wall_step_m / (speed * self.engine.dt_s))))

    def advance(self, duration_s: float, callback=None) -> None:
        """Run the engine for duration_s rounded to whole steps, but at least one step for any
        positive duration: a caller looping ``while t < end: advance(end - t)`` then always
        reaches its end (a remainder under half a step once rounded to zero steps, and such a
        loop never ended)."""
        eng = self.engine
        dt = eng.dt_s
        left = max(1, int(round(duration_s / dt))) if duration_s > 0.0 else 0
        per = self.chunk_steps()
        while left > 0:
            n = min(per, left)
            self.set_walls(eng.time_s + 0.5 * n * dt)
            eng.run(n)
            left -= n
            self.chunks += 1
            if callback is not None:
                callback(self)


# ---- sampling at the tip --------------------------------------------------------------------
@dataclass
class TipRecord:
    time_s: np.ndarray          # (K,)
    pid: np.ndarray             # (K,)
    speed_along_m_s: np.ndarray  # s' relative to the chute at the tip
    velocity_m_s: np.ndarray    # (K, 3) inertial velocity
    across_m: np.ndarray        # (K,) position across the trough at the crossing


class TipSampler:
    """Records the particles that have passed the tip plane s = L, then removes them.

    Relative velocity in the chute's frame: v_rel = v − ω × (x − o) (ω, o of the chute at
    that time); s' = v_rel·e_s is trajectory.ChuteExit's ``speed_m_s``.  Particles below
    ``z_floor_m`` are removed without a record.
    """

    def __init__(self, chute: UChute, z_floor_m: float = -math.inf):
        self.chute, self.z_floor_m = chute, float(z_floor_m)
        self._rows: list[tuple] = []

    def __call__(self, driver: ChuteDriver) -> None:
        eng = driver.engine
        p = eng.particles
        if len(p) == 0:
            return
        tilt, rate, az = driver.state(eng.time_s)
        es, en, et = chute_frame(tilt, az)
        rel = p.position_m - self.chute.pivot_m()
        s = exact.rows_dot(rel, es)
        out = s > self.chute.length_m
        low = p.position_m[:, 2] < self.z_floor_m
        if out.any():
            om = self.chute.omega_rad_s(tilt, az, driver.rpm, rate)
            vrel = p.velocity_m_s[out] - np.cross(om, rel[out])
            self._rows.append((np.full(int(out.sum()), eng.time_s), p.pid[out].copy(), exact.rows_dot(vrel, es),
                               p.velocity_m_s[out].copy(), exact.rows_dot(rel[out], et)))
        if (out | low).any():
            eng.remove(out | low)

    def record(self) -> TipRecord:
        if not self._rows:
            z = np.zeros(0)
            return TipRecord(z, np.zeros(0, np.int64), z, np.zeros((0, 3)), z)
        cols = list(zip(*self._rows))
        return TipRecord(np.concatenate(cols[0]), np.concatenate(cols[1]), np.concatenate(cols[2]),
                         np.concatenate(cols[3]), np.concatenate(cols[4]))
