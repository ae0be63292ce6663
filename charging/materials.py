"""Derived properties of burden materials.

Sauter mean diameter of the size classes (mass fractions x_i, diameters d_i,
one particle density):  d32 = 1 / Σ (x_i / d_i).
Bed porosity, when the case leaves it out: ε = 1 − ρ_bulk / ρ_particle.
Repose angles, `park` model (seed 000 Eqs. 8–9, D in m, X the landing radius,
d the throat diameter):
    α = A_max · C · D^0.05 / (4 · F_s^0.05)
    β = α · (d/2 − X^1.4) / 5.8
Eq. 9 was fitted on scaled models; at full scale d/2 − X^1.4 turns negative
for X > (d/2)^(1/1.4) (3.3 m in a 10.8 m throat), so β is clamped to
[1°, α] and the clamp is reported in the docs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MaterialProps:
    """Everything the stages need about one material (or a mixed layer)."""

    name: str
    kind: str  # "coke", "ore" or "mixed"
    bulk_density_kg_m3: float
    particle_density_kg_m3: float
    porosity: float
    sauter_diameter_m: float
    shape_factor: float
    ore_solid_fraction: float  # ore share of the solid volume (1 ore, 0 coke)
    ore_mass_fraction: float  # ore share of the mass
    repose_model: str = "constant"
    repose_inner_deg: float = 35.0
    repose_outer_deg: float = 30.0
    repose_max_deg: float = 35.3
    repose_constant: float = 4.5
    chute_friction: float = 0.35
    burden_friction: float = 0.55
    ore_mean_diameter_m: float = 0.0   # mass-weighted mean diameter d̄ of the ore (a sieve analysis's); 0 for coke
    coke_mean_diameter_m: float = 0.0  # the same of the coke; 0 for ore
    heap_segregation: float = 0.0      # s of charging/heap_segregation.py (0: none)
    class_diameters_m: tuple = ()      # the size classes, finest first
    class_mass_fractions: tuple = ()   # their mass fractions (sum 1)

    @classmethod
    def from_case(cls, name: str, m) -> "MaterialProps":
        d = np.asarray(m.sizes_mm, dtype=float) * 1e-3
        x = np.asarray(m.mass_fractions, dtype=float)
        d32 = 1.0 / float(np.sum(x / d))
        order = np.argsort(d, kind="stable")
        ore = m.kind == "ore"
        eps = m.porosity if m.porosity is not None else 1.0 - m.bulk_density_kg_m3 / m.particle_density_kg_m3
        return cls(name=name, kind=m.kind, bulk_density_kg_m3=m.bulk_density_kg_m3,
                   particle_density_kg_m3=m.particle_density_kg_m3, porosity=float(eps),
                   sauter_diameter_m=d32, shape_factor=m.shape_factor,
                   ore_solid_fraction=1.0 if m.kind == "ore" else 0.0,
                   ore_mass_fraction=1.0 if m.kind == "ore" else 0.0,
                   repose_model=m.repose_model, repose_inner_deg=m.repose_inner_deg,
                   repose_outer_deg=m.repose_outer_deg, repose_max_deg=m.repose_max_deg,
                   repose_constant=m.repose_constant, chute_friction=m.chute_friction,
                   burden_friction=m.burden_friction,
                   ore_mean_diameter_m=float(np.sum(x * d) / x.sum()) if ore else 0.0,
                   coke_mean_diameter_m=0.0 if ore else float(np.sum(x * d) / x.sum()),
                   heap_segregation=float(getattr(m, "heap_segregation", 0.0)),
                   class_diameters_m=tuple(float(v) for v in d[order]),
                   class_mass_fractions=tuple(float(v) for v in x[order] / x.sum()))

    def repose_angles_deg(self, landing_radius_m: float, throat_radius_m: float) -> tuple[float, float]:
        """(inner, outer) repose angles of a pile whose crest is at landing_radius_m."""
        if self.repose_model == "constant":
            return self.repose_inner_deg, self.repose_outer_deg
        alpha = self.repose_max_deg * self.repose_constant * self.sauter_diameter_m**0.05 / (4.0 * self.shape_factor**0.05)
        alpha = float(np.clip(alpha, 1.0, 60.0))
        beta = alpha * (throat_radius_m - max(landing_radius_m, 0.0) ** 1.4) / 5.8
        return alpha, float(np.clip(beta, 1.0, alpha))


def mixed_props(coke: MaterialProps, ore: MaterialProps, ore_volume_fraction: float, porosity: float) -> MaterialProps:
    """A mixed layer of `ore` in `coke` (solid volume fractions f_o, 1 − f_o).

    Densities mix by solid volume; the Sauter diameter and shape factor keep
    the specific surface 6/(φ·d) of the solids (the quantity Ergun sees).
    """
    fo, fc = ore_volume_fraction, 1.0 - ore_volume_fraction
    rho_p = fo * ore.particle_density_kg_m3 + fc * coke.particle_density_kg_m3
    inv_d = fo / ore.sauter_diameter_m + fc / coke.sauter_diameter_m
    inv_phid = fo / (ore.shape_factor * ore.sauter_diameter_m) + fc / (coke.shape_factor * coke.sauter_diameter_m)
    d32 = 1.0 / inv_d
    phi = inv_d / inv_phid
    return MaterialProps(name=f"mixed:{coke.name}+{ore.name}", kind="mixed",
                         bulk_density_kg_m3=rho_p * (1.0 - porosity), particle_density_kg_m3=rho_p,
                         porosity=porosity, sauter_diameter_m=d32, shape_factor=phi, ore_solid_fraction=fo,
                         ore_mass_fraction=fo * ore.particle_density_kg_m3 / rho_p,
                         ore_mean_diameter_m=ore.ore_mean_diameter_m, coke_mean_diameter_m=coke.coke_mean_diameter_m,
                         repose_inner_deg=ore.repose_inner_deg, repose_outer_deg=ore.repose_outer_deg)
