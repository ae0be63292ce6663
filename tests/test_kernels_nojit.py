"""The fast path's numba kernels against plain-numpy references, jitted and with NUMBA_DISABLE_JIT=1
(and the DEM's gas-drag kernel, charging/dem/gas_drag.py, with the JIT off)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import brentq

from charging.geometry import Throat, xi_weights
from charging.pile_kernel import crest_height, new_stock_line, pile_volume

from .conftest import ROOT


def pile_volume_reference(h, z_old, slope, w, top, throat: Throat) -> float:
    z_new = np.maximum(z_old, np.minimum(h - slope, top))
    return float(w @ (throat.zeta(z_new) - throat.zeta(z_old)))


@pytest.mark.parametrize("cot", [0.0, 0.2])
def test_pile_kernel_matches_numpy(cot):
    rng = np.random.default_rng(7)
    t = Throat(radius_m=5.0, top_m=1.0, throat_bottom_m=-1.0, domain_bottom_m=-9.0, cot_shaft=cot)
    xi = np.linspace(0, 1, 41)
    w = xi_weights(xi)
    z_old = -1.5 + 0.4 * rng.standard_normal(41)  # partly below the throat bottom
    r = xi * t.radius_m
    slope = np.where(r <= 3.0, 0.7 * (3.0 - r), 0.55 * (r - 3.0))
    args = (z_old, slope, w, t.top_m, t.throat_bottom_m, t.radius_m, t.cot_shaft)
    for h in np.linspace(-3, 4, 29):
        assert pile_volume(h, *args) == pytest.approx(pile_volume_reference(h, z_old, slope, w, t.top_m, t),
                                                      rel=1e-13, abs=1e-15)
    target = 0.3 * pile_volume(4.0, *args)
    h = crest_height(*args, target, float(z_old.min()), 4.0)
    ref = brentq(lambda q: pile_volume_reference(q, z_old, slope, w, t.top_m, t) - target, z_old.min(), 4.0,
                 xtol=1e-15)
    assert h == pytest.approx(ref, abs=1e-12)
    np.testing.assert_array_equal(new_stock_line(h, z_old, slope, t.top_m),
                                  np.maximum(z_old, np.minimum(h - slope, t.top_m)))


SCRIPT = """
import json, numpy as np
from charging.pile_kernel import crest_height, pile_volume
from coupling.overlap import column_integrals
rng = np.random.default_rng(1)
z_old = rng.uniform(-2, -1, 21); slope = np.abs(np.linspace(-1, 1, 21)); w = np.full(21, 0.02)
h = crest_height(z_old, slope, w, 1.0, -3.0, 5.0, 0.1, 0.01, -2.0, 3.0)
rp = np.sort(rng.uniform(0, 2, 9)); rp[0] = 0; rp[-1] = 2; zp = rng.uniform(-1, 1, 9)
G = column_integrals(rp, zp, np.linspace(0, 2, 5), np.linspace(-1, 1, 6))
from charging.segregation_kernel import ring_shift_kernel
xi = np.linspace(0, 1, 21); hh = np.maximum(1 - np.abs(xi - 0.6) / 0.3, 0)
S = ring_shift_kernel(xi, 4 * xi, 2.4, hh, 0.5, np.array([0.006, 0.01, 0.014, 0.02]), np.array([0.1, 0.4, 0.4, 0.1]), 32)
import math
from charging.dem.gas_drag import drag_acceleration, drag_table
D = []
for phi in (None, 0.6):
    t = drag_table(1, {0: (2.0, phi)}, 2.1, 2.2e-5, 1.5)
    for v in ((0.0, 0.0, 0.0), (3.0, -1.0, -7.0), (1e-4, 0.0, 2e-4)):
        D.append(drag_acceleration(*v, 0.03, 1050.0 * 4 / 3 * math.pi * 0.03**3, tuple(t[0]), 0.0, 0.0, -9.81))
print(json.dumps({"h": h, "v": pile_volume(h, z_old, slope, w, 1.0, -3.0, 5.0, 0.1), "G": G.tolist(),
                  "S": S.tolist(), "D": D}))
"""


def test_kernels_agree_with_jit_disabled():
    """The same kernels run as plain Python (the coverage configuration) give the same numbers."""
    out = {}
    for flag in ("0", "1"):
        env = dict(os.environ, NUMBA_DISABLE_JIT=flag, PYTHONPATH=str(ROOT))
        res = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, cwd=ROOT,
                             timeout=120)
        assert res.returncode == 0, res.stderr
        out[flag] = json.loads(res.stdout)
    assert out["0"]["h"] == pytest.approx(out["1"]["h"], abs=1e-14)
    assert out["0"]["v"] == pytest.approx(out["1"]["v"], rel=1e-13)
    np.testing.assert_allclose(out["0"]["G"], out["1"]["G"], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(out["0"]["S"], out["1"]["S"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(out["0"]["D"], out["1"]["D"], rtol=1e-13, atol=1e-16)   # the DEM's gas drag
