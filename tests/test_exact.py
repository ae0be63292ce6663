"""charging/exact.py: BLAS-free products against numpy's own, and their bits under other BLAS kernels."""

import os
import subprocess
import sys

import numpy as np
import pytest

from charging import exact


def test_the_products_are_numpys_to_rounding():
    rng = np.random.default_rng(3)
    a, b, m, v = rng.normal(size=201), rng.normal(size=201), rng.normal(size=(30, 201)), rng.normal(size=3)
    rows = rng.normal(size=(7, 3))
    assert exact.dot(a, b) == pytest.approx(float(a @ b), rel=1e-13)
    assert exact.norm(a) == pytest.approx(float(np.linalg.norm(a)), rel=1e-15)
    np.testing.assert_allclose(exact.rows_dot(rows, v), rows @ v, rtol=1e-14)
    np.testing.assert_allclose(exact.weighted_sum(m, b), m @ b, rtol=1e-12, atol=1e-13)
    assert isinstance(exact.weighted_sum(a, b), float) and exact.weighted_sum(a, b) == exact.dot(a, b)
    assert exact.dot([3.0, 4.0], [3.0, 4.0]) == 25.0 and exact.norm((0.0, 3.0, 4.0)) == 5.0
    assert exact.rows_dot(np.zeros((0, 3)), v).shape == (0,)


def test_their_bits_do_not_follow_the_blas_kernel():
    code = ("import numpy as np\nfrom charging import exact\nrng = np.random.default_rng(1)\n"
            "a, m = rng.random(201), rng.random((30, 201))\n"
            "print(repr(exact.dot(a, a)), exact.weighted_sum(m, a).tobytes().hex())\n")
    out = set()
    for kernel in ("", "Nehalem", "Sandybridge", "Prescott"):
        res = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, OPENBLAS_CORETYPE=kernel),
                             capture_output=True, text=True, check=True)
        out.add(res.stdout)
    assert len(out) == 1, out
