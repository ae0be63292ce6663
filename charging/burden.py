"""The burden: a stack of layers in the throat, each known by its top surface.

Surfaces are heights z (m) at fixed relative radii xi ∈ [0, 1]
(r = xi·r_w(z)); in the vertical throat r = xi·R.  Layer k lies between the
top of layer k−1 (or the bed base) and its own top; tops never cross
(top_k ≥ top_{k−1} everywhere).  Between nodes a surface is linear in xi in
the stretched depth zeta (geometry.py), which makes volumes exact:

    V_k = 2π·R²·Σ_i w_i·(zeta(top_k)_i − zeta(top_{k−1})_i),   w = xi_weights(xi).

Each layer carries its material (an index into the case's material table),
the dump, cycle and sub-ring that made it, and where its sizes are segregated
its size shift at the nodes (charging/heap_segregation.py).  The DEM's particle bed (issue 4)
will hang off the same object.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import exact
from .geometry import Throat, xi_weights
from .materials import MaterialProps


@dataclass
class LayerInfo:
    material: int
    dump: int  # global dump number, 1-based; 0 for the initial bed
    cycle: int  # 1-based; 0 for the initial bed
    ring: int  # sub-ring index within the dump
    size_shift: np.ndarray | None = None  # (2, nodes): δ(1/d32) [1/m], δd̄ [m] (charging/heap_segregation.py); None: uniform


@dataclass
class Burden:
    throat: Throat
    materials: list[MaterialProps]
    xi: np.ndarray
    base_z: np.ndarray
    tops: list[np.ndarray] = field(default_factory=list)
    info: list[LayerInfo] = field(default_factory=list)
    removed_mass_kg: np.ndarray | None = None  # per material, left through the domain bottom

    def __post_init__(self):
        self.weights = xi_weights(self.xi)
        if self.removed_mass_kg is None:
            self.removed_mass_kg = np.zeros(len(self.materials))

    # -- queries -----------------------------------------------------------
    def surface(self) -> np.ndarray:
        """z of the burden surface at the nodes."""
        return self.tops[-1] if self.tops else self.base_z

    def radii(self, z: np.ndarray) -> np.ndarray:
        """Physical radii of the nodes of a surface at heights z."""
        return self.xi * self.throat.wall_radius(z)

    def volume_between(self, z_low: np.ndarray, z_high: np.ndarray) -> float:
        """Exact volume (m³) between two surfaces (z_high ≥ z_low)."""
        t = self.throat
        return 2.0 * np.pi * t.radius_m**2 * exact.weighted_sum(t.zeta(z_high) - t.zeta(z_low), self.weights)

    def layer_volumes(self) -> np.ndarray:
        if not self.tops:
            return np.zeros(0)
        t = self.throat
        q = t.zeta(np.vstack([self.base_z] + self.tops))
        return 2.0 * np.pi * t.radius_m**2 * exact.weighted_sum(np.diff(q, axis=0), self.weights)

    def layer_masses(self) -> np.ndarray:
        rho = np.array([self.materials[i.material].bulk_density_kg_m3 for i in self.info])
        return self.layer_volumes() * rho

    def mass_by_material(self) -> np.ndarray:
        out = np.zeros(len(self.materials))
        if self.tops:
            np.add.at(out, [i.material for i in self.info], self.layer_masses())
        return out

    def bottom_of(self, k: int) -> np.ndarray:
        return self.tops[k - 1] if k > 0 else self.base_z

    # -- changes -----------------------------------------------------------
    def add_layer(self, top: np.ndarray, info: LayerInfo) -> None:
        top = np.maximum(np.asarray(top, dtype=float), self.surface())
        self.tops.append(top)
        self.info.append(info)

    # -- checkpoint ----------------------------------------------------------
    def as_initial_bed(self) -> "Burden":
        """This bed as a run's initial one (a spin-up's or another run's bed): every layer dump 0,
        cycle 0, and nothing removed yet, so the run's ledger starts at its first dump."""
        for info in self.info:
            info.dump, info.cycle = 0, 0
        self.removed_mass_kg = np.zeros_like(self.removed_mass_kg)
        return self

    def to_arrays(self) -> dict[str, np.ndarray]:
        n = len(self.xi)
        return {
            "xi": self.xi, "base_z_m": self.base_z,
            "tops_z_m": np.array(self.tops).reshape(-1, n),
            "layer_material": np.array([i.material for i in self.info], dtype=np.int64),
            "layer_dump": np.array([i.dump for i in self.info], dtype=np.int64),
            "layer_cycle": np.array([i.cycle for i in self.info], dtype=np.int64),
            "layer_ring": np.array([i.ring for i in self.info], dtype=np.int64),
            "layer_size_shift": np.array([np.zeros((2, n)) if i.size_shift is None else i.size_shift
                                          for i in self.info]).reshape(-1, 2, n),
            "removed_mass_kg": self.removed_mass_kg,
        }

    @classmethod
    def from_arrays(cls, throat: Throat, materials: list[MaterialProps], a: dict) -> "Burden":
        info = [LayerInfo(int(m), int(d), int(c), int(r)) for m, d, c, r in
                zip(a["layer_material"], a["layer_dump"], a["layer_cycle"], a["layer_ring"])]
        for layer, shift in zip(info, a.get("layer_size_shift", ())):   # a checkpoint before 06d70a3 has none
            if np.any(shift != 0.0):
                layer.size_shift = np.asarray(shift, float)
        return cls(throat, materials, np.asarray(a["xi"], float), np.asarray(a["base_z_m"], float),
                   [np.asarray(t, float) for t in a["tops_z_m"]], info, np.asarray(a["removed_mass_kg"], float))
