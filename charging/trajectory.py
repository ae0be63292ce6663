"""Burden motion on a rotating bell-less-top chute and its free flight to the stock line.

Frame: z is height (positive up), the furnace axis is the z axis.  The chute hangs from a
pivot on the axis at ``pivot_z_m``, tilted by ``alpha`` from the *vertical* (operators'
convention), and rotates about the axis at ``omega = 2*pi*rpm/60``.  ``s`` is the distance
from the pivot along the chute axis.

On the chute (rotating frame, particle model of the stream as in Park et al., the
project's source paper on bell-less-top burden trajectories; fictitious forces as in
Goldstein, *Classical Mechanics*, 3rd ed., sec. 4.10)::

    s'' = g cos(a) + w^2 s sin(a)^2 - mu |F_perp|
    N1  = g sin(a) - w^2 s sin(a) cos(a)      (on the trough bottom)
    N2  = 2 w s' sin(a)                       (Coriolis, on the trough side wall)
    |F_perp| = sqrt(N1^2 + N2^2)              (Coulomb friction on the total normal force)

The closed form printed in that paper is dimensionally inconsistent and is not used; the
ODE is integrated numerically instead.  After the tip the burden flies without drag in the
inertial frame (a parabola in 3D), or with the rising gas's drag (`model.flight_drag`,
charging/flight_drag.py), and lands where it first meets the burden surface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

from . import flight_drag

_MAX_TIME_ON_CHUTE_S = 100.0  # guard: a real chute is passed in well under 2 s
# The slide's step (classical RK4, fixed): halving it changes the exit speed and time by at
# most 2.3e-12 relative (tilt 5-70 deg, mu 0-0.6, 0-20 rpm; tested to 1e-11), and they agree
# with scipy's DOP853 at rtol 1e-13 to 4e-11 (tested to 1e-10: tests/test_trajectory.py).  A
# fixed step in plain Python floats gives the same bits on every processor.  scipy's solve_ivp, used before, takes its error
# norms and stage sums through BLAS, whose kernels (chosen by processor) changed the exit's
# last bits, and a DEM heap grew them to another draw (docs/dem.md, "Across machines").
_SLIDE_STEP_S = 2e-3
_N_SAMPLES = 257  # time samples between the break-radius crossings (the kinks of the surface)


@dataclass(frozen=True)
class ChuteExit:
    """State of the burden at the chute tip (velocities in the inertial frame, m/s)."""

    speed_m_s: float  # s' at the tip, relative to the chute
    v_radial_m_s: float  # s' sin(a)
    v_tangential_m_s: float  # w L sin(a)
    v_vertical_m_s: float  # -s' cos(a), negative = downward
    tip_r_m: float  # L sin(a)
    tip_z_m: float  # pivot_z - L cos(a)
    time_on_chute_s: float
    tilt_deg: float
    rpm: float


@dataclass(frozen=True)
class Landing:
    """Where a stream line meets the burden surface (or the wall); velocities at impact
    in the local cylindrical frame (r, theta, z) of the landing point."""

    r_m: float
    z_m: float
    time_s: float  # flight time from the chute tip
    speed_m_s: float
    v_r_m_s: float
    v_theta_m_s: float
    v_z_m_s: float
    hit_wall: bool


def _slide(s_start, v_start, s_end, mu, alpha, omega, g) -> tuple[float, float]:
    """Integrate s'' (module docstring) from s_start to s_end with constant mu.

    Returns (s' at s_end, time taken).  Raises ValueError if the burden stops (s' -> 0 with
    a non-positive net acceleration: it sticks, static friction taken equal to kinetic)."""
    sa, ca = math.sin(alpha), math.cos(alpha)

    def accel(s, v):
        n1 = g * sa - omega**2 * s * sa * ca
        n2 = 2.0 * omega * v * sa
        return g * ca + omega**2 * s * sa**2 - mu * math.hypot(n1, n2)

    def stuck(where):
        return ValueError(
            f"burden stops on the chute: tilt={math.degrees(alpha):g} deg, mu={mu:g}, "
            f"omega={omega:g} rad/s, at s={where:.4g} m (exit never reached)")

    if v_start <= 0.0 and accel(s_start, 0.0) <= 0.0:
        raise stuck(s_start)

    t, s, v = 0.0, float(s_start), float(v_start)
    while t < _MAX_TIME_ON_CHUTE_S:
        s_new, v_new = rk4_step(accel, s, v, _SLIDE_STEP_S)
        if s_new >= s_end:           # the exit is inside this step: the step that ends on it
            h = brentq(lambda h: rk4_step(accel, s, v, h)[0] - s_end, 0.0, _SLIDE_STEP_S, xtol=1e-16, rtol=8.9e-16)
            return rk4_step(accel, s, v, h)[1], t + h
        if v_new <= 0.0:             # it stops (static friction taken equal to kinetic)
            raise stuck(s_new)
        t, s, v = t + _SLIDE_STEP_S, s_new, v_new
    raise ValueError(f"chute exit not reached within {_MAX_TIME_ON_CHUTE_S} s "
                     f"(tilt={math.degrees(alpha):g} deg, mu={mu:g})")


def rk4_step(accel, s: float, v: float, h: float) -> tuple[float, float]:
    """(s, s') after one classical Runge–Kutta step of h for s'' = accel(s, s')."""
    k1s, k1v = v, accel(s, v)
    k2s, k2v = v + 0.5 * h * k1v, accel(s + 0.5 * h * k1s, v + 0.5 * h * k1v)
    k3s, k3v = v + 0.5 * h * k2v, accel(s + 0.5 * h * k2s, v + 0.5 * h * k2v)
    k4s, k4v = v + h * k3v, accel(s + h * k3s, v + h * k3v)
    return (s + h / 6.0 * (k1s + 2.0 * k2s + 2.0 * k3s + k4s),
            v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v))


@lru_cache(maxsize=4096)
def _chute_exit_cached(length_m, tilt_deg, rpm, friction, feed_speed_m_s, pivot_z_m,
                       start_m, friction_upper, friction_split_m, g) -> ChuteExit:
    alpha = math.radians(tilt_deg)
    omega = 2.0 * math.pi * rpm / 60.0
    sa, ca = math.sin(alpha), math.cos(alpha)
    # liner zones as (s_from, s_to, mu); a hybrid liner has friction_upper above the split
    if friction_split_m is None or friction_upper is None or friction_split_m <= start_m:
        zones = [(start_m, length_m, friction)]
    elif friction_split_m >= length_m:
        zones = [(start_m, length_m, friction_upper)]
    else:
        zones = [(start_m, friction_split_m, friction_upper),
                 (friction_split_m, length_m, friction)]
    v, t = feed_speed_m_s * ca, 0.0  # the vertical feed keeps only its along-chute part
    for s_from, s_to, mu in zones:
        v, dt = _slide(s_from, v, s_to, mu, alpha, omega, g)
        t += dt
    return ChuteExit(speed_m_s=v, v_radial_m_s=v * sa, v_tangential_m_s=omega * length_m * sa,
                     v_vertical_m_s=-v * ca, tip_r_m=length_m * sa,
                     tip_z_m=pivot_z_m - length_m * ca, time_on_chute_s=t,
                     tilt_deg=tilt_deg, rpm=rpm)


def chute_exit(length_m: float, tilt_deg: float, rpm: float, friction: float,
               feed_speed_m_s: float, pivot_z_m: float, start_m: float = 0.0,
               friction_upper: float | None = None, friction_split_m: float | None = None,
               g: float = 9.81) -> ChuteExit:
    """Burden velocity at the chute tip.

    The burden falls vertically from the feeder at ``feed_speed_m_s`` and hits the chute at
    ``s = start_m``, keeping the along-chute part ``v0 = feed_speed cos(a)``; then
    ``s'' = g cos a + w^2 s sin^2 a - mu sqrt(N1^2 + N2^2)`` (see module docstring) is
    integrated by fixed steps of classical RK4 (``_SLIDE_STEP_S``) to ``s = length_m``.  With
    ``friction_split_m``, ``friction_upper`` applies for s < split and ``friction`` below
    (hybrid liner); each zone is integrated separately so the jump in mu is exact.

    Checks (no friction, rpm 0): ``v^2 = v0^2 + 2 g (L - s0) cos a``; (no friction,
    rotating, Jacobi integral): ``+ w^2 sin^2 a (L^2 - s0^2)``; (constant mu, rpm 0):
    ``v^2 = v0^2 + 2 g (cos a - mu sin a)(L - s0)``.  Results are cached (lru_cache).

    Raises ValueError for tilt outside 0..89 deg, bad lengths/frictions, or when the
    burden stops on the chute.
    """
    args = [float(x) for x in (length_m, tilt_deg, rpm, friction, feed_speed_m_s, pivot_z_m,
                               start_m)]
    fu = None if friction_upper is None else float(friction_upper)
    split = None if friction_split_m is None else float(friction_split_m)
    length, tilt, rpm_, mu, feed, pz, s0 = args
    if not all(math.isfinite(x) for x in args + [fu or 0.0, split or 0.0, float(g)]):
        raise ValueError("chute_exit: all arguments must be finite")
    if not 0.0 <= tilt <= 89.0:
        raise ValueError(f"tilt_deg must be within 0..89 deg, got {tilt}")
    if length <= 0.0 or not 0.0 <= s0 < length:
        raise ValueError(f"need length_m > 0 and 0 <= start_m < length_m, got {length}, {s0}")
    if mu < 0.0 or (fu is not None and fu < 0.0) or feed < 0.0 or g <= 0.0:
        raise ValueError("friction and feed speed must be >= 0 and g > 0")
    return _chute_exit_cached(length, tilt, rpm_, mu, feed, pz, s0, fu, split, float(g))


def _time_at_radius(x0, vr, vt, radius) -> float:
    """Smallest t >= 0 with hypot(x0 + vr t, vt t) = radius (inf if never)."""
    a, b, c = vr * vr + vt * vt, 2.0 * x0 * vr, x0 * x0 - radius * radius
    if a == 0.0:
        return math.inf
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return math.inf
    roots = [t for t in ((-b - math.sqrt(disc)) / (2 * a), (-b + math.sqrt(disc)) / (2 * a))
             if t >= 0.0]
    return min(roots) if roots else math.inf


def _times_at_radii(x0, vr, vt, radii: np.ndarray) -> np.ndarray:
    """Vectorised `_time_at_radius` (inf where the radius is never reached)."""
    a, b = vr * vr + vt * vt, 2.0 * x0 * vr
    if a == 0.0:
        return np.full(radii.shape, math.inf)
    c = x0 * x0 - radii * radii
    disc = b * b - 4.0 * a * c
    sq = np.sqrt(np.maximum(disc, 0.0))
    t1, t2 = (-b - sq) / (2 * a), (-b + sq) / (2 * a)
    t = np.where(t1 >= 0.0, t1, np.where(t2 >= 0.0, t2, math.inf))
    return np.where(disc < 0.0, math.inf, t)


def landing_point(exit: ChuteExit, surface_r_m: np.ndarray, surface_z_m: np.ndarray,
                  wall_radius_m: float, offset_perp_m: float = 0.0,
                  g: float = 9.81, drag: "flight_drag.FlightDrag | None" = None) -> Landing:
    """First meeting of the free-flight parabola with the burden surface ``z_s(r)``.

    Inertial frame, no drag (projectile motion), start perpendicular-offset from the tip::

        x = x0 + vr t,  y = vt t,  z = z0 + vz t - g t^2 / 2,  r = hypot(x, y)
        x0 = tip_r + d cos a,  z0 = tip_z + d sin a    (d = offset_perp_m, up-outward)

    ``z_s`` is piecewise linear through (surface_r_m, surface_z_m).  The first root of
    ``z(t) - z_s(r(t))`` is bracketed on a fine time grid (plus the times the stream
    crosses the surface break radii) and polished with brentq (xtol 1e-12).  If the stream
    reaches ``wall_radius_m`` first, it hits the wall and slides down it: r = wall radius,
    z = z_s(wall), time and velocity of the wall hit, ``hit_wall=True``.  With ``drag`` the
    flight is the gas-drag one of charging/flight_drag.py, its landing found the same way on
    its dense output (`_landing_with_drag`).
    """
    sr = np.asarray(surface_r_m, dtype=float)
    sz = np.asarray(surface_z_m, dtype=float)
    if sr.ndim != 1 or sr.shape != sz.shape or sr.size < 2 or np.any(np.diff(sr) <= 0):
        raise ValueError("surface_r_m/surface_z_m: equal-length 1-D arrays, r increasing")
    if not (np.all(np.isfinite(sr)) and np.all(np.isfinite(sz))):
        raise ValueError("surface arrays must be finite")
    x0, z0, vr, vt, vz = _start(exit, offset_perp_m)
    if not abs(x0) < wall_radius_m:
        raise ValueError(f"stream starts at r={x0:.4g} m, outside the wall {wall_radius_m} m")
    if drag is not None:
        return _landing_with_drag(sr, sz, wall_radius_m, x0, z0, vr, vt, vz, g, drag)

    def gap(t):  # height of the stream above the surface
        r = np.hypot(x0 + vr * t, vt * t)
        return z0 + vz * t - 0.5 * g * t * t - np.interp(r, sr, sz)

    if gap(0.0) < 0.0:
        raise _buried(x0, z0, sr, sz)
    t_wall = _time_at_radius(x0, vr, vt, wall_radius_m)
    drop = z0 - (float(sz.min()) - 1.0)  # 1 m below the lowest surface point: surely landed
    t_low = (vz + math.sqrt(vz * vz + 2.0 * g * drop)) / g
    t_end = min(t_wall, t_low)
    breaks = _times_at_radii(x0, vr, vt, sr)
    ts = np.unique(np.concatenate([np.linspace(0.0, t_end, _N_SAMPLES), breaks[breaks < t_end]]))
    below = np.nonzero(gap(ts) <= 0.0)[0]
    if below.size:
        k = int(below[0])
        t_hit = 0.0 if k == 0 else float(
            ts[k] if gap(ts[k]) == 0.0 else brentq(gap, ts[k - 1], ts[k], xtol=1e-12))
        hit_wall = False
    else:  # reached the wall above the surface
        t_hit, hit_wall = t_wall, True
    x, y = x0 + vr * t_hit, vt * t_hit
    vzt = vz - g * t_hit
    phi = math.atan2(y, x)  # local cylindrical frame at the landing point
    if hit_wall:
        r, z = float(wall_radius_m), float(np.interp(wall_radius_m, sr, sz))
    else:
        r, z = math.hypot(x, y), z0 + vz * t_hit - 0.5 * g * t_hit**2
    return Landing(r_m=r, z_m=z, time_s=t_hit, speed_m_s=math.sqrt(vr**2 + vt**2 + vzt**2),
                   v_r_m_s=vr * math.cos(phi) + vt * math.sin(phi),
                   v_theta_m_s=-vr * math.sin(phi) + vt * math.cos(phi), v_z_m_s=vzt,
                   hit_wall=hit_wall)


def _start(exit: ChuteExit, offset_perp_m: float) -> tuple[float, float, float, float, float]:
    """(x0, z0, v_r, v_t, v_z): a stream line's start, offset perpendicular to the chute from its tip."""
    alpha = math.radians(exit.tilt_deg)
    return (exit.tip_r_m + offset_perp_m * math.cos(alpha), exit.tip_z_m + offset_perp_m * math.sin(alpha),
            exit.v_radial_m_s, exit.v_tangential_m_s, exit.v_vertical_m_s)


def _buried(x0: float, z0: float, sr: np.ndarray, sz: np.ndarray) -> ValueError:
    return ValueError(f"chute tip is buried in the burden (stream start z={z0:.4g} m "
                      f"below surface z={float(np.interp(x0, sr, sz)):.4g} m)")


def _drag_flight(x0, z0, vr, vt, vz, sz, wall_radius_m, g, drag) -> "flight_drag.DragFlight":
    """The cached drag flight, to at least 1 m below the lowest surface point, on a 10 m grid so
    that it serves every later surface of the run (its key must not change with the surface)."""
    floor = 10.0 * math.floor((float(sz.min()) - 1.0) / 10.0)
    return flight_drag.flight(x0, z0, vr, vt, vz, drag, floor, float(wall_radius_m), g)


def flight_path(exit: ChuteExit, surface_r_m, surface_z_m, wall_radius_m: float, offset_perp_m: float = 0.0,
                g: float = 9.81, drag=None, n: int = 81) -> tuple[np.ndarray, np.ndarray, Landing]:
    """(r, z, landing): the stream line's path from the chute tip to its landing (`landing_point`)
    at ``n`` times, in the (r, z) plane: the parabola, or the drag flight's dense output; a stream
    that hits the wall ends with its slide down the wall to the surface."""
    land = landing_point(exit, surface_r_m, surface_z_m, wall_radius_m, offset_perp_m, g, drag)
    x0, z0, vr, vt, vz = _start(exit, offset_perp_m)
    t = np.linspace(0.0, land.time_s, n)
    if drag is None:
        r, z = np.hypot(x0 + vr * t, vt * t), z0 + vz * t - 0.5 * g * t * t
    else:
        s = _drag_flight(x0, z0, vr, vt, vz, np.asarray(surface_z_m, float), wall_radius_m, g, drag).state(t)
        r, z = np.hypot(s[0], s[1]), s[2]
    if land.hit_wall:
        r, z = np.append(r, land.r_m), np.append(z, land.z_m)
    return r, z, land


def _landing_with_drag(sr, sz, wall_radius_m, x0, z0, vr, vt, vz, g, drag) -> Landing:
    """`landing_point` on the gas-drag flight (charging/flight_drag.py): integrated once to 1 m
    or more below the lowest surface point or to the wall, and cached; the first root of the stream's
    height above the surface bracketed on the flight's samples (flight_drag.SAMPLES) plus the times it
    passes the surface's break radii (its horizontal path is a straight line travelled
    outward, so r(t) increases and those times are interpolated), polished with brentq."""
    fl = _drag_flight(x0, z0, vr, vt, vz, sz, wall_radius_m, g, drag)

    def gap(t):
        s = fl.state(t)
        return s[2] - np.interp(np.hypot(s[0], s[1]), sr, sz)

    if gap(0.0) < 0.0:
        raise _buried(x0, z0, sr, sz)
    r, ts = fl.r_m, fl.times_s
    inside = sr[(sr > r[0]) & (sr < r[-1])]
    t_breaks = np.interp(inside, r, ts)
    heights = np.concatenate([fl.z_m - np.interp(r, sr, sz), gap(t_breaks)])
    order = np.argsort(np.concatenate([ts, t_breaks]), kind="stable")
    ts, heights = np.concatenate([ts, t_breaks])[order], heights[order]
    below = np.nonzero(heights <= 0.0)[0]
    hit_wall = not below.size        # the flight ends at the wall or below the surface
    if hit_wall:
        t_hit = fl.t_end
    else:
        k = int(below[0])
        t_hit = 0.0
        if k > 0:      # the samples' heights and gap() agree to round-off: bracket on gap() itself
            a, b = float(ts[k - 1]), float(ts[k])
            ga, gb = gap(a), gap(b)
            t_hit = brentq(gap, a, b, xtol=1e-12) if ga > 0.0 >= gb else (a if ga <= 0.0 else b)
    x, y, z, vx, vy, vzt = (float(c) for c in fl.state(t_hit))
    phi = math.atan2(y, x)
    if hit_wall:
        r_hit, z = float(wall_radius_m), float(np.interp(wall_radius_m, sr, sz))
    else:
        r_hit = math.hypot(x, y)
    return Landing(r_m=r_hit, z_m=z, time_s=t_hit, speed_m_s=math.sqrt(vx**2 + vy**2 + vzt**2),
                   v_r_m_s=vx * math.cos(phi) + vy * math.sin(phi),
                   v_theta_m_s=-vx * math.sin(phi) + vy * math.cos(phi), v_z_m_s=vzt, hit_wall=hit_wall)


def stream_lines(length_m, tilt_deg, rpm, friction_liner, friction_burden, feed_speed_m_s,
                 pivot_z_m, stream_thickness_m, surface_r_m, surface_z_m, wall_radius_m,
                 start_m=0.0, friction_split_m=None,
                 which=("lower", "centre", "upper"), drag=None, paths: bool = False) -> dict:
    """Landings of the lower, centre and upper stream lines (Park et al.).

    lower: slides on the liner (``friction_liner``; with a hybrid liner, ``friction_burden``
    above ``friction_split_m``), no offset.  upper: slides on burden (``friction_burden``
    everywhere), starts ``stream_thickness_m`` above the lower line.  centre: the mean of
    the lower and upper coefficients in each zone, offset by half the thickness.
    ``which`` picks the lines to compute (the profile model needs only the centre); ``drag``
    (charging/flight_drag.FlightDrag) adds the rising gas's drag to the flight.  Each value is
    the line's Landing, or with ``paths`` its (r, z, Landing) from `flight_path`.
    """
    if stream_thickness_m < 0.0:
        raise ValueError("stream_thickness_m must be >= 0")
    hybrid = friction_split_m is not None
    mu_mid = 0.5 * (friction_liner + friction_burden)
    lines = {"lower": (friction_liner, friction_burden if hybrid else None, 0.0),
             "centre": (mu_mid, friction_burden if hybrid else None, 0.5),
             "upper": (friction_burden, None, 1.0)}
    out = {}
    for name in which:
        mu, mu_upper, frac = lines[name]
        ex = chute_exit(length_m, tilt_deg, rpm, mu, feed_speed_m_s, pivot_z_m, start_m,
                        friction_upper=mu_upper,
                        friction_split_m=friction_split_m if mu_upper is not None else None)
        land = flight_path if paths else landing_point
        out[name] = land(ex, surface_r_m, surface_z_m, wall_radius_m, offset_perp_m=frac * stream_thickness_m,
                         drag=drag)
    return out
