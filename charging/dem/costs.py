"""Cost controls of a DEM scene: softened modulus, coarse-graining, and the scene keys.

Softened modulus
    The stable time step of a Hertz contact is set by the Rayleigh time
    T_R = π·R·sqrt(ρ/G)/(0.1631ν + 0.8766) ∝ E^(-1/2), so a softer material lets the engine
    take longer steps: Δt ∝ E^(-1/2) (timestep.py).  What it costs (Hertz, Johnson 1985 §11.4):

        contact duration   t_H   = 2.87·(m*²/(R*·E*²·v))^(1/5)        ∝ E*^(-2/5)
        impact overlap     δ_max = (15·m*·v²/(16·E*·sqrt(R*)))^(2/5)   ∝ E*^(-2/5)
        static overlap     δ     = (3F/(4·E*·sqrt(R*)))^(2/3)          ∝ E*^(-2/3)

    so a bed of softened particles is more compressed (packing fraction up by ~3·δ/d) and
    its contacts last longer (collisions are slower, which matters for dense, fast flows:
    a contact lasts a larger fraction of the time between collisions).  Restitution and
    friction are kept (the Tsuji dashpot is defined from e, so e does not change with E).
    Seed 001 used G = 10⁷ Pa for the same reason.  ``soften`` replaces E (ν kept, so G
    follows) of the named materials and returns the registry and the time step that follows.

Coarse-graining (parcels of ℓ× the diameter)
    A parcel stands for ℓ³ original particles of the same material: diameter ℓ·d, the same
    density, so its mass is exactly ℓ³·m (mass conserved by construction).  With Hertz
    contacts of the same material, E, ν, e, μ and ρ are kept (Bierwisch, Kraft, Riedel &
    Moseler 2009, J. Mech. Phys. Solids 57:10–31: for Hertz–Mindlin with unchanged material
    the energy density and the stress of the bulk are invariant under d → ℓ·d; Radl,
    Radeke, Khinast & Sundaresan 2011, 8th Int. Conf. CFD in Oil & Gas, Metallurgical and
    Process Industries, "parcel-based approach", use the same rule).  Under that rule a
    contact's overlap scales as ℓ (δ/d kept), its force as ℓ² (stress × area).  The
    remaining parameters are scaled so that the dimensionless groups stay the same:

    ==========================  =========  =================================================
    parameter                   factor     why
    ==========================  =========  =================================================
    E, ν, ρ, e, μ               1          Bierwisch et al. 2009 (Hertz, same material)
    μ_r (constant_torque, sds)  1          torque μ_r·R·F already carries the radius
    μ_tw (twisting couple)      1          couple μ_tw·R̄·F already carries the radius
    α_i (area_torque, seed 002) 1          torque (3/8)·α·b·F, contact radius b ∝ ℓ
    Hooke k_n, k_t [N/m]        ℓ          δ/d kept under forces ∝ ℓ²
    SDS k_r [N/m]               ℓ          rolling displacement ∝ ℓ, force ∝ ℓ²
    SDS γ_r [N·s/m]             ℓ²         damping ratio γ/(2·sqrt(k·m)) kept (m ∝ ℓ³)
    cohesion (not modelled)     ℓ² force   a cohesive force must scale with the contact
                                           forces (ℓ²), i.e. a surface energy ∝ ℓ
    ==========================  =========  =================================================

    (The review the project cites for these rules is Chan & Washino 2018, KONA; the
    cohesion row is the rule of Bierwisch et al. 2009 and Chan & Washino; it is stated for
    completeness, the engine has no cohesion model.)  What coarse-graining does not keep:
    the number of particles across a narrow gap (a chute, a rock box, the throat's
    layers: a layer of 10 particle diameters holds 10/ℓ parcels), size segregation of
    classes that merge, and the Rayleigh time, which grows as ℓ (fewer, longer steps:
    the cost falls as ℓ⁻³ in particles × ℓ⁻¹ in steps ≈ ℓ⁻⁴).

Scene keys (``CostControls.from_table``), SI with units in the names:

    softened_youngs_modulus_pa   E of the burden materials (> 0; walls keep theirs)
    coarse_graining_factor       ℓ ≥ 1
    freeze_speed_m_s, freeze_rest_s, freeze_depth_m   freezing (freeze.py), all three or none
    sampling_plane_z_m           the delivery plane of seed 003 (sampling.py)
    sector_deg                   360, or a periodic sector ≤ 180° with 360/Θ an integer (sector.py)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .registry import ContactRegistry, Material, PairModel
from .timestep import TimestepAdvice, advise


# ---- softened modulus ------------------------------------------------------------------
@dataclass(frozen=True)
class Softening:
    registry: ContactRegistry
    advice: TimestepAdvice                 # Δt that follows (recommended, limit, reason)
    youngs_ratio: float                    # E_soft / E_original of the softened materials (worst)
    contact_time_ratio: float              # (E_soft/E)^(-2/5), Hertz duration of an impact
    overlap_ratio: float                   # (E_soft/E)^(-2/5), impact overlap
    static_overlap_ratio: float            # (E_soft/E)^(-2/3), overlap under a given load


def soften(registry: ContactRegistry, youngs_modulus_pa: float, template_radius_m, template_material,
           template_mass_kg, materials=None, wall_materials=(), max_impact_speed_m_s: float = 5.0) -> Softening:
    """The registry with E = ``youngs_modulus_pa`` for ``materials`` (names; default: every
    material with a density > 0, i.e. the burden, walls keep theirs), and the Δt that follows.

    Only a softening is accepted (E_soft ≤ E of each named material).  The ratios are those
    of a pair of two softened particles (for a particle–wall pair with a stiff wall the
    particle's E dominates E* and the same ratios hold to within (E/E_wall)).
    """
    e_soft = float(youngs_modulus_pa)
    if not (e_soft > 0.0 and math.isfinite(e_soft)):
        raise ValueError(f"softened_youngs_modulus_pa = {youngs_modulus_pa} must be finite and > 0")
    names = [m.name for m in registry.materials if m.density_kg_m3 > 0.0] if materials is None else list(materials)
    new_mats: list[Material] = []
    ratio = 1.0
    for m in registry.materials:
        if m.name in names:
            if e_soft > m.youngs_modulus_pa:
                raise ValueError(f"softened_youngs_modulus_pa = {e_soft:.4g} Pa is stiffer than material "
                                 f"{m.name!r} (E = {m.youngs_modulus_pa:.4g} Pa): only softening is allowed")
            ratio = min(ratio, e_soft / m.youngs_modulus_pa)
            new_mats.append(replace(m, youngs_modulus_pa=e_soft))
        else:
            new_mats.append(m)
    unknown = set(names) - {m.name for m in registry.materials}
    if unknown:
        raise KeyError(f"soften: unknown materials {sorted(unknown)}")
    reg = ContactRegistry(new_mats, pairs=dict(registry.pairs), default=registry.default)
    adv = advise(reg, np.asarray(template_material), np.asarray(template_radius_m, float),
                 np.asarray(template_mass_kg, float), [reg.index(w) if isinstance(w, str) else int(w)
                                                        for w in wall_materials], max_impact_speed_m_s)
    return Softening(reg, adv, ratio, ratio ** -0.4, ratio ** -0.4, ratio ** (-2.0 / 3.0))


# ---- coarse-graining -------------------------------------------------------------------
@dataclass(frozen=True)
class CoarseGraining:
    """Parcels of a size distribution: class k of diameter d_k becomes parcels of ℓ·d_k."""

    factor: float                       # ℓ
    diameter_m: np.ndarray              # original class diameters d_k
    mass_fraction: np.ndarray           # w_k (sum 1), unchanged by coarse-graining
    parcel_diameter_m: np.ndarray       # ℓ·d_k

    @property
    def number_factor(self) -> float:
        """ℓ³: original particles per parcel."""
        return self.factor ** 3

    def parcel_mass_kg(self, density_kg_m3) -> np.ndarray:
        """ℓ³·ρ·π·d³/6 per class."""
        return np.asarray(density_kg_m3, float) * np.pi / 6.0 * self.parcel_diameter_m ** 3

    def counts(self, total_mass_kg: float, density_kg_m3) -> tuple[np.ndarray, np.ndarray]:
        """(original particles, parcels) per class for a charge of ``total_mass_kg`` (real-valued;
        Σ parcels_k·parcel_mass_k = total mass = Σ originals_k·m_k)."""
        m0 = np.asarray(density_kg_m3, float) * np.pi / 6.0 * self.diameter_m ** 3
        n0 = total_mass_kg * self.mass_fraction / m0
        return n0, n0 / self.number_factor

    def integer_parcels(self, total_mass_kg: float, density_kg_m3, carry_kg=None) -> tuple[np.ndarray, np.ndarray]:
        """Whole parcels per class and the mass left over per class (carry it to the next
        charge or insertion batch: Σ parcels·mass + left over = total mass + carry in)."""
        mp = self.parcel_mass_kg(density_kg_m3)
        want = total_mass_kg * self.mass_fraction + (0.0 if carry_kg is None else np.asarray(carry_kg, float))
        n = np.floor(want / mp + 1e-12).astype(np.int64)
        return n, want - n * mp

    def registry(self, registry: ContactRegistry) -> ContactRegistry:
        """The registry with the length-carrying parameters scaled (table in the module docstring)."""
        ell = self.factor

        def scale(pm: PairModel) -> PairModel:
            return replace(pm,
                           kn_n_m=None if pm.kn_n_m is None else pm.kn_n_m * ell,
                           kt_n_m=None if pm.kt_n_m is None else pm.kt_n_m * ell,
                           k_roll_n_m=pm.k_roll_n_m * ell,
                           gamma_roll_n_s_m=pm.gamma_roll_n_s_m * ell * ell)

        return ContactRegistry(list(registry.materials), pairs={k: scale(v) for k, v in registry.pairs.items()},
                               default=None if registry.default is None else scale(registry.default))


def coarse_grain(diameter_m, mass_fraction, factor: float) -> CoarseGraining:
    """Map a size distribution (class diameters, mass fractions) to parcels of ℓ = ``factor``."""
    d = np.atleast_1d(np.asarray(diameter_m, float))
    w = np.atleast_1d(np.asarray(mass_fraction, float))
    if not (math.isfinite(factor) and factor >= 1.0):
        raise ValueError(f"coarse_graining_factor = {factor} must be >= 1")
    if d.shape != w.shape or d.ndim != 1 or len(d) == 0:
        raise ValueError("coarse_grain: diameters and mass fractions need one entry per class")
    if np.any(d <= 0.0) or np.any(w < 0.0):
        raise ValueError("coarse_grain: diameters must be > 0 and mass fractions >= 0")
    s = float(w.sum())
    if abs(s - 1.0) > 1e-6:
        raise ValueError(f"coarse_grain: mass fractions sum to {s}, not 1")
    return CoarseGraining(float(factor), d, w / s, d * float(factor))


# ---- the scene keys ---------------------------------------------------------------------
@dataclass(frozen=True)
class CostControls:
    softened_youngs_modulus_pa: float | None = None
    coarse_graining_factor: float = 1.0
    freeze_speed_m_s: float | None = None
    freeze_rest_s: float | None = None
    freeze_depth_m: float | None = None
    sampling_plane_z_m: float | None = None
    sector_deg: float = 360.0

    @property
    def freezing(self) -> bool:
        return self.freeze_speed_m_s is not None

    @classmethod
    def from_table(cls, table: dict, where: str = "[dem]") -> "CostControls":
        """Parse and check a scene's cost-control keys; refuse unknown keys and bad values."""
        known = {f for f in cls.__dataclass_fields__}
        bad = sorted(set(table) - known)
        if bad:
            raise ValueError(f"{where}: unknown cost-control keys {bad}; known: {sorted(known)}")
        kw = dict(table)

        def need(key, ok, rule):
            if key in kw and kw[key] is not None:
                v = kw[key]
                if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) or not ok(v):
                    raise ValueError(f"{where}: {key} = {v!r} must be {rule}")

        need("softened_youngs_modulus_pa", lambda v: v > 0.0, "> 0 [Pa]")
        need("coarse_graining_factor", lambda v: v >= 1.0, ">= 1")
        need("freeze_speed_m_s", lambda v: v > 0.0, "> 0 [m/s]")
        need("freeze_rest_s", lambda v: v >= 0.0, ">= 0 [s]")
        need("freeze_depth_m", lambda v: v >= 0.0, ">= 0 [m]")
        need("sampling_plane_z_m", lambda v: True, "a finite height [m]")
        need("sector_deg", lambda v: 0.0 < v <= 360.0, "in (0, 360]")
        fz = [kw.get(k) is not None for k in ("freeze_speed_m_s", "freeze_rest_s", "freeze_depth_m")]
        if any(fz) and not all(fz):
            raise ValueError(f"{where}: freezing needs all of freeze_speed_m_s, freeze_rest_s, freeze_depth_m")
        sec = kw.get("sector_deg", 360.0)
        if sec != 360.0 and (sec > 180.0 or abs(360.0 / sec - round(360.0 / sec)) > 1e-9):
            raise ValueError(f"{where}: sector_deg = {sec!r} must be 360 or a periodic sector of at most 180° "
                             "that tiles the furnace (360/sector_deg an integer: 180, 120, 90, 60, 45, 30, ...)")
        return cls(**kw)

    def prepare(self, registry: ContactRegistry, template_radius_m, template_material, template_mass_kg,
                wall_materials=(), max_impact_speed_m_s: float = 5.0) -> dict:
        """What a scene needs from these keys: ``registry`` (softened, then with the
        coarse-graining's parameter scaling), ``advice`` (its Δt), ``freezer``,
        ``sampling_plane`` and ``sector`` (None where the key is not set).  The template
        particles are the scene's (already coarse-grained) sizes, materials and masses."""
        from .freeze import Freezer
        from .sampling import SamplingPlane

        reg = registry
        if self.softened_youngs_modulus_pa is not None:
            reg = soften(reg, self.softened_youngs_modulus_pa, template_radius_m, template_material,
                         template_mass_kg, wall_materials=wall_materials,
                         max_impact_speed_m_s=max_impact_speed_m_s).registry
        if self.coarse_graining_factor != 1.0:
            reg = CoarseGraining(self.coarse_graining_factor, np.ones(1), np.ones(1), np.ones(1)).registry(reg)
        adv = advise(reg, np.asarray(template_material), np.asarray(template_radius_m, float),
                     np.asarray(template_mass_kg, float),
                     [reg.index(w) if isinstance(w, str) else int(w) for w in wall_materials], max_impact_speed_m_s)
        return dict(registry=reg, advice=adv,
                    freezer=(Freezer(self.freeze_speed_m_s, self.freeze_rest_s, self.freeze_depth_m)
                             if self.freezing else None),
                    sampling_plane=(SamplingPlane(self.sampling_plane_z_m)
                                    if self.sampling_plane_z_m is not None else None),
                    sector=self.sector())

    def sector(self):
        """The periodic Sector of these keys (None for 360°)."""
        from .sector import Sector

        return None if self.sector_deg == 360.0 else Sector(self.sector_deg)
