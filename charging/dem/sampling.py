"""A horizontal sampling plane that records and removes particles (seed 003's delivery maps).

Seed 003 (§ "method", Fig. 8) measures the symmetry of charging by the mass of burden
passing through a horizontal plane just above the burden surface; particles are removed
once they have crossed it, which keeps the cost of the DEM to the stream and the chute.

``SamplingPlane(z_m)``: at each ``check`` (between calls of ``Engine.run``), a particle that
was seen at or above the plane at an earlier check (it is *armed*) and whose centre is now
below it is recorded and removed with ``Engine.remove``.  The crossing is placed by
extrapolating back along the particle's velocity at the check,

    t_c = t − (z_s − z)/|v_z|,   (x_c, y_c) = (x, y) − (v_x, v_y)·(t − t_c),

(clipped to the previous check; exact for a particle in free flight up to g·(t − t_c)²/2,
which for a check every 100 steps of 4e-5 s is below 0.1 mm).  Recorded per particle:
time, x, y, velocity (3), mass, material, dump id, pid.  Particles that are below the
plane when first seen are never recorded (insert above the plane).

Delivery map and symmetry figures (seed 003 compares chutes by them):

    M[k, s]     mass delivered into ring k (r_edges[k] ≤ r < r_edges[k+1]) and sector s
                (2π·s/S ≤ θ < 2π·(s+1)/S), θ = atan2(y, x) from the furnace axis
    CoV_k     = std_s(M[k, :]) / mean_s(M[k, :])       (population std, rings with mass)
    CoV_mean  = mean over the rings with mass of CoV_k  (also mass-weighted by ring)
    offset    = |Σ m_i·(x_i, y_i)| / Σ m_i              (mass centroid from the axis [m])

A uniform ring gives CoV 0 and offset 0; all the mass of a ring in one of S sectors gives
CoV_k = sqrt(S − 1).

Evenness over the plane (seed 003 judges "the most even distribution" as well as symmetry):
the area-weighted CoV of mass per unit area over the ring × sector cells of the whole disc
(out to the last ring edge), and its two exact parts,

    ρ_k = M_k / A_k,  ρ̄ = M / A,  A_k = π(r_{k+1}² − r_k²)
    CoV_area²  = Σ_k Σ_s (A_k/(S·A))·(ρ_ks/ρ̄ − 1)²  =  CoV_radial² + CoV_circ²
    CoV_radial² = Σ_k (A_k/A)·(ρ_k/ρ̄ − 1)²             (ring means against the disc's)
    CoV_circ²   = Σ_k (A_k/A)·(ρ_k/ρ̄)²·CoV_k²          (the symmetry figure, area-weighted)

All the mass in rings covering a share f of the disc's area, evenly, gives CoV_radial² =
(1 − f)/f.  Between chutes charged with one program, CoV_radial is set by where each chute
lands the program's angles as much as by how widely it spreads them (docs/cases.md, "Even over
the plane, or symmetric around it?"); CoV_circ is the symmetry figure weighted by ring
density² × area instead of ring mass.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

RECORD = ("time_s", "x_m", "y_m", "velocity_m_s", "mass_kg", "material", "dump_id", "pid")


@dataclass
class SamplingPlane:
    z_m: float
    axis_xy_m: tuple[float, float] = (0.0, 0.0)
    _armed: np.ndarray = field(default_factory=lambda: np.zeros(0, bool), repr=False)
    _chunks: list = field(default_factory=list, repr=False)
    _t_prev: float | None = field(default=None, repr=False)

    def check(self, eng) -> int:
        """Record and remove the particles that crossed the plane downward; returns how many."""
        if len(self._armed) < eng.next_pid:
            self._armed = np.concatenate([self._armed, np.zeros(eng.next_pid - len(self._armed), bool)])
        p = eng.particles
        t = eng.time_s
        z = p.position_m[:, 2]
        below = z < self.z_m
        cross = below & self._armed[p.pid]
        self._armed[p.pid[~below]] = True
        n = int(cross.sum())
        if n:
            gone = eng.remove(cross)
            v = gone.velocity_m_s
            vz = np.minimum(v[:, 2], -1e-300)
            back = (self.z_m - gone.position_m[:, 2]) / -vz       # ≥ 0: time since the crossing
            if self._t_prev is not None:
                back = np.minimum(back, t - self._t_prev)
            self._chunks.append(dict(
                time_s=t - back,
                x_m=gone.position_m[:, 0] - v[:, 0] * back - self.axis_xy_m[0],
                y_m=gone.position_m[:, 1] - v[:, 1] * back - self.axis_xy_m[1],
                velocity_m_s=v.copy(), mass_kg=gone.mass_kg.copy(), material=gone.material.copy(),
                dump_id=gone.dump_id.copy(), pid=gone.pid.copy()))
            self._armed[gone.pid] = False
        self._t_prev = t
        return n

    def run(self, eng, steps: int, check_every: int = 100) -> None:
        """Advance ``steps`` steps, checking every ``check_every`` steps (and once before)."""
        self.check(eng)
        left = int(steps)
        while left > 0:
            k = min(check_every, left)
            eng.run(k)
            left -= k
            self.check(eng)

    def records(self) -> dict[str, np.ndarray]:
        """Everything recorded so far, one array per field of RECORD (in crossing order of checks).
        x_m, y_m are relative to the furnace axis."""
        if not self._chunks:
            return dict(time_s=np.zeros(0), x_m=np.zeros(0), y_m=np.zeros(0), velocity_m_s=np.zeros((0, 3)),
                        mass_kg=np.zeros(0), material=np.zeros(0, np.int32), dump_id=np.zeros(0, np.int32),
                        pid=np.zeros(0, np.int64))
        return {k: np.concatenate([c[k] for c in self._chunks]) for k in RECORD}

    def delivered_mass_kg(self) -> float:
        return float(sum(c["mass_kg"].sum() for c in self._chunks))


def delivery_map(x_m, y_m, mass_kg, r_edges_m, n_sectors: int) -> np.ndarray:
    """M[k, s]: mass per ring k and sector s (module docstring); mass outside the rings is left out."""
    x = np.asarray(x_m, float)
    y = np.asarray(y_m, float)
    m = np.asarray(mass_kg, float)
    edges = np.asarray(r_edges_m, float)
    if edges.ndim != 1 or len(edges) < 2 or np.any(np.diff(edges) <= 0.0) or edges[0] < 0.0:
        raise ValueError("r_edges_m must be increasing, >= 0, with at least two edges")
    if int(n_sectors) < 1:
        raise ValueError("n_sectors must be >= 1")
    s_n = int(n_sectors)
    r = np.hypot(x, y)
    k = np.searchsorted(edges, r, side="right") - 1
    theta = np.mod(np.arctan2(y, x), 2.0 * np.pi)
    s = np.minimum((theta * (s_n / (2.0 * np.pi))).astype(np.int64), s_n - 1)
    ok = (k >= 0) & (k < len(edges) - 1)
    out = np.zeros((len(edges) - 1, s_n))
    np.add.at(out, (k[ok], s[ok]), m[ok])
    return out


def ring_cov(delivery: np.ndarray) -> np.ndarray:
    """Circumferential coefficient of variation per ring (nan for a ring without mass)."""
    d = np.asarray(delivery, float)
    mean = d.mean(axis=1)
    std = d.std(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(mean > 0.0, std / np.where(mean > 0.0, mean, 1.0), np.nan)


def centroid_offset_m(x_m, y_m, mass_kg) -> float:
    """Distance of the mass centroid from the axis, |Σ m·(x, y)| / Σ m (0 for no mass)."""
    m = np.asarray(mass_kg, float)
    tot = float(m.sum())
    if tot <= 0.0:
        return 0.0
    return float(np.hypot(np.dot(m, x_m), np.dot(m, y_m)) / tot)


def area_evenness(delivery: np.ndarray, r_edges_m, ring_cov_k=None) -> dict:
    """CoV_area, CoV_radial, CoV_circ of a ring × sector map (module docstring); nan without mass.

    ``ring_cov_k`` replaces the map's own ring CoVs in CoV_circ (e.g. with the counting noise
    taken out); empty rings count 0."""
    d = np.asarray(delivery, float)
    edges = np.asarray(r_edges_m, float)
    area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    mass = d.sum(axis=1)
    total = float(mass.sum())
    if total <= 0.0:
        return dict(area_cov=float("nan"), radial=float("nan"), circumferential=float("nan"))
    w = area / area.sum()
    rel = (mass / area) / (total / area.sum())
    cov = ring_cov(d) if ring_cov_k is None else np.asarray(ring_cov_k, float)
    cov = np.where(np.isfinite(cov), cov, 0.0)
    radial2 = float(np.sum(w * (rel - 1.0) ** 2))
    circ2 = float(np.sum(w * rel**2 * cov**2))
    return dict(area_cov=float(np.sqrt(radial2 + circ2)), radial=float(np.sqrt(radial2)),
                circumferential=float(np.sqrt(circ2)))


def symmetry_figures(x_m, y_m, mass_kg, r_edges_m, n_sectors: int) -> dict:
    """The delivery map and seed 003's symmetry figures of one dump (module docstring)."""
    dmap = delivery_map(x_m, y_m, mass_kg, r_edges_m, n_sectors)
    cov = ring_cov(dmap)
    has = np.isfinite(cov)
    even = area_evenness(dmap, r_edges_m)
    return dict(map_kg=dmap, area_cov=even["area_cov"], area_cov_radial=even["radial"],
                area_cov_circumferential=even["circumferential"], ring_mass_kg=dmap.sum(axis=1), ring_cov=cov,
                mean_cov=float(cov[has].mean()) if has.any() else float("nan"),
                mass_weighted_cov=(float(np.sum(cov[has] * dmap.sum(axis=1)[has]) / dmap[has].sum())
                                   if has.any() else float("nan")),
                centroid_offset_m=centroid_offset_m(x_m, y_m, mass_kg),
                mass_kg=float(np.sum(mass_kg)))
