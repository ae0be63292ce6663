"""Twisting resistance torques, switching on the registry's twisting code.

Convention as in contact_rolling: n from i to j; ω_rel = ω_i − ω_j; its normal part
ω_n = (ω_rel·n)·n is the twisting rate (spin of i against j about the contact normal).

* ``constant_torque``: a couple of fixed size against the twisting rate,

      T_i = −μ_tw·R̄·F_ne·ω̂_n,    T_j = −T_i,    R̄ = (R_i + R_j)/2  (R̄ = R_i on a wall),

  the twisting limit of Yade's ``Law2_ScGeom6D_CohFrictPhys_CohesionMoment``
  (|M_tw| ≤ η_twist·R̄·F_n), with seed 003 Table 1's "twisting coefficient" as μ_tw.  It
  is regularised as the constant rolling torque is, |T| ≤ I_red·|ω_n|/Δt
  (I_red = [1/I_i + 1/I_j]⁻¹), the torque that stops the relative twist within one step,
  so that a contact at rest does not chatter.  History-free: no twisting spring, so Table
  1's twisting "dampening" (a damping ratio needs a spring) is not mapped.

The torque is a couple along n: T_i + T_j = 0 and it has no moment arm, so angular
momentum is conserved, and its power T_i·ω_i + T_j·ω_j = −|T|·|ω_n| ≤ 0 (dissipative).
"""

from __future__ import annotations

import math

from ._jit import jit_inline as jit
from .registry import TWIST_CONSTANT


@jit
def twisting_constant(m, inertia_i, inertia_j, nx, ny, nz, wx, wy, wz, dt_s):
    """T_i (×3) of a constant twisting couple of size m against ω_n; T_j = −T_i.  Branch-free."""
    wn = wx * nx + wy * ny + wz * nz
    lim = abs(wn) / (dt_s * (1.0 / inertia_i + 1.0 / inertia_j)) if dt_s > 0.0 else math.inf  # I_red·|ω_n|/Δt
    s = -min(m, lim) * math.copysign(1.0, wn) if wn != 0.0 else 0.0
    return s * nx, s * ny, s * nz


@jit
def twisting_torque(code, mu_tw, fne_n, ri_m, rj_m, inertia_i, inertia_j, nx, ny, nz, wx, wy, wz, dt_s):
    """T_i (×3) [N·m]; T_j = −T_i.  (wx, wy, wz) = ω_i − ω_j; I_j = inf and r_j = r_i for a wall."""
    if code == TWIST_CONSTANT:
        return twisting_constant(mu_tw * 0.5 * (ri_m + rj_m) * fne_n, inertia_i, inertia_j, nx, ny, nz,
                                 wx, wy, wz, dt_s)
    return 0.0, 0.0, 0.0
