"""Spheres as a structure of arrays, kept sorted by neighbour-search cell.

Every per-particle quantity is one contiguous numpy array indexed by the particle's
*slot*; slots are permuted at each neighbour-list rebuild so that particles of one cell
are adjacent in memory (locality for the contact loop).  ``pid`` is the particle's
permanent identity: it survives the permutations, and contact history is carried by it.

Mass and moment of inertia of a solid sphere: m = ρ·(4/3)·π·R³, I = (2/5)·m·R².
A particle with ``inertia_kg_m2 = inf`` does not rotate (used for sliding-block tests).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

#: per-particle arrays, in the order the kernels receive them (see Particles.kernel_args)
ARRAYS = ("position_m", "velocity_m_s", "omega_rad_s", "force_n", "torque_n_m", "radius_m",
          "mass_kg", "inertia_kg_m2", "material", "rolling_coef", "frozen", "position_at_build_m",
          "velocity_pred_m_s", "omega_pred_rad_s", "dump_id", "pid")


@dataclass
class Particles:
    position_m: np.ndarray        # (N, 3) float64
    velocity_m_s: np.ndarray      # (N, 3) float64
    omega_rad_s: np.ndarray       # (N, 3) float64
    force_n: np.ndarray           # (N, 3) float64, total contact force of the last evaluation
    torque_n_m: np.ndarray        # (N, 3) float64
    radius_m: np.ndarray          # (N,)   float64
    mass_kg: np.ndarray           # (N,)   float64
    inertia_kg_m2: np.ndarray     # (N,)   float64
    material: np.ndarray          # (N,)   int32, index into ContactRegistry.materials
    rolling_coef: np.ndarray      # (N,)   float64, α_i of the area_torque model (seed 002)
    frozen: np.ndarray            # (N,)   uint8, 1 = not integrated (frozen–frozen pairs skipped)
    position_at_build_m: np.ndarray  # (N, 3) positions at the last neighbour-list build
    velocity_pred_m_s: np.ndarray    # (N, 3) v predicted at the force evaluation (integrate.py)
    omega_pred_rad_s: np.ndarray     # (N, 3) ω predicted at the force evaluation
    dump_id: np.ndarray           # (N,)   int32
    pid: np.ndarray               # (N,)   int64, permanent id

    @classmethod
    def create(cls, position_m, radius_m, density_kg_m3, material=0, velocity_m_s=None,
               omega_rad_s=None, dump_id=0, rolling_coef=0.0, frozen=False, pid=None) -> "Particles":
        """Spheres from positions and radii; scalars broadcast to all particles."""
        pos = np.array(position_m, dtype=np.float64, order="C").reshape(-1, 3)
        n = len(pos)
        rad = np.broadcast_to(np.asarray(radius_m, np.float64), (n,)).copy()
        rho = np.broadcast_to(np.asarray(density_kg_m3, np.float64), (n,))
        _require(pos, np.all(np.isfinite(pos), axis=1), "position_m", "finite")
        _require(rad, np.isfinite(rad) & (rad > 0.0), "radius_m", "finite and > 0, i.e. in (0, inf) m")
        _require(rho, np.isfinite(rho) & (rho > 0.0), "density_kg_m3", "finite and > 0, i.e. in (0, inf) kg/m³")
        mass = rho * (4.0 / 3.0) * np.pi * rad**3
        vel = np.zeros((n, 3)) if velocity_m_s is None else np.array(np.broadcast_to(velocity_m_s, (n, 3)), np.float64)
        omg = np.zeros((n, 3)) if omega_rad_s is None else np.array(np.broadcast_to(omega_rad_s, (n, 3)), np.float64)
        _require(vel, np.all(np.isfinite(vel), axis=1), "velocity_m_s", "finite")
        _require(omg, np.all(np.isfinite(omg), axis=1), "omega_rad_s", "finite")
        return cls(position_m=pos, velocity_m_s=vel, omega_rad_s=omg, force_n=np.zeros((n, 3)),
                   torque_n_m=np.zeros((n, 3)), radius_m=rad, mass_kg=mass,
                   inertia_kg_m2=0.4 * mass * rad**2,
                   material=np.broadcast_to(np.asarray(material, np.int32), (n,)).copy(),
                   rolling_coef=np.broadcast_to(np.asarray(rolling_coef, np.float64), (n,)).copy(),
                   frozen=np.broadcast_to(np.asarray(frozen, np.uint8), (n,)).copy(),
                   position_at_build_m=pos.copy(), velocity_pred_m_s=vel.copy(), omega_pred_rad_s=omg.copy(),
                   dump_id=np.broadcast_to(np.asarray(dump_id, np.int32), (n,)).copy(),
                   pid=np.arange(n, dtype=np.int64) if pid is None else np.asarray(pid, np.int64).copy())

    def __len__(self) -> int:
        return len(self.radius_m)

    def reorder(self, order: np.ndarray) -> None:
        """Permute every array: new slot k holds the particle of old slot order[k]."""
        for f in fields(self):
            setattr(self, f.name, np.ascontiguousarray(getattr(self, f.name)[order]))

    def by_pid(self, name: str) -> np.ndarray:
        """A copy of one array sorted by pid (creation order; pids removed leave no gap here)."""
        return np.ascontiguousarray(getattr(self, name)[np.argsort(self.pid, kind="stable")])

    def subset(self, index) -> "Particles":
        """A copy holding the slots ``index`` (boolean mask or integer array)."""
        return Particles(**{f.name: np.ascontiguousarray(getattr(self, f.name)[index]) for f in fields(self)})

    @classmethod
    def concat(cls, parts) -> "Particles":
        """All particles of ``parts`` in one structure (pids kept as they are)."""
        parts = list(parts)
        return cls(**{f.name: np.ascontiguousarray(np.concatenate([getattr(q, f.name) for q in parts]))
                      for f in fields(cls)})

    @classmethod
    def empty(cls) -> "Particles":
        return cls.create(np.zeros((0, 3)), radius_m=1.0, density_kg_m3=1.0)

    def nbytes(self) -> int:
        return sum(getattr(self, f.name).nbytes for f in fields(self))

    def kinetic_energy_j(self) -> tuple[float, float]:
        """(translational, rotational) kinetic energy of the non-frozen particles."""
        m = self.frozen == 0
        v2 = np.einsum("ij,ij->i", self.velocity_m_s[m], self.velocity_m_s[m])
        w2 = np.einsum("ij,ij->i", self.omega_rad_s[m], self.omega_rad_s[m])
        inert = np.where(np.isfinite(self.inertia_kg_m2[m]), self.inertia_kg_m2[m], 0.0)
        return float(0.5 * np.sum(self.mass_kg[m] * v2)), float(0.5 * np.sum(inert * w2))


def _require(values: np.ndarray, ok: np.ndarray, name: str, allowed: str) -> None:
    """Refuse the first particle whose value is not allowed, naming it and the allowed range."""
    if ok.size and not np.all(ok):
        k = int(np.argmin(ok))
        raise ValueError(f"{name} = {values[k].tolist()} (particle {k}) is not allowed: it must be {allowed}")


def draw_rolling_coefficients(rng: np.random.Generator, n: int, distribution: str, **p) -> np.ndarray:
    """Per-particle rolling coefficients α_i (seed 002 emulates shape by rollability).

    ``uniform`` (low, high), ``normal`` (mean, std; clipped at 0), ``lognormal``
    (median, sigma of ln α), ``constant`` (value).
    """
    if distribution == "uniform":
        a = rng.uniform(p["low"], p["high"], n)
    elif distribution == "normal":
        a = np.clip(rng.normal(p["mean"], p["std"], n), 0.0, None)
    elif distribution == "lognormal":
        a = p["median"] * np.exp(p["sigma"] * rng.standard_normal(n))
    elif distribution == "constant":
        a = np.full(n, float(p["value"]))
    else:
        raise ValueError(f"rolling coefficient distribution {distribution!r} is not one of "
                         "'uniform', 'normal', 'lognormal', 'constant'")
    if np.any(a < 0.0):
        raise ValueError("rolling coefficients must be >= 0")
    return a
