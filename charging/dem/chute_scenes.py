"""Chute scenes: a DEM stream on the U-chute against the profile model's chute-exit ODE.

``exit_speed_comparison`` builds a straight (steel) chute at a fixed tilt, inserts a stream
just above its upper part, lets it slide to the tip, records s' of every particle that
passes the tip (chute.TipSampler) and compares the mean with trajectory.chute_exit for the
same liner friction μ.  Two fair set-ups (docs/dem-chute.md):

* ``rotation="locked"``: spheres with I = ∞ slide like the point masses of the ODE, with
  the particle–liner friction μ: compared with chute_exit(μ).
* ``rotation="free"``: spheres roll without slipping on the steel (μ above the rolling
  limit (2/7)·tan θ, θ = 90° − α the slope from the horizontal); a rolling solid sphere
  accelerates at (5/7)·g·cos α, which is the ODE's g·(cos α − μ_eff·sin α) with the
  effective friction μ_eff = (2/7)·cot α: compared with chute_exit(μ_eff).

The stream enters the chute at s0 with the fall speed v_hit = sqrt(v_feed² + 2·g·h̄), h̄
the mean fall height from the insertion volume to the contact; the ODE starts there with
v_hit·cos α (trajectory.chute_exit's own rule: the normal part of the feed is lost).

    python -m charging.dem.chute_scenes            # prints the comparison (docs/dem-chute.md)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..trajectory import chute_exit
from .chute import ChuteDriver, TiltProgram, TipSampler, UChute, chute_frame
from .engine import Engine
from .insertion import SizeClasses, StreamInsertion
from .particles import Particles
from .registry import ContactRegistry, Material, PairModel

G = 9.81


@dataclass(frozen=True)
class ExitComparison:
    tilt_deg: float
    rpm: float
    rotation: str
    friction: float             # liner friction of the DEM pair
    friction_ode: float         # the μ given to chute_exit
    dem_mean_m_s: float         # mean s' at the tip over the recorded particles
    dem_std_m_s: float
    ode_m_s: float
    ode_impact_m_s: float       # the ODE started after the landing impact's friction impulse
    n_exited: int
    n_inserted: int
    start_m: float
    hit_speed_m_s: float
    wall_s: float
    engine: object = field(default=None, repr=False, compare=False)   # the engine at the end

    @property
    def rel_diff(self) -> float:
        return self.dem_mean_m_s / self.ode_m_s - 1.0


def exit_speed_comparison(tilt_deg: float = 45.0, rotation: str = "locked", friction: float = 0.5,
                          rpm: float = 0.0, length_m: float = 1.5, width_m: float = 0.2, diameter_m: float = 0.02,
                          mass_rate_t_s: float = 0.001, feed_s: float = 0.4, feed_speed_m_s: float = 0.5,
                          start_m: float = 0.25, youngs_pa: float = 5.0e7, restitution: float = 0.3,
                          seed: int = 1, liner: str = "straight", run_s: float | None = None) -> ExitComparison:
    """DEM mean chute-exit speed and the ODE's, for one tilt (module docstring)."""
    if rotation not in ("locked", "free"):
        raise ValueError("rotation must be 'locked' or 'free'")
    t0 = time.perf_counter()
    rho, pivot_z = 2500.0, 2.0
    bead = Material("bead", youngs_pa, 0.25, rho)
    steel = Material("steel", youngs_pa, 0.25, 7800.0)
    pp = PairModel("hertz", "tsuji", "mindlin", "none", restitution=restitution, friction=friction)
    reg = ContactRegistry([bead, steel], pairs={("bead", "bead"): pp, ("bead", "steel"): pp,
                                               ("steel", "steel"): pp})
    chute = UChute(length_m, width_m, 0.1, pivot_z, liner=liner, material="steel")
    sizes = SizeClasses((diameter_m,), (1.0,))
    eng = Engine(Particles.empty(), reg, walls=chute.plates(tilt_deg, 0.0, rpm), dt_s=None,
                 template=StreamInsertion.template(sizes, rho), overlap_guard=0.3)
    es, en, et = chute_frame(tilt_deg, 0.0)
    r = 0.5 * diameter_m
    # the spout: a cylinder above the point of the chute where the stream should land
    h_ins = 3.0 * diameter_m
    if tilt_deg < 10.0:   # a (nearly) vertical chute: the spout above the trough's upper end
        start_m = 0.0
        spout_r = min(0.3 * chute.side_height_m, 0.4 * width_m)
        land = chute.point_m(0.0, tilt_deg, 0.0, up_m=0.5 * chute.side_height_m)
        z_bottom = pivot_z + 0.01
    else:                 # above the point where the stream should land (a centre touching at s0)
        land = chute.point_m(start_m, tilt_deg, 0.0, up_m=r)
        spout_r = min(0.06, 0.4 * width_m)
        # the bottom rises by cot α per unit towards the pivot: keep the cylinder clear of it
        z_bottom = land[2] + (spout_r + r) / math.tan(math.radians(tilt_deg)) + 2.0 * r
        if liner != "straight":   # and of the rib tops (a point h above the bottom is h/sin α higher)
            z_bottom += chute.rib_height_m / math.sin(math.radians(tilt_deg))
    centre = np.array([land[0], land[1], z_bottom])
    ins = StreamInsertion(eng, centre, spout_r, h_ins, mass_rate_t_s, sizes, rho, feed_speed_m_s, material=0,
                          seed=seed, lock_rotation=(rotation == "locked"))
    h_fall = z_bottom + 0.5 * h_ins - land[2]
    v_hit = math.sqrt(feed_speed_m_s**2 + 2.0 * G * h_fall)
    sampler = TipSampler(chute, z_floor_m=pivot_z - length_m - 1.0)
    t_feed_end = feed_s

    def step(driver):
        if eng.time_s <= t_feed_end:
            ins.insert()
        sampler(driver)

    drv = ChuteDriver(eng, chute, TiltProgram((tilt_deg,), (1e9,)), rpm, max_chunk_steps=50)
    # run until the chute is empty (or a generous limit), or for run_s
    limit_s = feed_s + 5.0 if run_s is None else float(run_s)
    while eng.time_s < limit_s - 0.5 * eng.dt_s:
        drv.advance(min(0.05, limit_s - eng.time_s), callback=step)
        if run_s is None and eng.time_s > t_feed_end and len(eng.particles) == 0:
            break
    rec = sampler.record()
    if rotation == "locked":
        mu_ode = friction
    else:
        mu_ode = (2.0 / 7.0) / math.tan(math.radians(tilt_deg)) if tilt_deg > 0 else 0.0
    ode = chute_exit(length_m, tilt_deg, rpm, mu_ode, v_hit, pivot_z, start_m=start_m).speed_m_s
    # diagnostic: the ODE started with the along-chute speed the landing impact leaves, the
    # Coulomb impulse μ·(1+e)·v_n taken off v_t (at most v_t sliding, (2/7)·v_t for a free
    # sphere, which then rolls); chute_exit itself keeps the whole along-chute part
    a = math.radians(tilt_deg)
    vt, vn = v_hit * math.cos(a), v_hit * math.sin(a)
    vt_after = vt - min(friction * (1.0 + restitution) * vn, vt if rotation == "locked" else 2.0 / 7.0 * vt)
    ode_impact = chute_exit(length_m, tilt_deg, rpm, mu_ode, vt_after / math.cos(a), pivot_z,
                            start_m=start_m).speed_m_s
    n = len(rec.speed_along_m_s)
    return ExitComparison(tilt_deg, rpm, rotation, friction, mu_ode,
                          float(rec.speed_along_m_s.mean()) if n else float("nan"),
                          float(rec.speed_along_m_s.std()) if n else float("nan"), ode, ode_impact, n,
                          int(round(ins.inserted_kg / ins.mass_k[0])), start_m, v_hit, time.perf_counter() - t0,
                          eng)


def main() -> None:
    print("| tilt | rpm | rotation | ODE μ | DEM s' at tip [m/s] | ODE [m/s] | DEM/ODE − 1 | ODE after impact [m/s] "
          "| DEM/that − 1 | n | run |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for tilt, rpm in ((0.0, 0.0), (30.0, 0.0), (45.0, 0.0), (60.0, 0.0), (45.0, 8.0)):
        for rot in ("locked", "free"):
            c = exit_speed_comparison(tilt, rot, rpm=rpm)
            print(f"| {tilt:g}° | {rpm:g} | {rot} | {c.friction_ode:.3f} | {c.dem_mean_m_s:.3f} ± {c.dem_std_m_s:.3f} | "
                  f"{c.ode_m_s:.3f} | {100 * c.rel_diff:+.1f} % | {c.ode_impact_m_s:.3f} | "
                  f"{100 * (c.dem_mean_m_s / c.ode_impact_m_s - 1):+.1f} % | {c.n_exited}/{c.n_inserted} | "
                  f"{c.wall_s:.1f} s |", flush=True)


if __name__ == "__main__":
    main()
