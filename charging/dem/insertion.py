"""A burden stream inserted at the feeder-spout exit: mass rate, velocity, drifting sizes.

Velocity at the spout exit, seed 000 Eq. 1 (an ideal free fall through the spout of
height H_d, reduced by a collision factor K_f):

    V_2v = sqrt(V_1v² + 2·g·H_d)·K_f          (downwards)

``spout_exit_speed_m_s`` gives it from the case keys (cases/schema.py ``Chute``:
hopper_exit_speed_m_s, spout_height_m, spout_correction), as charging/profile.py does; a
velocity may also be given directly (seed 002 feeds at 5.5 m/s downwards).

Mass: the stream is due ṁ·(t − t0) at time t.  Particles are drawn one at a time while
drawn + m_next ≤ due, so 0 ≤ due − drawn < the largest particle mass.  A drawn particle
that finds no free place in the insertion volume (``max_tries`` random positions) stays in
a backlog, is tried first at the next call, and is reported; once placed, the inserted
mass equals the due mass to within one particle mass.

Sizes: classes of diameter d_k with mass fractions f_k(M) that drift linearly with the
discharged mass M from ``fractions_start`` to ``fractions_end`` over ``drift_mass_kg``
(fines first, coarse last: hopper segregation, seed 002).  A particle's class is drawn with
the number probabilities p_k ∝ f_k(M)/m_k, so that the expected mass shares are f_k(M).

Placement without overlaps, in O(inserted) work: the insertion volume is a vertical
cylinder (centre of its top face, radius, height) at the spout exit.  The engine's
particles that can touch it are gathered with one vectorised bounding-box test (a single
pass over the position array at memory speed, no Python loop and no pair test; see
docs/dem-chute.md), then a local cell hash of the insertion volume (cell = the largest
diameter) holds them and every newly placed particle; a candidate (centre uniform in the
cylinder shrunk by its radius) is accepted when no particle of the 27 neighbouring cells
overlaps it (|x − x_j| ≥ R + R_j) and it touches none of the engine's walls (the wall
distance kernel: a spout volume that cuts a chute rib only loses that part of its space).
``place_kernel`` (numba) and ``place_ref`` (numpy, all
pairs) take the same pre-drawn uniforms and must agree exactly.  Everything random comes
from one numpy Generator: the stream is reproducible from its seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._jit import jit
from .particles import Particles
from .walls import wall_geometry

G = 9.81


def spout_exit_speed_m_s(hopper_exit_speed_m_s: float, spout_height_m: float, spout_correction: float,
                         g: float = G) -> float:
    """Seed 000 Eq. 1: V_2v = sqrt(V_1v² + 2·g·H_d)·K_f."""
    if hopper_exit_speed_m_s < 0.0 or spout_height_m < 0.0 or not 0.0 < spout_correction <= 1.0:
        raise ValueError("need V_1v >= 0, H_d >= 0 and 0 < K_f <= 1")
    return math.sqrt(hopper_exit_speed_m_s**2 + 2.0 * g * spout_height_m) * spout_correction


@dataclass(frozen=True)
class SizeClasses:
    """Diameters and mass fractions, drifting linearly with the discharged mass."""

    diameters_m: tuple
    fractions_start: tuple
    fractions_end: tuple | None = None
    drift_mass_kg: float = math.inf

    def __post_init__(self):
        d = np.asarray(self.diameters_m, float)
        if d.ndim != 1 or len(d) == 0 or np.any(~(d > 0.0)):
            raise ValueError("diameters_m: one or more diameters > 0")
        for f in (self.fractions_start, self.fractions_end):
            if f is None:
                continue
            f = np.asarray(f, float)
            if f.shape != d.shape or np.any(f < 0.0) or not abs(f.sum() - 1.0) < 1e-6:
                raise ValueError("mass fractions: one per class, >= 0, summing to 1")
        if not self.drift_mass_kg > 0.0:
            raise ValueError("drift_mass_kg must be > 0")

    def fractions_at(self, mass_kg: float) -> np.ndarray:
        """f(M) = f_start + (f_end − f_start)·min(M / M_drift, 1)."""
        f0 = np.asarray(self.fractions_start, float)
        if self.fractions_end is None:
            return f0
        x = min(max(mass_kg / self.drift_mass_kg, 0.0), 1.0)
        return f0 + (np.asarray(self.fractions_end, float) - f0) * x


@dataclass(frozen=True)
class InsertionReport:
    placed: int                 # particles placed by this call
    pids: np.ndarray            # their pids
    mass_placed_kg: float       # by this call
    mass_inserted_kg: float     # all calls
    mass_due_kg: float          # ṁ·(t − t0)
    backlog: int                # drawn particles still waiting for a place
    backlog_mass_kg: float


class StreamInsertion:
    """Inserts a stream into an engine; call ``insert()`` between run chunks.

    centre_m: centre of the *bottom* face of the insertion cylinder (the spout exit);
    the cylinder spans [z_c, z_c + height_m].  velocity_m_s: a 3-vector, or a number (that
    speed downwards, e.g. ``spout_exit_speed_m_s(...)``).  lock_rotation: inserted spheres
    get I = inf (sliding blocks; used by the chute-exit verification).
    """

    def __init__(self, engine, centre_m, radius_m: float, height_m: float, mass_rate_t_s: float,
                 sizes: SizeClasses, density_kg_m3: float, velocity_m_s, material: int = 0, seed=0,
                 max_tries: int = 30, dump_id: int = 0, rolling_coef: float = 0.0, lock_rotation: bool = False,
                 start_time_s: float | None = None):
        self.engine = engine
        self.centre_m = np.asarray(centre_m, float).reshape(3)
        self.radius_m, self.height_m = float(radius_m), float(height_m)
        self.sizes = sizes
        self.rad_k = 0.5 * np.asarray(sizes.diameters_m, float)
        self.mass_k = density_kg_m3 * 4.0 / 3.0 * math.pi * self.rad_k**3
        rmax = float(self.rad_k.max())
        if not (self.radius_m > rmax and self.height_m >= 2.0 * rmax):
            raise ValueError(f"insertion cylinder (radius {radius_m} m, height {height_m} m) cannot hold the "
                             f"largest particle (radius {rmax} m)")
        if not mass_rate_t_s >= 0.0:
            raise ValueError("mass_rate_t_s must be >= 0")
        self.mass_rate_kg_s = 1000.0 * float(mass_rate_t_s)
        v = np.asarray(velocity_m_s, float)
        self.velocity_m_s = np.array([0.0, 0.0, -float(v)]) if v.ndim == 0 else v.reshape(3).copy()
        self.density, self.material, self.dump_id = float(density_kg_m3), int(material), int(dump_id)
        self.rolling_coef, self.lock_rotation = float(rolling_coef), bool(lock_rotation)
        self.max_tries = int(max_tries)
        self.rng = np.random.default_rng(seed)
        self.t0_s = engine.time_s if start_time_s is None else float(start_time_s)
        self.drawn_kg = 0.0        # mass drawn (placed + backlog): the discharged mass M
        self.inserted_kg = 0.0
        self.backlog_k: list[int] = []
        self._next_k: int | None = None

    @staticmethod
    def template(sizes: SizeClasses, density_kg_m3: float, material: int = 0) -> Particles:
        """One particle per class, for ``Engine(template=...)`` (the Δt of the stream to come)."""
        r = 0.5 * np.asarray(sizes.diameters_m, float)
        return Particles.create(np.zeros((len(r), 3)), r, density_kg_m3, material=material)

    # ---- drawing ------------------------------------------------------------------------
    def _draw_class(self) -> int:
        f = self.sizes.fractions_at(self.drawn_kg)   # M = the mass discharged so far
        p = f / self.mass_k
        p = p / p.sum()
        return int(self.rng.choice(len(p), p=p))

    def draw(self, mass_due_kg: float) -> list[int]:
        """Classes of the particles due: draw while drawn + m_next ≤ due."""
        out = []
        while True:
            if self._next_k is None:
                self._next_k = self._draw_class()
            m = self.mass_k[self._next_k]
            if self.drawn_kg + m > mass_due_kg:
                return out
            out.append(self._next_k)
            self.drawn_kg += m
            self._next_k = None

    # ---- insertion -----------------------------------------------------------------------
    def insert(self, time_s: float | None = None) -> InsertionReport:
        eng = self.engine
        t = eng.time_s if time_s is None else float(time_s)
        due = self.mass_rate_kg_s * max(0.0, t - self.t0_s)
        pending = self.backlog_k + self.draw(due)
        if not pending:
            return self._report(np.zeros(0, np.int64), 0.0, due)
        cls = np.asarray(pending, np.int64)
        rad = self.rad_k[cls]
        u = self.rng.random((len(cls), self.max_tries, 3))
        ex_pos, ex_rad = self._nearby()
        pos, ok = place_kernel(ex_pos, ex_rad, rad, u, self.centre_m, self.radius_m, self.height_m,
                               2.0 * max(float(self.rad_k.max()), float(ex_rad.max()) if len(ex_rad) else 0.0),
                               eng.wall_kind, eng.wall_geom)
        ok = ok.astype(bool)
        self.backlog_k = [int(k) for k in cls[~ok]]
        if not ok.any():
            return self._report(np.zeros(0, np.int64), 0.0, due)
        new = Particles.create(pos[ok], rad[ok], self.density, material=self.material,
                               velocity_m_s=self.velocity_m_s, dump_id=self.dump_id, rolling_coef=self.rolling_coef)
        if self.lock_rotation:
            new.inertia_kg_m2[:] = np.inf
        pids = eng.add_particles(new)
        m = float(new.mass_kg.sum())
        self.inserted_kg += m
        return self._report(pids, m, due)

    def _report(self, pids, m, due) -> InsertionReport:
        bl = np.asarray(self.backlog_k, np.int64)
        return InsertionReport(len(pids), pids, m, self.inserted_kg, due, len(bl),
                               float(self.mass_k[bl].sum()) if len(bl) else 0.0)

    def _nearby(self) -> tuple[np.ndarray, np.ndarray]:
        """Engine particles that may touch the insertion cylinder (one vectorised box test)."""
        p = self.engine.particles
        if len(p) == 0:
            return np.zeros((0, 3)), np.zeros(0)
        reach = self.radius_m + float(self.rad_k.max()) + float(p.radius_m.max())
        lo = self.centre_m - [reach, reach, reach - self.radius_m]
        hi = self.centre_m + [reach, reach, self.height_m + reach - self.radius_m]
        x = p.position_m
        m = np.all((x >= lo) & (x <= hi), axis=1)
        return np.ascontiguousarray(x[m]), np.ascontiguousarray(p.radius_m[m])


def _candidate(u, centre, radius_m, height_m, r):
    """Centre uniform in the cylinder shrunk by r: ρ = (R_c − r)·sqrt(u0), θ = 2π·u1."""
    rho = (radius_m - r) * math.sqrt(u[0])
    th = 2.0 * math.pi * u[1]
    return (centre[0] + rho * math.cos(th), centre[1] + rho * math.sin(th),
            centre[2] + r + (height_m - 2.0 * r) * u[2])


@jit
def place_kernel(ex_pos, ex_rad, rad, u, centre, radius_m, height_m, cell_m, wkind, wgeom):
    """Random sequential placement in a cylinder with a local cell hash.

    ex_pos, ex_rad: particles already there (may lie partly outside); rad (n,): the new
    radii in order; u (n, tries, 3): uniforms for the candidates; wkind, wgeom: the walls
    (as the engine packs them) a candidate must not touch; returns the positions (n, 3)
    and ok (n,) uint8 (0: no free place found in ``tries`` candidates).
    """
    nw = wkind.shape[0]
    n, tries = u.shape[0], u.shape[1]
    ne = ex_pos.shape[0]
    lo0 = centre[0] - radius_m - cell_m
    lo1 = centre[1] - radius_m - cell_m
    lo2 = centre[2] - cell_m
    nc0 = int((2.0 * (radius_m + cell_m)) / cell_m) + 1
    nc1 = nc0
    nc2 = int((height_m + 2.0 * cell_m) / cell_m) + 1
    head = np.full(nc0 * nc1 * nc2, -1, np.int64)
    nxt = np.full(ne + n, -1, np.int64)
    px = np.empty(ne + n)
    py = np.empty(ne + n)
    pz = np.empty(ne + n)
    pr = np.empty(ne + n)
    pos = np.zeros((n, 3))
    ok = np.zeros(n, np.uint8)
    m = 0
    for j in range(ne + n):
        if j < ne:
            x, y, z, r = ex_pos[j, 0], ex_pos[j, 1], ex_pos[j, 2], ex_rad[j]
        else:
            i = j - ne
            r = rad[i]
            found = False
            for k in range(tries):
                rho = (radius_m - r) * math.sqrt(u[i, k, 0])
                th = 2.0 * math.pi * u[i, k, 1]
                x = centre[0] + rho * math.cos(th)
                y = centre[1] + rho * math.sin(th)
                z = centre[2] + r + (height_m - 2.0 * r) * u[i, k, 2]
                c0 = min(max(int((x - lo0) / cell_m), 0), nc0 - 1)
                c1 = min(max(int((y - lo1) / cell_m), 0), nc1 - 1)
                c2 = min(max(int((z - lo2) / cell_m), 0), nc2 - 1)
                free = True
                for a in range(max(c0 - 1, 0), min(c0 + 2, nc0)):
                    for b in range(max(c1 - 1, 0), min(c1 + 2, nc1)):
                        for c in range(max(c2 - 1, 0), min(c2 + 2, nc2)):
                            q = head[(a * nc1 + b) * nc2 + c]
                            while q >= 0:
                                dx, dy, dz = x - px[q], y - py[q], z - pz[q]
                                s = r + pr[q]
                                if dx * dx + dy * dy + dz * dz < s * s:
                                    free = False
                                    break
                                q = nxt[q]
                            if not free:
                                break
                        if not free:
                            break
                    if not free:
                        break
                if free:
                    for w in range(nw):
                        delta = wall_geometry(
                            wkind[w], (wgeom[w, 0], wgeom[w, 1], wgeom[w, 2], wgeom[w, 3], wgeom[w, 4],
                                       wgeom[w, 5], wgeom[w, 6], wgeom[w, 7], wgeom[w, 8], wgeom[w, 9],
                                       wgeom[w, 10], wgeom[w, 11], wgeom[w, 12], wgeom[w, 13], wgeom[w, 14],
                                       wgeom[w, 15], wgeom[w, 16], wgeom[w, 17], wgeom[w, 18], wgeom[w, 19],
                                       wgeom[w, 20], wgeom[w, 21], wgeom[w, 22], wgeom[w, 23]),
                            x, y, z, r)[0]
                        if delta > 0.0:
                            free = False
                            break
                if free:
                    found = True
                    break
            if not found:
                continue
            pos[i, 0], pos[i, 1], pos[i, 2] = x, y, z
            ok[i] = 1
        c0 = min(max(int((x - lo0) / cell_m), 0), nc0 - 1)
        c1 = min(max(int((y - lo1) / cell_m), 0), nc1 - 1)
        c2 = min(max(int((z - lo2) / cell_m), 0), nc2 - 1)
        cid = (c0 * nc1 + c1) * nc2 + c2
        px[m], py[m], pz[m], pr[m] = x, y, z, r
        nxt[m] = head[cid]
        head[cid] = m
        m += 1
    return pos, ok


def place_ref(ex_pos, ex_rad, rad, u, centre, radius_m, height_m, wkind=(), wgeom=()):
    """numpy twin of place_kernel: the same candidates, tested against all particles and
    the walls (reference.wall_ref)."""
    from .reference import wall_ref

    pts = [np.asarray(p, float) for p in ex_pos]
    rs = list(np.asarray(ex_rad, float))
    pos = np.zeros((len(rad), 3))
    ok = np.zeros(len(rad), np.uint8)
    for i, r in enumerate(rad):
        for k in range(u.shape[1]):
            x = np.array(_candidate(u[i, k], centre, radius_m, height_m, r))
            if any(wall_ref(k, g, x[None], np.array([r]))[0][0] > 0.0 for k, g in zip(wkind, wgeom)):
                continue
            if not pts or np.all(np.linalg.norm(np.array(pts) - x, axis=1) >= r + np.array(rs)):
                pos[i], ok[i] = x, 1
                pts.append(x)
                rs.append(r)
                break
    return pos, ok
