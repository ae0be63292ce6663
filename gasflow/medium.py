"""Checked inputs turned into a per-cell stack of Ergun components.

Every cell holds up to Nc components k with volume shares f_k of the cell's
interior (Σ_k f_k = 1):

* k = 0: free board, share 1 − β/χ (β = ``burden_fraction``, χ = ``interior_fraction``);
* k = 1: burden with the cell's own properties (porosity, diameter, shape factor),
  share (β/χ)·(1 − Σ_g λ_g);
* k = 2 + g: layer group g of the optional stack, share (β/χ)·λ_g, λ = ``layer_fractions``
  (shares of the cell's *burden* volume).

Each component has mass-form Ergun coefficients a_k, b_k (see ergun.py).  The free
board is Ergun with ε = 0.99, d = 1 m, φ = 1 by default: its resistance per metre
is about 10⁻⁵ of a coke bed's, so it is nearly isobaric; tests show that making it
twice as permeable changes the pressure drop and the surface gas profile by < 1e-4.

Cells with χ below ``min_interior_fraction`` are outside the furnace wall and carry
no flow.  The other cells' resistances are divided by χ (their open area).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .ergun import ergun_mass_coefficients

FREEBOARD_POROSITY = 0.99
FREEBOARD_DIAMETER_M = 1.0
FREEBOARD_SHAPE_FACTOR = 1.0
MIN_INTERIOR_FRACTION = 1e-6
#: A burden share below this is treated as free board (grid round-off).
MIN_BURDEN_SHARE = 1e-9
_FRACTION_SLACK = 1e-6


def _array(name, value, shape=None, ndim=None):
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: not a numeric array ({exc})") from None
    if ndim is not None and a.ndim != ndim:
        raise ValueError(f"{name}: expected {ndim} dimension(s), got shape {a.shape}")
    if shape is not None and a.shape != tuple(shape):
        raise ValueError(f"{name}: expected shape {tuple(shape)}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ValueError(f"{name}: non-finite value (NaN or inf) at index {tuple(int(i) for i in bad)}")
    return a


def _where_bad(name, mask, values, rule):
    if np.any(mask):
        idx = tuple(int(i) for i in np.argwhere(mask)[0])
        raise ValueError(f"{name}: {rule}; got {values[idx]!r} at index {idx} "
                         f"({int(mask.sum())} cell(s) violate it)")


def check_edges(r_edges_m, z_edges_m):
    r = _array("r_edges_m", r_edges_m, ndim=1)
    z = _array("z_edges_m", z_edges_m, ndim=1)
    if r.size < 2 or z.size < 2:
        raise ValueError(f"r_edges_m and z_edges_m need at least 2 edges each, got {r.size} and {z.size}")
    if r[0] != 0.0:
        raise ValueError(f"r_edges_m must start at the axis (0.0), got {r[0]!r}")
    if np.any(np.diff(r) <= 0):
        raise ValueError("r_edges_m must be strictly increasing")
    if np.any(np.diff(z) <= 0):
        raise ValueError("z_edges_m must be strictly increasing")
    return r, z


@dataclass
class Medium:
    """Per-cell Ergun components.  Arrays are (Nc, nr, nz) unless noted."""

    frac: np.ndarray          # interior-volume shares, Σ_k = 1 in active cells
    a: np.ndarray             # viscous coefficient (kg/m³/s, = f1)
    b: np.ndarray             # inertial coefficient (1/m, = f2/ρ)
    chi: np.ndarray           # (nr, nz) interior fraction, 0 where inactive
    active: np.ndarray        # (nr, nz) bool: cells that carry flow
    burden_share: np.ndarray  # (nr, nz) β/χ
    multi: np.ndarray         # (nr, nz) bool: more than one component present (informational)
    porosity: np.ndarray      # (nr, nz) cell porosity (for the fluidisation check)


def build_medium(shape, porosity, diameter_m, shape_factor, burden_fraction, interior_fraction,
                 viscosity_pa_s, *, layer_fractions=None, layer_porosity=None, layer_diameter_m=None,
                 layer_shape_factor=None, freeboard_porosity=FREEBOARD_POROSITY,
                 freeboard_diameter_m=FREEBOARD_DIAMETER_M,
                 min_interior_fraction=MIN_INTERIOR_FRACTION) -> Medium:
    """Check the cell fields and build the component stack (see module docstring)."""
    eps = _array("porosity", porosity, shape)
    d = _array("diameter_m", diameter_m, shape)
    phi = _array("shape_factor", shape_factor, shape)
    beta = _array("burden_fraction", burden_fraction, shape)
    chi = _array("interior_fraction", interior_fraction, shape)
    for name, v in (("burden_fraction", beta), ("interior_fraction", chi)):
        _where_bad(name, (v < -_FRACTION_SLACK) | (v > 1 + _FRACTION_SLACK), v, "must lie in [0, 1]")
    _where_bad("burden_fraction", beta > chi + _FRACTION_SLACK, beta,
               "must not exceed interior_fraction (burden outside the wall)")
    if not (0.0 < freeboard_porosity < 1.0):
        raise ValueError(f"freeboard_porosity must lie in (0, 1), got {freeboard_porosity!r}")
    if not (np.isfinite(freeboard_diameter_m) and freeboard_diameter_m > 0):
        raise ValueError(f"freeboard_diameter_m must be > 0, got {freeboard_diameter_m!r}")
    if not (0.0 <= min_interior_fraction < 1.0):
        raise ValueError(f"min_interior_fraction must lie in [0, 1), got {min_interior_fraction!r}")

    chi = np.clip(chi, 0.0, 1.0)
    active = chi >= max(min_interior_fraction, 1e-300)
    chi = np.where(active, chi, 0.0)
    share = np.where(active, np.clip(beta, 0.0, None) / np.where(active, chi, 1.0), 0.0)
    share = np.clip(share, 0.0, 1.0)
    share = np.where(share < MIN_BURDEN_SHARE, 0.0, share)

    # Layer stack.
    stack_given = [x is not None for x in (layer_fractions, layer_porosity, layer_diameter_m, layer_shape_factor)]
    if any(stack_given) and not all(stack_given):
        raise ValueError("layer_fractions, layer_porosity, layer_diameter_m and layer_shape_factor "
                         "must be given together")
    if all(stack_given):
        lam = _array("layer_fractions", layer_fractions, ndim=3)
        if lam.shape[1:] != tuple(shape):
            raise ValueError(f"layer_fractions: expected shape (G, {shape[0]}, {shape[1]}), got {lam.shape}")
        ng = lam.shape[0]
        leps = _array("layer_porosity", layer_porosity, (ng,))
        ld = _array("layer_diameter_m", layer_diameter_m)   # (G,), or (G, nr, nz) for a segregated group
        if ld.shape not in ((ng,), (ng,) + tuple(shape)):
            raise ValueError(f"layer_diameter_m: expected shape ({ng},) or ({ng}, {shape[0]}, {shape[1]}), "
                             f"got {ld.shape}")
        lphi = _array("layer_shape_factor", layer_shape_factor, (ng,))
        _where_bad("layer_porosity", (leps <= 0) | (leps >= 1), leps, "must lie in (0, 1)")
        _where_bad("layer_diameter_m", ld <= 0, ld, "must be > 0")
        _where_bad("layer_shape_factor", (lphi <= 0) | (lphi > 1), lphi, "must lie in (0, 1]")
        _where_bad("layer_fractions", (lam < -_FRACTION_SLACK) | (lam > 1 + _FRACTION_SLACK), lam,
                   "must lie in [0, 1]")
        lam = np.clip(lam, 0.0, 1.0)
        total = lam.sum(axis=0)
        _where_bad("layer_fractions", total > 1 + _FRACTION_SLACK, total,
                   "must sum to at most 1 over the groups (shares of the cell's burden volume)")
        scale = np.where(total > 1.0, 1.0 / np.where(total > 0, total, 1.0), 1.0)
        lam = lam * scale
        own = np.clip(1.0 - lam.sum(axis=0), 0.0, 1.0)
        own = np.where(own < _FRACTION_SLACK, 0.0, own)
    else:
        ng = 0
        lam = np.zeros((0,) + tuple(shape))
        own = np.ones(shape)
        leps = ld = lphi = np.zeros(0)

    # Cell properties are needed (and checked) where the burden uses them.
    uses_own = active & (share > 0) & (own > 0)
    _where_bad("porosity", uses_own & ((eps <= 0) | (eps >= 1)), eps, "must lie in (0, 1) in burden cells")
    _where_bad("diameter_m", uses_own & (d <= 0), d, "must be > 0 in burden cells")
    _where_bad("shape_factor", uses_own & ((phi <= 0) | (phi > 1)), phi, "must lie in (0, 1] in burden cells")

    nc = 2 + ng
    frac = np.zeros((nc,) + tuple(shape))
    a = np.zeros_like(frac)
    b = np.zeros_like(frac)
    frac[0] = np.where(active, 1.0 - share, 0.0)
    a[0], b[0] = ergun_mass_coefficients(freeboard_porosity, freeboard_diameter_m, FREEBOARD_SHAPE_FACTOR,
                                         viscosity_pa_s)
    frac[1] = np.where(uses_own, share * own, 0.0)
    safe_eps = np.where(uses_own, eps, 0.5)
    a[1], b[1] = ergun_mass_coefficients(safe_eps, np.where(uses_own, d, 1.0), np.where(uses_own, phi, 1.0),
                                         viscosity_pa_s)
    for g in range(ng):
        frac[2 + g] = np.where(active, share * lam[g], 0.0)
        a[2 + g], b[2 + g] = ergun_mass_coefficients(leps[g], ld[g], lphi[g], viscosity_pa_s)
    frac = np.where(frac < 1e-12, 0.0, frac)
    tot = frac.sum(axis=0)
    frac = np.where(active, frac / np.where(tot > 0, tot, 1.0), 0.0)
    multi = (frac > 0).sum(axis=0) > 1

    # Porosity per cell for the fluidisation check: the burden's solid-weighted mean.
    if ng:
        with np.errstate(invalid="ignore", divide="ignore"):
            solid = own * (1 - safe_eps) * (uses_own) + np.einsum("g,gnm->nm", 1 - leps, lam)
            vol = own * uses_own + lam.sum(axis=0)
            cell_eps = np.where(vol > 0, 1 - solid / np.where(vol > 0, vol, 1), eps)
    else:
        cell_eps = eps
    return Medium(frac=frac, a=a, b=b, chi=chi, active=active, burden_share=share, multi=multi,
                  porosity=cell_eps)
