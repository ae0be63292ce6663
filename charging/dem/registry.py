"""Materials and the contact model of every material pair, composed as LAMMPS `pair granular`.

A contact model is five independent parts chosen by keyword, as in LAMMPS's `pair granular`
(normal / damping / tangential / rolling / twisting):

=============  ====================================================================
part           keywords
=============  ====================================================================
normal         ``hertz`` (E*, ν from the materials), ``hooke`` (kn given)
damping        ``tsuji`` (Hertz; corrected form, seeds/README item 2), ``linear``
               (Hooke; viscous dashpot from the restitution), ``none``
tangential     ``mindlin`` (k_t = 8·G*·a, history), ``linear_history`` (k_t given or
               kn/(2(1+ν)), seed 004), ``none``
rolling        ``none``, ``constant_torque`` (seeds/README item 4), ``area_torque``
               (seed 002, per-particle α_i), ``sds`` (spring–dashpot–slider, the EPSD
               family; LAMMPS ``rolling sds``)
twisting       ``none``, ``constant_torque`` (μ_tw·R̄·F_n against the spin about the
               normal; Yade's twisting limit; contact_twisting.py)
=============  ====================================================================

Mixing rules (seed 001 appendix, Eqs. A3, corrected A7c per seeds/README item 3):

    E* = [(1 − ν_i²)/E_i + (1 − ν_j²)/E_j]⁻¹
    G* = [(2 − ν_i)/G_i + (2 − ν_j)/G_j]⁻¹,   G = E / (2(1 + ν))

The registry turns the keywords into two arrays read by the jitted kernels: ``codes``
(int32, [M, M, 5]) and ``params`` (float64, [M, M, NPARAM]); see the P_* indices below.
The damping prefactors c_n, c_t are stored so that every model reads η = c·sqrt(S·m*)
with S the contact stiffness (dF/dδ for the normal part, the tangential spring for the
tangential part).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

# ---- model codes (part 0 normal, 1 damping, 2 tangential, 3 rolling, 4 twisting) ---------
NORMAL_HOOKE, NORMAL_HERTZ = 0, 1
DAMP_NONE, DAMP_TSUJI, DAMP_LINEAR = 0, 1, 2
TANG_NONE, TANG_MINDLIN, TANG_LINEAR = 0, 1, 2
ROLL_NONE, ROLL_CONSTANT, ROLL_AREA, ROLL_SDS = 0, 1, 2, 3
TWIST_NONE, TWIST_CONSTANT = 0, 1

NORMAL_MODELS = {"hooke": NORMAL_HOOKE, "hertz": NORMAL_HERTZ}
DAMPING_MODELS = {"none": DAMP_NONE, "tsuji": DAMP_TSUJI, "linear": DAMP_LINEAR}
TANGENTIAL_MODELS = {"none": TANG_NONE, "mindlin": TANG_MINDLIN, "linear_history": TANG_LINEAR}
ROLLING_MODELS = {"none": ROLL_NONE, "constant_torque": ROLL_CONSTANT,
                  "area_torque": ROLL_AREA, "sds": ROLL_SDS}
TWISTING_MODELS = {"none": TWIST_NONE, "constant_torque": TWIST_CONSTANT}

# ---- parameter slots ------------------------------------------------------------------
P_KN = 0    # hertz: E* [Pa]; hooke: kn [N/m]
P_KT = 1    # mindlin: G* [Pa]; linear_history: kt [N/m]
P_CN = 2    # normal damping prefactor c_n [-]:   η_n = c_n·sqrt(S_n·m*)
P_CT = 3    # tangential damping prefactor c_t [-]: η_t = c_t·sqrt(S_t·m*)
P_MU = 4    # sliding friction μ [-]
P_MUR = 5   # rolling friction μ_r [-] (constant_torque, sds)
P_KR = 6    # rolling spring k_r [N/m] (sds)
P_GR = 7    # rolling dashpot γ_r [N·s/m] (sds)
P_CTN = 8   # c_t·sqrt(S_t/S_n) where S_t/S_n is a constant of the pair (hertz+mindlin: 4G*/E*,
            # hooke+linear_history: k_t/k_n), else −1: then η_t = P_CTN·sqrt(S_n·m*) saves a sqrt
P_MUT = 9   # twisting friction μ_tw [-] (constant_torque)
NPARAM = 10


@dataclass(frozen=True)
class Material:
    """An elastic solid (a burden material or a wall's)."""

    name: str
    youngs_modulus_pa: float
    poisson_ratio: float
    density_kg_m3: float = 0.0  # walls may leave it 0

    @property
    def shear_modulus_pa(self) -> float:
        return self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))

    def validate(self) -> None:
        if not (math.isfinite(self.youngs_modulus_pa) and self.youngs_modulus_pa > 0.0):
            raise ValueError(f"material {self.name!r}: youngs_modulus_pa = {self.youngs_modulus_pa} must be "
                             "finite and > 0, i.e. in (0, inf) Pa")
        if not -1.0 < self.poisson_ratio < 0.5:
            raise ValueError(f"material {self.name!r}: poisson_ratio = {self.poisson_ratio} must be in (-1, 0.5)")
        if not (math.isfinite(self.density_kg_m3) and self.density_kg_m3 >= 0.0):
            raise ValueError(f"material {self.name!r}: density_kg_m3 = {self.density_kg_m3} must be finite and "
                             ">= 0, i.e. in [0, inf) kg/m³ (0 only for wall materials)")


@dataclass(frozen=True)
class PairModel:
    """Contact model of one material pair (keywords as in LAMMPS `pair granular`)."""

    normal: str = "hertz"
    damping: str = "tsuji"
    tangential: str = "mindlin"
    rolling: str = "none"
    twisting: str = "none"
    restitution: float = 0.5
    friction: float = 0.5
    rolling_friction: float = 0.0
    twisting_friction: float = 0.0       # constant_torque twisting only
    kn_n_m: float | None = None          # hooke only
    kt_n_m: float | None = None          # linear_history; default kn/(2(1+ν)) (seed 004)
    k_roll_n_m: float = 0.0              # sds only
    gamma_roll_n_s_m: float = 0.0        # sds only
    tangential_damping: float = 1.0      # scale of the tangential dashpot (0 switches it off)


def damping_beta(restitution: float) -> float:
    """β = ln e / sqrt(ln²e + π²) (≤ 0); β = 0 for e = 1 (seed 001, Eq. A4)."""
    if restitution >= 1.0:
        return 0.0
    le = math.log(restitution)
    return le / math.sqrt(le * le + math.pi * math.pi)


def effective_youngs(a: Material, b: Material) -> float:
    """E* = [(1 − ν_i²)/E_i + (1 − ν_j²)/E_j]⁻¹ (seed 001, Eq. A3b)."""
    return 1.0 / ((1.0 - a.poisson_ratio**2) / a.youngs_modulus_pa
                  + (1.0 - b.poisson_ratio**2) / b.youngs_modulus_pa)


def effective_shear(a: Material, b: Material) -> float:
    """G* = [(2 − ν_i)/G_i + (2 − ν_j)/G_j]⁻¹ (Mindlin; seeds/README item 3 corrects A7c)."""
    return 1.0 / ((2.0 - a.poisson_ratio) / a.shear_modulus_pa
                  + (2.0 - b.poisson_ratio) / b.shear_modulus_pa)


def _pick(table: dict, key: str, part: str, pair: tuple[str, str]) -> int:
    if key not in table:
        raise ValueError(f"pair {pair}: {part} = {key!r} is not one of {sorted(table)}")
    return table[key]


@dataclass
class ContactRegistry:
    """All materials (particles' and walls') and one PairModel per unordered pair."""

    materials: list[Material]
    pairs: dict[tuple[str, str], PairModel] = field(default_factory=dict)
    default: PairModel | None = None

    def __post_init__(self) -> None:
        names = [m.name for m in self.materials]
        if len(set(names)) != len(names):
            raise ValueError(f"material names must be unique, got {names}")
        for m in self.materials:
            m.validate()
        for a, b in self.pairs:
            for n in (a, b):
                if n not in names:
                    raise ValueError(f"pair ({a!r}, {b!r}) names unknown material {n!r}; known: {names}")
        self.codes, self.params = self._build()

    # ---------------------------------------------------------------------------------
    def index(self, name: str) -> int:
        for k, m in enumerate(self.materials):
            if m.name == name:
                return k
        raise KeyError(f"unknown material {name!r}; known: {[m.name for m in self.materials]}")

    def model(self, a: str, b: str) -> PairModel:
        pm = self.pairs.get((a, b)) or self.pairs.get((b, a)) or self.default
        if pm is None:
            raise ValueError(f"no contact model for the material pair ({a!r}, {b!r}) and no default")
        return pm

    def _build(self) -> tuple[np.ndarray, np.ndarray]:
        nm = len(self.materials)
        codes = np.zeros((nm, nm, 5), dtype=np.int32)
        params = np.zeros((nm, nm, NPARAM), dtype=np.float64)
        for i, mi in enumerate(self.materials):
            for j, mj in enumerate(self.materials):
                pm = self.pairs.get((mi.name, mj.name)) or self.pairs.get((mj.name, mi.name)) or self.default
                if pm is None:
                    continue  # filled with "no model"; Engine checks the pairs it uses
                codes[i, j], params[i, j] = self._pair_arrays(mi, mj, pm)
        return codes, params

    @staticmethod
    def _pair_arrays(mi: Material, mj: Material, pm: PairModel) -> tuple[np.ndarray, np.ndarray]:
        pair = (mi.name, mj.name)
        cn = _pick(NORMAL_MODELS, pm.normal, "normal", pair)
        cd = _pick(DAMPING_MODELS, pm.damping, "damping", pair)
        ct = _pick(TANGENTIAL_MODELS, pm.tangential, "tangential", pair)
        cr = _pick(ROLLING_MODELS, pm.rolling, "rolling", pair)
        cw = _pick(TWISTING_MODELS, pm.twisting, "twisting", pair)
        if not 0.0 < pm.restitution <= 1.0:
            raise ValueError(f"pair {pair}: restitution = {pm.restitution} must be in (0, 1]")
        for name in ("friction", "rolling_friction", "twisting_friction"):
            value = getattr(pm, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"pair {pair}: {name} = {value} must be finite and >= 0, i.e. in [0, inf)")
        if cd == DAMP_TSUJI and cn != NORMAL_HERTZ:
            raise ValueError(f"pair {pair}: damping 'tsuji' needs normal 'hertz'")
        if cd == DAMP_LINEAR and cn != NORMAL_HOOKE:
            raise ValueError(f"pair {pair}: damping 'linear' needs normal 'hooke'")
        p = np.zeros(NPARAM)
        if cn == NORMAL_HERTZ:
            p[P_KN] = effective_youngs(mi, mj)
        else:
            if pm.kn_n_m is None or not pm.kn_n_m > 0.0:
                raise ValueError(f"pair {pair}: normal 'hooke' needs kn_n_m > 0 (got {pm.kn_n_m}); "
                                 "seed 004's rule is timestep.kn_for_timestep(m, dt)")
            p[P_KN] = pm.kn_n_m
        if ct == TANG_MINDLIN:
            p[P_KT] = effective_shear(mi, mj)
        elif ct == TANG_LINEAR:
            if pm.kt_n_m is not None:
                p[P_KT] = pm.kt_n_m
            elif cn == NORMAL_HOOKE:
                nu = 0.5 * (mi.poisson_ratio + mj.poisson_ratio)
                p[P_KT] = pm.kn_n_m / (2.0 * (1.0 + nu))  # seed 004, Table 1: kt = kn/[2(1+ν)]
            else:
                raise ValueError(f"pair {pair}: tangential 'linear_history' with normal 'hertz' needs kt_n_m")
        beta = abs(damping_beta(pm.restitution))
        if cd == DAMP_TSUJI:
            # corrected (seeds/README item 2; Tsuji 1992 as in EDEM): η = 2·sqrt(5/6)·|β|·sqrt(S·m*)
            p[P_CN] = 2.0 * math.sqrt(5.0 / 6.0) * beta
        elif cd == DAMP_LINEAR:
            # linear spring–dashpot: η = 2ζ·sqrt(k·m*), ζ = −ln e/sqrt(π² + ln²e) = |β|
            p[P_CN] = 2.0 * beta
        p[P_CT] = p[P_CN] * pm.tangential_damping
        p[P_CTN] = -1.0
        if cn == NORMAL_HERTZ and ct == TANG_MINDLIN:
            p[P_CTN] = p[P_CT] * math.sqrt(4.0 * p[P_KT] / p[P_KN])
        elif cn == NORMAL_HOOKE and ct == TANG_LINEAR:
            p[P_CTN] = p[P_CT] * math.sqrt(p[P_KT] / p[P_KN])
        p[P_MU] = pm.friction if ct != TANG_NONE else 0.0
        p[P_MUR] = pm.rolling_friction
        if cr == ROLL_SDS:
            if not pm.k_roll_n_m > 0.0 or pm.gamma_roll_n_s_m < 0.0:
                raise ValueError(f"pair {pair}: rolling 'sds' needs k_roll_n_m > 0 and gamma_roll_n_s_m >= 0")
        p[P_KR] = pm.k_roll_n_m
        p[P_GR] = pm.gamma_roll_n_s_m
        p[P_MUT] = pm.twisting_friction if cw != TWIST_NONE else 0.0
        return np.array([cn, cd, ct, cr, cw], dtype=np.int32), p

    def has_model(self, i: int, j: int) -> bool:
        a, b = self.materials[i].name, self.materials[j].name
        return bool(self.pairs.get((a, b)) or self.pairs.get((b, a)) or self.default)
