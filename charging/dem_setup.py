"""What the DEM charging model builds from a case: contact registry, parcels, the initial bed.

Contact models (one per material pair, `charging.dem.registry`): Hertz normal force,
Tsuji damping (seed 001 appendix as corrected in seeds/README item 2), Mindlin tangential
spring with Coulomb cap, constant directional rolling torque −μ_r·R·F_n·ω̂
(seeds/README item 4).  Pair values: μ = mean of the two materials' `burden_friction`
(burden on burden), μ = `chute_friction` against the steel walls; e and μ_r the mean of
the two materials'.  Steel: E = 200 GPa, ν = 0.3.

With dem.contact = "linear" (seed 002): the linear spring–dashpot (Voigt) in the normal
direction, F_n = k_n·δ + η_n·v_n with η_n = 2|β|·sqrt(k_n·m*) (β from e as above), and a
linear history spring k_t = k_n/(2(1+ν)) (seed 004) with a dashpot and the Coulomb slider
|F_t| ≤ μ·F_ne in the tangential one; k_n = dem.normal_stiffness_n_m for every pair (walls
included).  With dem.rolling = "area_torque" (seed 002): M_r = −(3/8)·α_i·b·F_ne·ω̂, b =
sqrt(R*·δ) the contact radius, α_i per parcel drawn uniform in ᾱ·(1 ∓ s) (the material's
rolling_alpha_mean ᾱ and rolling_alpha_spread s; `rolling_alphas`).
With dem.twisting = "constant_torque": a couple −μ_tw·(R_i + R_j)/2·F_ne against the spin
about the contact normal (charging/dem/contact_twisting.py), μ_tw the mean of the two
materials' `twisting_friction` (the material's own against steel).

Coarse-graining (dem.coarse_grain = ℓ, or the material's own `coarse_grain`): a parcel of diameter ℓ·d stands for ℓ³ particles
of diameter d and keeps the particle's density, E, ν, e, μ and μ_r (the scaling of
Bierwisch et al. 2009, J. Mech. Phys. Solids 57:10, for cohesionless Hertz contacts:
with these rules a parcel's dynamics under gravity are the particle's, at a length scale
ℓ larger; the rolling torque μ_r·R·F_n scales with the parcel radius by construction).
The gas solve still sees the true diameters: each parcel carries its class's d.

Exact mass: the parcels of one dump are N_c = round(M·f_c / m_c) per size class c, and
their density is scaled by M·f_c / (N_c·m_c) (a part in N_c at most) so the parcels
hold exactly the dump's mass; a sector of Θ degrees gets the fraction Θ/360.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .dem import ContactRegistry, Material, PairModel
from .dem.particles import Particles

STEEL = Material("steel", 2.0e11, 0.3, 7850.0)
POLE = Material("pole", 2.0e11, 0.3, 7850.0)   # the frictionless axis cylinder of a periodic sector


@dataclass(frozen=True)
class ParcelClass:
    material: int          # index into the case's material table (charging.setup)
    dem_material: int      # index into the registry
    true_diameter_m: float
    diameter_m: float      # parcel: coarse_grain × true diameter
    mass_fraction: float
    density_kg_m3: float

    @property
    def mass_kg(self) -> float:
        return self.density_kg_m3 * math.pi / 6.0 * self.diameter_m**3


def burden_materials(case) -> list[str]:
    """Names of the case materials the DEM represents (the mixed layers are not particles)."""
    return list(case.materials)


def build_registry(case) -> ContactRegistry:
    """One DEM material per case material plus steel, with the pair models above."""
    soft = case.dem.youngs_modulus_pa
    names = burden_materials(case)
    mats = [Material(n, soft or case.materials[n].youngs_modulus_pa, case.materials[n].poisson_ratio,
                     case.materials[n].particle_density_kg_m3) for n in names] + [STEEL, POLE]
    pairs = {}
    if case.dem.contact == "linear":
        law = dict(normal="hooke", damping="linear", tangential="linear_history", kn_n_m=case.dem.normal_stiffness_n_m)
        pole = dict(normal="hooke", damping="linear", tangential="none", kn_n_m=case.dem.normal_stiffness_n_m)
    else:
        law = dict(normal="hertz", damping="tsuji", tangential="mindlin")
        pole = dict(normal="hertz", damping="tsuji", tangential="none")
    roll, twist = case.dem.rolling, case.dem.twisting
    for i, a in enumerate(names):
        ma = case.materials[a]
        for b in names[i:]:
            mb = case.materials[b]
            pairs[(a, b)] = PairModel(**law, rolling=roll, twisting=twist,
                                      restitution=0.5 * (ma.restitution + mb.restitution),
                                      friction=0.5 * (ma.burden_friction + mb.burden_friction),
                                      rolling_friction=0.5 * (ma.rolling_friction + mb.rolling_friction),
                                      twisting_friction=0.5 * (ma.twisting_friction + mb.twisting_friction))
        pairs[(a, "pole")] = PairModel(**pole, rolling="none", restitution=ma.restitution, friction=0.0)
        pairs[(a, "steel")] = PairModel(**law, rolling=roll, twisting=twist, restitution=ma.restitution,
                                        friction=ma.chute_friction, rolling_friction=ma.rolling_friction,
                                        twisting_friction=ma.twisting_friction)
    return ContactRegistry(mats, pairs=pairs)


def parcel_classes(case, index: dict[str, int], registry: ContactRegistry) -> dict[int, list[ParcelClass]]:
    """Parcel size classes per case-material index."""
    out = {}
    for name, m in case.materials.items():
        cg = m.coarse_grain or case.dem.coarse_grain
        mi = index[name]
        out[mi] = [ParcelClass(mi, registry.index(name), d_mm * 1e-3, cg * d_mm * 1e-3, f, m.particle_density_kg_m3)
                   for d_mm, f in zip(m.sizes_mm, m.mass_fractions) if f > 0.0]
    return out


def dump_parcels(classes: list[ParcelClass], mass_kg: float, rng: np.random.Generator, size_drift: float = 0.0):
    """(class index per parcel in release order, density per class) holding exactly mass_kg.

    size_drift = 0: the release order is a random permutation (a well-mixed hopper).
    size_drift = s > 0: the order follows `drift_fractions` (fines first, coarse last; the
    counts, hence the mass of every class, are the same as for s = 0): see `drift_order`."""
    counts, dens = dump_counts(classes, mass_kg)
    order = np.repeat(np.arange(len(classes)), counts)
    if size_drift > 0.0:
        masses = np.array([dens[k] * math.pi / 6.0 * c.diameter_m**3 for k, c in enumerate(classes)])
        return drift_order(order, masses, [c.true_diameter_m for c in classes], size_drift, rng), np.array(dens)
    return rng.permutation(order), np.array(dens)


def dump_counts(classes: list[ParcelClass], mass_kg: float) -> tuple[list[int], list[float]]:
    """(parcels per class, density per class) of a dump of mass_kg: n_c = round(M·f_c/m_c)
    (at least 1), and the class density scaled by M·f_c/(n_c·m_c) so the mass is exact."""
    counts, dens = [], []
    for c in classes:
        m_c = mass_kg * c.mass_fraction
        n = max(1, int(round(m_c / c.mass_kg))) if m_c > 0.0 else 0
        counts.append(n)
        dens.append(c.density_kg_m3 * (m_c / (n * c.mass_kg)) if n else c.density_kg_m3)
    return counts, dens


def lightest_densities(classes: dict[int, list[ParcelClass]], dumps_kg: list[tuple[int, float]]) -> dict:
    """Per material, the lowest density each class takes in any of the dumps (material, mass_kg).

    The exact-mass scaling of `dump_counts` makes a dump's parcels up to half a parcel's mass
    lighter than the class (a part in 2·n_c): the time step must allow for the lightest
    ones (a Hertz contact time at the impact speed or a linear spring's π·sqrt(m/k_n) is
    shorter for a lighter parcel), so the engine's template carries these densities."""
    low = {m: [c.density_kg_m3 for c in cl] for m, cl in classes.items()}
    for m, mass_kg in dumps_kg:
        _n, dens = dump_counts(classes[m], mass_kg)
        low[m] = [min(a, b) for a, b in zip(low[m], dens)]
    return low


def drift_fractions(diameters_m, mass_fractions, size_drift: float) -> tuple[np.ndarray, np.ndarray]:
    """(f_start, f_end) of a dump whose class fractions drift linearly with the discharged mass.

    With the classes sorted by diameter, x_k = 2·(F_{k−1} + f_k/2) − 1 ∈ (−1, 1) is the centred
    cumulative mass share at the middle of class k, and

        f_k(start) = f_k·(1 − s·x_k),   f_k(end) = f_k·(1 + s·x_k).

    Both sum to 1 (Σ f_k·x_k = 0) and are ≥ 0 for s ≤ 1; their mean over the dump is f_k, the
    material's mass_fractions.  Fines (x_k < 0) are richer at the start, coarse at the end:
    seed 002's hopper segregation, which it gives as a trend and takes from its own
    measurement; s is our parameter (the material key size_drift).  The drift f(M) itself
    is charging.dem.insertion.SizeClasses(d, f_start, f_end, drift_mass_kg = M_dump)."""
    d = np.asarray(diameters_m, float)
    f = np.asarray(mass_fractions, float)
    srt = np.argsort(d, kind="stable")
    cum = np.cumsum(f[srt]) - 0.5 * f[srt]
    x = np.empty_like(f)
    x[srt] = 2.0 * cum / f.sum() - 1.0
    return f * (1.0 - size_drift * x), f * (1.0 + size_drift * x)


def drift_order(order: np.ndarray, masses_kg: np.ndarray, diameters_m, size_drift: float,
                rng: np.random.Generator) -> np.ndarray:
    """Release order of the parcels `order` (class per parcel) for a linear size drift.

    Class k's share of the stream at the discharged mass fraction y = M/M_dump is
    f_k(y) = f_k·(1 − a_k + 2·a_k·y), a_k = s·x_k (`drift_fractions`), so the share of class
    k's own mass released by y is G_k(y) = (1 − a_k)·y + a_k·y².  Its j-th parcel (of n_k)
    is placed at the y solving G_k(y) = (j + U)/n_k, U uniform in [0, 1) (stratified:
    the class mass follows G_k to within one parcel), and the parcels leave in the
    order of their y.  s = 0 gives y = (j + U)/n_k: a well-mixed stream."""
    classes = np.unique(order)
    frac = np.array([masses_kg[k] * np.sum(order == k) for k in range(len(masses_kg))])
    frac = frac / frac.sum()
    _f0, f1 = drift_fractions(diameters_m, frac, size_drift)
    y = np.empty(len(order))
    for k in classes:
        idx = np.flatnonzero(order == k)
        u = (np.arange(len(idx)) + rng.random(len(idx))) / len(idx)
        a = f1[k] / frac[k] - 1.0          # s·x_k
        if abs(a) < 1e-12:
            y[idx] = u
        else:                               # (1 − a)·y + a·y² = u, the root in [0, 1]
            y[idx] = (-(1.0 - a) + np.sqrt((1.0 - a) ** 2 + 4.0 * a * u)) / (2.0 * a)
    return order[np.argsort(y, kind="stable")]


def rolling_alphas(case, material: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Per-parcel α_i of seed 002's area torque: uniform in ᾱ·(1 − s, 1 + s) per case material.

    `material` is the case-material index per parcel (charging.setup order).  Returns zeros
    unless dem.rolling = 'area_torque' (and draws nothing from rng then)."""
    out = np.zeros(len(material))
    if case.dem.rolling != "area_torque" or len(material) == 0:
        return out
    props = list(case.materials.values())
    u = rng.random(len(material))
    for mi in np.unique(material):
        m = props[int(mi)]
        sel = material == mi
        out[sel] = m.rolling_alpha_mean * (1.0 - m.rolling_alpha_spread + 2.0 * m.rolling_alpha_spread * u[sel])
    return out


def estimate_parcels(case, classes: dict[int, list[ParcelClass]], index: dict[str, int], bed_volume_m3: float,
                     bed_material: int) -> int:
    """Parcels of the initial bed and of all cycles' dumps (none leave: an upper bound)."""
    frac = case.dem.sector_deg / 360.0
    n = 0.0
    for d in case.program.dumps:
        cl = classes[index[d.material]]
        n += sum(d.mass_t * 1e3 * frac * c.mass_fraction / c.mass_kg for c in cl)
    n *= case.case.cycles
    d_bed = max(c.diameter_m for c in classes[bed_material])
    n += bed_volume_m3 * frac / d_bed**3
    return int(n)


def template_particles(classes: dict[int, list[ParcelClass]], densities: dict | None = None) -> Particles:
    """One particle of every class: what the engine's time step must allow for (with
    ``densities``, from `lightest_densities`, at the lightest a dump makes it)."""
    cl = [c for v in classes.values() for c in v]
    rho = ([d for m in classes for d in densities[m]] if densities is not None else [c.density_kg_m3 for c in cl])
    return Particles.create(np.zeros((len(cl), 3)), radius_m=[0.5 * c.diameter_m for c in cl],
                            density_kg_m3=rho, material=[c.dem_material for c in cl])


def gated_release_times(window_s: np.ndarray, azimuth0_rad: float, omega_rad_s: float, theta_rad: float) -> np.ndarray:
    """Release times [s] of a stream fed into a periodic sector 0 ≤ θ < Θ only while the chute
    is over it (`dem.sector_stream = "gated"`), at the full furnace's rate.

    window_s: for each parcel, the time the full furnace's chute takes to release the sector's
    mass up to and including it (cumulative mass / full rate).  The chute's azimuth is
    φ(t) = φ₀ + ω·t; the time it spends over the sector by t is
    W(t) = Σ_j |[0, t] ∩ {φ(t) − 2πj ∈ [0, Θ)}|, and a parcel leaves at W⁻¹(window_s).  So each
    pass of the chute over the sector lays what a pass lays in the full furnace, at the same
    rate and with the same return period, instead of Θ/360 of it on every pass (the "spread"
    stream: the chute's azimuth modulo Θ, the rate × Θ/360)."""
    w = np.asarray(window_s, float)
    if not omega_rad_s > 0.0:
        raise ValueError("a gated sector stream needs a rotating chute (chute.rpm > 0)")
    two_pi = 2.0 * math.pi
    phi0 = azimuth0_rad % two_pi
    a = w * omega_rad_s                                    # chute angle spent over the sector
    first = max(theta_rad - phi0, 0.0)                     # what is left of the window the chute starts in
    later = np.maximum(a - first, 0.0)
    n = np.floor(later / theta_rad)
    psi = np.where((a <= first) & (first > 0.0), phi0 + a, two_pi * (1.0 + n) + (later - n * theta_rad))
    return (psi - phi0) / omega_rad_s
