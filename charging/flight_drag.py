"""Gas drag on the burden's free flight from the chute tip (`model.flight_drag`).

The top gas rises through the free board above the stock line while the burden falls through
it.  On a particle of diameter d and density ρ_p in gas of density ρ_g and viscosity μ rising
at w (inertial frame, z up), with the relative velocity v_rel = v − w·ẑ::

    dv/dt = −g (1 − ρ_g/ρ_p) ẑ − (3/4) (ρ_g/ρ_p) (C_d / d) |v_rel| v_rel

(buoyancy and drag on a sphere; e.g. Clift, Grace & Weber, *Bubbles, Drops and Particles*,
1978, ch. 5), with the Schiller–Naumann drag coefficient

    C_d = 24/Re (1 + 0.15 Re^0.687)   for Re = ρ_g |v_rel| d / μ ≤ 1000,   0.44 above

(Clift et al., Table 5.2; the two meet within 2 % at Re = 1000), or, for a lump of sphericity
φ < 1 (the material's shape factor; `model.flight_drag_law = "haider_levenspiel"`, the default),
Haider & Levenspiel's correlation (Powder Technol. 58 (1989) 63–70, their Eq. 10)::

    C_d = 24/Re (1 + A Re^B) + C / (1 + D/Re)
    A = exp(2.3288 − 6.4581 φ + 2.4486 φ²),     B = 0.0964 + 0.5565 φ
    C = exp(4.905 − 13.8944 φ + 18.4222 φ² − 10.2599 φ³)
    D = exp(1.4681 + 12.2584 φ − 20.7322 φ² + 15.8855 φ³)

with d the diameter of the sphere of the lump's volume, taken as the material's Sauter
diameter of its sieve sizes.  At φ = 0.65 and Re = 2·10⁴ it gives C_d = 2.35, over five times
the sphere's.  The gas velocity is
uniform (the mean superficial velocity of the top gas over the throat area): the free
board's real field, faster over the centre where the burden lets more gas through, is the
gas solve's and is not fed back to the flight.

Drag acts along the relative velocity and the gas has no horizontal part, so the horizontal
drag is antiparallel to the horizontal velocity: the stream keeps its vertical plane and
its horizontal path is the straight line of the drag-free flight, travelled more slowly.
The flight does not depend on the surface it lands on, so each (chute exit, particle, gas)
flight is integrated once (DOP853, rtol 1e-10) to below the domain and cached; a landing is
then found on its dense output (charging/trajectory.py, `landing_point`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from . import exact

RE_NEWTON = 1000.0          # above it C_d is Newton's constant 0.44
CD_NEWTON = 0.44
_MAX_FLIGHT_S = 60.0        # guard: a throat's flight takes about a second


@dataclass(frozen=True)
class FlightDrag:
    """A particle in the rising top gas (SI units; gas_velocity_m_s upward): a sphere
    (Schiller–Naumann) if ``sphericity`` is None, else a lump of that sphericity
    (Haider–Levenspiel)."""

    diameter_m: float
    particle_density_kg_m3: float
    gas_density_kg_m3: float
    gas_viscosity_pa_s: float
    gas_velocity_m_s: float
    sphericity: float | None = None

    def __post_init__(self):
        for name in ("diameter_m", "particle_density_kg_m3", "gas_density_kg_m3", "gas_viscosity_pa_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"FlightDrag.{name} must be a positive finite number, got {v!r}")
        if not (math.isfinite(self.gas_velocity_m_s) and self.gas_velocity_m_s >= 0.0):
            raise ValueError(f"FlightDrag.gas_velocity_m_s must be >= 0, got {self.gas_velocity_m_s!r}")
        if self.sphericity is not None and not 0.0 < self.sphericity <= 1.0:
            raise ValueError(f"FlightDrag.sphericity must be in (0, 1], got {self.sphericity!r}")


@dataclass(frozen=True)
class FlightGas:
    """The gas the burden flies through: density, viscosity, upward velocity (SI)."""

    density_kg_m3: float
    viscosity_pa_s: float
    velocity_m_s: float
    law: str = "haider_levenspiel"      # or "sphere" (model.flight_drag_law)

    def on(self, mat) -> FlightDrag:
        """The drag on `mat` (charging.materials.MaterialProps): of its Sauter diameter, and of its
        shape factor as sphericity unless the law is the sphere's."""
        return FlightDrag(mat.sauter_diameter_m, mat.particle_density_kg_m3, self.density_kg_m3,
                          self.viscosity_pa_s, self.velocity_m_s,
                          None if self.law == "sphere" else float(mat.shape_factor))


def drag_coefficient(re: float, sphericity: float | None = None) -> float:
    """C_d(Re): Schiller–Naumann (Newton's 0.44 above Re = 1000) for a sphere, Haider–Levenspiel
    for a lump of the given sphericity (module docstring)."""
    if re <= 0.0:
        return math.inf
    if sphericity is None:
        return 24.0 / re * (1.0 + 0.15 * re**0.687) if re <= RE_NEWTON else CD_NEWTON
    a, b, c, d = haider_levenspiel_coefficients(sphericity)
    return 24.0 / re * (1.0 + a * re**b) + c / (1.0 + d / re)


@lru_cache(maxsize=64)
def haider_levenspiel_coefficients(phi: float) -> tuple[float, float, float, float]:
    """(A, B, C, D) of Haider & Levenspiel's Eq. 10 at sphericity phi."""
    return (math.exp(2.3288 - 6.4581 * phi + 2.4486 * phi**2), 0.0964 + 0.5565 * phi,
            math.exp(4.905 - 13.8944 * phi + 18.4222 * phi**2 - 10.2599 * phi**3),
            math.exp(1.4681 + 12.2584 * phi - 20.7322 * phi**2 + 15.8855 * phi**3))


def acceleration(v: np.ndarray, drag: FlightDrag, g: float) -> np.ndarray:
    """dv/dt of a particle moving at ``v`` (x, y, z; module docstring)."""
    rel = np.array([v[0], v[1], v[2] - drag.gas_velocity_m_s])
    speed = exact.norm(rel)
    ratio = drag.gas_density_kg_m3 / drag.particle_density_kg_m3
    out = -0.75 * ratio * _cd_over_d_times_speed(speed, drag) * rel
    out[2] -= g * (1.0 - ratio)
    return out


def _cd_over_d_times_speed(speed: float, drag: FlightDrag) -> float:
    """C_d |v_rel| / d, finite as |v_rel| -> 0 (the Stokes limit 24 μ / (ρ_g d²))."""
    if speed == 0.0:
        return 24.0 * drag.gas_viscosity_pa_s / (drag.gas_density_kg_m3 * drag.diameter_m**2)
    re = drag.gas_density_kg_m3 * speed * drag.diameter_m / drag.gas_viscosity_pa_s
    return drag_coefficient(re, drag.sphericity) * speed / drag.diameter_m


def terminal_speed_m_s(drag: FlightDrag, g: float = 9.81) -> float:
    """The speed relative to the gas at which drag carries the particle's weight less its
    buoyancy: it falls at this speed minus the gas velocity."""
    ratio = drag.gas_density_kg_m3 / drag.particle_density_kg_m3
    weight = g * (1.0 - ratio)

    def excess(u):
        return 0.75 * ratio * _cd_over_d_times_speed(u, drag) * u - weight

    hi = 1.0
    while excess(hi) < 0.0:
        hi *= 2.0
    return float(brentq(excess, 0.0, hi, xtol=1e-12, rtol=1e-12))


SAMPLES = 1025     # times a flight is sampled at, to bracket its landing (charging/trajectory.py)


@dataclass(frozen=True, eq=False)
class DragFlight:
    """A flight's dense solution: state (x, y, z, vx, vy, vz) at any t in [0, t_end], and its
    SAMPLES evenly spaced samples (times, radius, height), taken once."""

    sol: object
    t_end: float
    times_s: np.ndarray
    r_m: np.ndarray
    z_m: np.ndarray

    def state(self, t):
        return self.sol(t)


@lru_cache(maxsize=1024)     # a flight holds about 60 kB (its dense output and samples)
def flight(x0: float, z0: float, vr: float, vt: float, vz: float, drag: FlightDrag, z_floor_m: float,
           wall_radius_m: float, g: float = 9.81) -> DragFlight:
    """The flight from (x0, 0, z0) at (vr, vt, vz), to the wall or below z_floor_m.  Raises
    ValueError if it does not get there within 60 s (the gas carries the particle)."""
    if terminal_speed_m_s(drag, g) <= drag.gas_velocity_m_s:
        raise ValueError(f"the gas rising at {drag.gas_velocity_m_s:g} m/s carries a particle of "
                         f"{drag.diameter_m * 1e3:.3g} mm and {drag.particle_density_kg_m3:g} kg/m3 up: its "
                         f"terminal speed is {terminal_speed_m_s(drag, g):.3g} m/s")

    def rhs(t, y):
        return np.concatenate([y[3:], acceleration(y[3:], drag, g)])

    def below(t, y):
        return y[2] - z_floor_m

    def wall(t, y):
        return math.hypot(y[0], y[1]) - wall_radius_m

    below.terminal = wall.terminal = True
    below.direction, wall.direction = -1.0, 1.0
    sol = solve_ivp(rhs, (0.0, _MAX_FLIGHT_S), np.array([x0, 0.0, z0, vr, vt, vz]), method="DOP853",
                    rtol=1e-10, atol=1e-12, dense_output=True, events=(below, wall))
    if sol.status != 1:
        raise ValueError(f"the stream did not reach z = {z_floor_m:g} m or the wall within {_MAX_FLIGHT_S:g} s "
                         "of flight")
    t_end = float(sol.t[-1])
    ts = np.linspace(0.0, t_end, SAMPLES)
    st = sol.sol(ts)
    return DragFlight(sol.sol, t_end, ts, np.hypot(st[0], st[1]), st[2])
