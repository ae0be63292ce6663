"""Small builders shared by the tests."""

import os
import subprocess
import sys

import numpy as np

from cases import loads_case
from charging.burden import Burden, LayerInfo
from charging.geometry import Throat
from charging.setup import material_table

from .conftest import DEMO, ROOT, no_gas


def demo_case(gas: bool = False, **replace_text):
    text = DEMO.read_text() if gas else no_gas(DEMO.read_text())
    for old, new in replace_text.items():
        assert old in text
        text = text.replace(old, new, 1)
    return loads_case(text, str(DEMO))


def flare_throat(shaft_deg: float = 75.0) -> Throat:
    c = 1.0 / np.tan(np.radians(shaft_deg))
    return Throat(radius_m=5.0, top_m=1.0, throat_bottom_m=-2.0, domain_bottom_m=-20.0, cot_shaft=c)


def layered_burden(throat: Throat, n: int = 101, tops=None) -> Burden:
    case = demo_case()
    mats, _ = material_table(case)
    xi = np.linspace(0.0, 1.0, n)
    b = Burden(throat, mats, xi, np.full(n, throat.domain_bottom_m))
    if tops is None:
        r = xi * throat.radius_m
        base = -1.5 + 0.3 * np.sin(3 * r / throat.radius_m)
        tops = [base - 3.0, base - 2.2 + 0.1 * xi, base - 1.0, base - 0.4 * xi, base + 0.3 * np.cos(2 * xi)]
    for k, t in enumerate(tops):
        b.add_layer(np.asarray(t, float), LayerInfo(k % 2, k + 1, 1, 1))
    return b


def pappus_volume(throat: Throat, xi, z_low, z_high, sub: int = 40) -> float:
    """Volume of revolution of the region between two surfaces, from a dense polygon in (r, z).

    Independent of the zeta quadrature: surfaces are densified (linear in zeta between
    nodes, as the model defines them), mapped to physical (r, z), closed along the wall
    and the axis, and revolved with Pappus' theorem (2π ∬ r dA by the polygon moment).
    """
    def dense(z):
        q = throat.zeta(z)
        xs = np.concatenate([np.linspace(xi[i], xi[i + 1], sub, endpoint=False) for i in range(len(xi) - 1)] + [[1.0]])
        zz = throat.z_of_zeta(np.interp(xs, xi, q))
        return xs * throat.wall_radius(zz), zz

    ru, zu = dense(z_high)
    rl, zl = dense(z_low)
    # close along the wall, through its corner at the throat bottom when the layer spans it
    corner_r, corner_z = [], []
    if zl[-1] < throat.throat_bottom_m < zu[-1]:
        corner_r, corner_z = [throat.radius_m], [throat.throat_bottom_m]
    r = np.concatenate([ru, corner_r, rl[::-1]])
    z = np.concatenate([zu, corner_z, zl[::-1]])
    r1, z1 = np.roll(r, -1), np.roll(z, -1)
    cross = r * z1 - r1 * z
    return abs(2.0 * np.pi * np.sum((r + r1) * cross) / 6.0)


def figures(summary: dict) -> dict:
    """A summary without its wall-clock times (which differ between runs) and its thread count
    (provenance: the figures do not depend on it)."""
    import json
    s = json.loads(json.dumps(summary))
    for d in s["dumps"]:
        d.pop("wall_s")
        d.get("dem", {}).pop("wall_s", None)
    for c in s["cycles"]:
        c.pop("wall_s")
    s.pop("case_file")
    s.pop("threads", None)
    return s


def run_text(tmp_path, name: str, text: str, resume: bool = False) -> dict:
    """bfsim run of case ``text``, written to tmp_path/name.toml, into tmp_path/name: the summary."""
    from coupling import cli
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return cli.run_case(loads_case(text, str(path)), tmp_path / name, resume=resume, quiet=True)


def dem_support(text: str, path: str) -> dict:
    """The frozen support the DEM builds on the bed a case starts from (the engine built, not
    run): the bed's relief, the support's materials, and per parcel its radius r, its top and
    the bed's surface there; ``rings_follow`` says whether the support's top lies within one
    support diameter of the surface in each ring from the axis to r = 0.9 m (a flat support at
    the bottom of demo-dem-quick's spun-up V would lie 0.4 m under its outer rings)."""
    from coupling.model import build_model
    from coupling.simulation import Simulation
    sim = Simulation(build_model(loads_case(text, path)))
    charger, burden = sim.model.charger, sim.state.burden
    charger._start(burden)
    p = charger.engine.particles
    r = np.hypot(p.position_m[:, 0], p.position_m[:, 1])
    top = p.position_m[:, 2] + p.radius_m
    surf = np.interp(r, burden.radii(burden.surface()), burden.surface())
    rings = [(r >= lo) & (r < hi) for lo, hi in ((0.0, 0.2), (0.2, 0.4), (0.4, 0.6), (0.6, 0.9))]
    return {"relief_m": float(np.ptp(burden.surface())), "materials": {sim.model.materials[m].name
                                                                      for m in charger.case_material},
            "r": r, "top": top, "surface": surf, "state": sim.state,
            "rings_follow": all(ring.any() and np.min(surf[ring] - top[ring]) < charger.support_diameter_m
                                for ring in rings)}


def bfsim(args, env_extra=None):
    """`bfsim ARGS` in a subprocess (the scipy solvers, no fault point), its CompletedProcess."""
    env = dict(os.environ, FIPY_SOLVERS="scipy", PYTHONPATH=str(ROOT))
    env.pop("BFSIM_KILL_AT", None)
    env.update(env_extra or {})
    return subprocess.run([sys.executable, "-m", "coupling.cli", *args], capture_output=True, text=True, env=env,
                          cwd=ROOT, timeout=600)
