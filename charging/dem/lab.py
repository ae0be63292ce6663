"""Lab scenes run from case files (``cases/lab/*.toml``, schema ``cases.lab_schema``).

``pile`` — angle of repose by column collapse, a scene LAMMPS reproduces step for step
(benchmarks/peers/pile.in, benchmarks/pile_peer.py):

* Base: a hexagonal layer of frozen spheres (spacing = one diameter d, centres at z = d/2)
  within r ≤ base_radius_m, on a floor plane z = 0.  Frozen spheres are not integrated;
  their contacts with mobile spheres use m* = m_i·m_j/(m_i + m_j) and R* = R_i·R_j/(R_i + R_j),
  as LAMMPS computes them for a group left out of ``fix nve/sphere`` (no ``fix freeze``).
* Column: ``particles`` spheres on a simple-cubic lattice (spacing a) inside r ≤ R_c − d/2
  − (a − d)/2, from z = 2d up, a random choice of the lowest ⌈N/(1 − v)⌉ sites
  (v = 0.2 vacancies, as bench.in), each offset by U(−j, j) per axis (j = jitter_m); one
  seeded generator (numpy SeedSequence(seed)) draws both.
* Stage 1, ``settle_steps``: the column falls and settles inside the cylinder R_c (a wall
  from the top of the base, z ≥ d, up; LAMMPS ``fix wall/gran ... zcylinder`` on the mobile
  group only, which no mobile sphere can tell apart: none is below z = d while it stands).  Stage 2, ``collapse_steps``: the cylinder is
  removed at once (LAMMPS ``unfix``) and the column collapses into a heap on the base.
* The angle of repose is measured from the final positions of the mobile spheres by
  ``repose.repose_angle`` (median of sector maxima per radial bin, line through the middle
  half of the flank), the heap height counted from the foot level (1 + sqrt(2/3))·d, the
  top of one sphere resting on the base: spheres that rolled off the heap make a monolayer
  there, which must not enter the flank of a small heap.

``delivery`` — seed 003's delivery plane under the rotating, tilting chute: run by
``delivery.py`` (its docstring), written here like the others (summary.json, delivery.h5,
delivery_map.png).

``bed`` — bench.in's prep stage (``scenes.py`` builds the same scene for the throughput
benchmark): a jittered, 20 %-vacancy simple-cubic lattice collapsing into a cylinder with a
floor under a global viscous damping, then free steps.  Reports contacts per particle, the
bed height and the kinetic energy.

Every scene writes ``summary.json`` (the seed, the parameters, the results, the wall time),
``final_positions.npz`` and a PNG into a hidden folder beside the output folder and renames
it into place at the end, so an output folder is either complete or absent.
"""

from __future__ import annotations

import json
import math
import os
import secrets
import shutil
import time
from pathlib import Path

import numpy as np

from cases.lab_schema import BedCase, PileCase
from cases.spec import CaseError

from .engine import Engine
from .particles import Particles
from .registry import ContactRegistry, Material, PairModel
from .repose import plot_profile, repose_angle
from .timestep import UnsafeTimestepError, rayleigh_time_s
from .walls import Cylinder, Plane

VACANCY = 0.2  # fraction of empty lattice sites in the start (bench.in's 20,000 of ~25,000)


# ---- model from the case ------------------------------------------------------------------
def registry_of(case) -> ContactRegistry:
    m, c = case.material, case.contact
    mat = Material(m.name, m.youngs_modulus_pa, m.poisson_ratio, m.density_kg_m3)
    model = PairModel(normal=c.normal, damping=c.damping, tangential=c.tangential, rolling=c.rolling,
                      twisting=c.twisting, twisting_friction=c.twisting_friction,
                      restitution=c.restitution, friction=c.friction, rolling_friction=c.rolling_friction,
                      kn_n_m=c.kn_n_m, kt_n_m=c.kt_n_m, k_roll_n_m=c.k_roll_n_m,
                      gamma_roll_n_s_m=c.gamma_roll_n_s_m, tangential_damping=c.tangential_damping)
    try:
        return ContactRegistry([mat], default=model)
    except ValueError as exc:
        raise CaseError(f"the contact model is refused: {exc}", file=case.path, key="contact", value=None) from None


def _engine(case, parts: Particles, walls, **kw) -> Engine:
    """An Engine of the case; an unsafe run.dt_s is a CaseError naming the key and the safe value."""
    try:
        return Engine(parts, registry_of(case), walls, dt_s=dt_of(case), gravity_m_s2=(0.0, 0.0, -9.81),
                      skin_m=case.run.skin_m or None, overlap_guard=case.run.overlap_guard,
                      max_impact_speed_m_s=case.run.max_impact_speed_m_s, **kw)
    except UnsafeTimestepError as exc:
        raise CaseError(str(exc), file=case.path, key="run.dt_s", value=case.run.dt_s) from None


def dt_of(case) -> float:
    """Δt of the case: run.dt_s, or T_Rayleigh/10 (bench.in's choice) when it is 0."""
    if case.run.dt_s > 0.0:
        return case.run.dt_s
    m = case.material
    return rayleigh_time_s(0.5 * m.diameter_m, m.density_kg_m3, m.youngs_modulus_pa, m.poisson_ratio) / 10.0


def lattice_sites(spacing_m: float, radius_m: float, z_min_m: float, z_max_m: float) -> np.ndarray:
    """Simple-cubic sites (i·a, j·a, k·a), k ≥ 1, with x² + y² ≤ radius², z_min ≤ z ≤ z_max, ordered as
    numpy's meshgrid (x, y, z) 'ij' ravels them (the order of scenes.peer_lattice)."""
    a = spacing_m
    k = np.arange(-int(radius_m / a) - 1, int(radius_m / a) + 2)
    kz = np.arange(1, int(z_max_m / a) + 1)
    x, y, z = np.meshgrid(k * a, k * a, kz * a, indexing="ij")
    x, y, z = x.ravel(), y.ravel(), z.ravel()
    inside = (x * x + y * y <= radius_m**2) & (z >= z_min_m) & (z <= z_max_m)
    return np.column_stack([x[inside], y[inside], z[inside]])


def _pick(sites: np.ndarray, n: int, rng: np.random.Generator, jitter_m: float) -> np.ndarray:
    pick = np.sort(rng.choice(len(sites), size=n, replace=False))
    return sites[pick] + rng.uniform(-jitter_m, jitter_m, (n, 3))


# ---- pile ---------------------------------------------------------------------------------
def base_layer(diameter_m: float, base_radius_m: float) -> np.ndarray:
    """Centres of the frozen base: a hexagonal layer of touching spheres, z = d/2, r ≤ base_radius_m."""
    d = diameter_m
    nrow = int(base_radius_m / (d * math.sqrt(3.0) / 2.0)) + 1
    pts = []
    for j in range(-nrow, nrow + 1):
        y = j * d * math.sqrt(3.0) / 2.0
        off = 0.5 * d if j % 2 else 0.0
        ncol = int(base_radius_m / d) + 2
        x = np.arange(-ncol, ncol + 1) * d + off
        keep = x * x + y * y <= base_radius_m**2
        pts.append(np.column_stack([x[keep], np.full(keep.sum(), y), np.full(keep.sum(), 0.5 * d)]))
    return np.concatenate(pts)


def pile_start(case: PileCase) -> tuple[np.ndarray, np.ndarray]:
    """(column start positions [N, 3], base centres [B, 3]) of the pile scene (see the module doc)."""
    p, d = case.pile, case.material.diameter_m
    a = p.lattice_spacing_m
    r_sites = p.column_radius_m - 0.5 * d - 0.5 * (a - d)
    need = int(math.ceil(p.particles / (1.0 - VACANCY)))
    per_layer = len(lattice_sites(a, r_sites, 0.0, a))
    if per_layer == 0:
        raise CaseError("holds no lattice site: widen the column or use a smaller lattice spacing",
                        file=case.path, key="pile.column_radius_m", value=p.column_radius_m)
    layers = need // per_layer + 2
    z0 = 2.0 * d
    sites = lattice_sites(a, r_sites, z0, z0 + (layers + 1) * a)
    order = np.lexsort((sites[:, 1], sites[:, 0], sites[:, 2]))   # by z, then x, then y
    sites = sites[order[:need]]
    rng = np.random.default_rng(np.random.SeedSequence(case.scene.seed))
    return _pick(sites, p.particles, rng, p.jitter_m), base_layer(d, p.base_radius_m)


def pile_engine(case: PileCase, column_m: np.ndarray, base_m: np.ndarray) -> Engine:
    """The engine of the pile scene: column (pids 0..N−1) then frozen base, floor and cylinder."""
    m, p = case.material, case.pile
    n, nb = len(column_m), len(base_m)
    parts = Particles.create(np.concatenate([column_m, base_m]), 0.5 * m.diameter_m, m.density_kg_m3,
                             frozen=np.concatenate([np.zeros(n, np.uint8), np.ones(nb, np.uint8)]))
    walls = [Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), material=m.name),
             Cylinder(p.column_radius_m, material=m.name, z_min_m=m.diameter_m)]
    return _engine(case, parts, walls)


def remove_cylinder(eng: Engine, case: PileCase) -> None:
    """Stage 2: the cylinder (wall 1) is taken away (moved below everything: no contact)."""
    eng.set_wall(1, Cylinder(case.pile.column_radius_m, material=case.material.name, z_min_m=-2.0, z_max_m=-1.0))


def foot_level_m(diameter_m: float) -> float:
    """Surface height of a single sphere resting in a hollow of the hexagonal base:
    z = d/2 (base centres) + sqrt(2/3)·d (the hollow: centres at the apex of a regular
    tetrahedron of edge d) + d/2 = (1 + sqrt(2/3))·d ≈ 1.816·d.  The lowest surface a bin
    of the deposit can have, hence the level from which the heap height is counted."""
    return (1.0 + math.sqrt(2.0 / 3.0)) * diameter_m


def measure_pile(case: PileCase, column_final_m: np.ndarray) -> dict:
    """repose.repose_angle of the mobile spheres with the case's measurement keys, the heap
    height counted from the foot level (``foot_level_m``)."""
    p, d = case.pile, case.material.diameter_m
    return repose_angle(column_final_m, 0.5 * d, base_z_m=foot_level_m(d), bin_width_m=p.bin_width_m,
                        sectors=p.sectors, flank_low=p.flank_low, flank_high=p.flank_high)


def run_pile(case: PileCase, progress=None, chunk: int = 1000) -> dict:
    """Both stages with our engine; the measurement, final positions and timings."""
    column, base = pile_start(case)
    n = len(column)
    t0 = time.perf_counter()
    eng = pile_engine(case, column, base)
    p = case.pile
    for stage, steps in (("settle", p.settle_steps), ("collapse", p.collapse_steps)):
        if stage == "collapse":
            remove_cylinder(eng, case)
        for k in range(0, steps, chunk):
            eng.run(min(chunk, steps - k))
            if progress:
                progress(stage, eng)
    wall = time.perf_counter() - t0
    pos = eng.particles.by_pid("position_m")[:n]
    kt, kr = eng.particles.kinetic_energy_j()
    meas = measure_pile(case, pos)
    return {"measure": meas, "position_m": pos, "base_m": base, "wall_s": wall, "dt_s": eng.dt_s,
            "steps": eng.steps_done, "time_s": eng.time_s, "kinetic_energy_j": kt + kr,
            "particles": n, "base_particles": len(base), "contacts": eng.contacts()}


# ---- bed ----------------------------------------------------------------------------------
def bed_start(case: BedCase) -> np.ndarray:
    b = case.bed
    sites = lattice_sites(b.lattice_spacing_m, b.lattice_radius_m, b.lattice_z_min_m, b.lattice_z_max_m)
    if b.particles > len(sites):
        raise CaseError(f"must be at most the {len(sites)} sites of the start lattice", file=case.path,
                        key="bed.particles", value=b.particles)
    rng = np.random.default_rng(np.random.SeedSequence(case.scene.seed))
    return _pick(sites, b.particles, rng, b.jitter_m)


def bed_engine(case: BedCase, position_m: np.ndarray) -> Engine:
    m, b = case.material, case.bed
    parts = Particles.create(position_m, 0.5 * m.diameter_m, m.density_kg_m3)
    walls = [Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), material=m.name), Cylinder(b.cylinder_radius_m, material=m.name)]
    eng = _engine(case, parts, walls, viscous_kg_s=b.viscous_kg_s)
    # the damping −c·v is integrated explicitly: each half kick scales v by 1 − c·Δt/(2m), which
    # flips its sign for c·Δt/m > 2 and blew the bed apart at c = 1000 kg/s (c·Δt/m = 32.7)
    ratio = b.viscous_kg_s * eng.dt_s / (m.density_kg_m3 * math.pi / 6.0 * m.diameter_m**3)
    if ratio >= 1.0:
        raise CaseError(f"gives c·Δt/m = {ratio:.3g} for Δt = {eng.dt_s:.3g} s and the spheres' mass: the "
                        "explicit damping is unstable; it must stay below 1", file=case.path,
                        key="bed.viscous_kg_s", value=b.viscous_kg_s)
    return eng


def run_bed(case: BedCase, progress=None, chunk: int = 500) -> dict:
    b = case.bed
    pos0 = bed_start(case)
    t0 = time.perf_counter()
    eng = bed_engine(case, pos0)
    for stage, steps in (("damped", b.damped_steps), ("free", b.free_steps)):
        if stage == "free":
            eng.viscous_kg_s = 0.0
        for k in range(0, steps, chunk):
            eng.run(min(chunk, steps - k))
            if progress:
                progress(stage, eng)
    wall = time.perf_counter() - t0
    pos = eng.particles.by_pid("position_m")
    kt, kr = eng.particles.kinetic_energy_j()
    n = len(pos)
    return {"position_m": pos, "wall_s": wall, "dt_s": eng.dt_s, "steps": eng.steps_done, "time_s": eng.time_s,
            "kinetic_energy_j": kt + kr, "particles": n, "contacts_per_particle": 2.0 * eng.contacts() / n,
            "list_entries_per_particle": len(eng.nlist.partner) / n,
            "bed_height_m": float(np.quantile(pos[:, 2], 0.99) + 0.5 * case.material.diameter_m)}


# ---- outputs ------------------------------------------------------------------------------
def _case_record(case) -> dict:
    import dataclasses

    d = dataclasses.asdict(case)
    d.pop("text", None)
    return d


#: a heap counts as at rest when its kinetic energy is below this share of N·m·g·d (the column's
#: spheres each lifted by a diameter): cases/lab/pile.toml ends at 7·10⁻⁴ of it, the suite's
#: 700-sphere pile at 0.033 (a few spheres of its monolayer still rolling), the pile at
#: ρ = 100 kg/m³ (Δt 5× smaller, so its fixed steps simulate 0.19 s) at 0.40, its column
#: still collapsing at a "51°"
REST_ENERGY_SHARE = 0.1
# the narrowest sector (its arc at the flank's innermost bin, in sphere diameters) the surface
# profile reads right: measured on cases/lab/pile.toml's final heap, the angle stays within
# 24.3-25.2 deg from 1 to 16 sectors (arcs of 47 to 2.9 diameters), is 26.1 at 32 (1.7), 22.1 at
# 128 (0.47) and 15.7 at 360 (0.1)
MIN_SECTOR_ARC_D = 2.0


def pile_warnings(case: PileCase, res: dict) -> list[str]:
    """Why a pile's angle of repose is missing (fewer than 3 radial bins on its flank), biased
    (sectors narrower than MIN_SECTOR_ARC_D diameters where the flank begins), or not yet the
    heap's at rest (kinetic energy above REST_ENERGY_SHARE of N·m·g·d): the step counts are
    fixed, so a smaller Δt (a stiffer or lighter material) simulates less time."""
    m, p, mat = res["measure"], case.pile, case.material
    d = mat.diameter_m
    scale_j = res["particles"] * mat.density_kg_m3 * math.pi / 6.0 * d**3 * 9.81 * d
    share = res["kinetic_energy_j"] / scale_j
    when = (f"after {res['time_s']:.3g} s simulated ({p.settle_steps} + {p.collapse_steps} steps of "
            f"Δt = {res['dt_s']:.3g} s)")
    out = []
    if not math.isfinite(m["angle_deg"]):
        out.append(f"no angle of repose: fewer than 3 radial bins of {p.bin_width_m:g} m lie on the heap's flank "
                   f"(between {p.flank_low:g} and {p.flank_high:g} of its height, {m['heap_height_m']:.3g} m) {when}; "
                   "a column that has not collapsed needs more pile.collapse_steps, a flat heap narrower bins "
                   "or a wider flank")
    else:
        r_in = float(m["r_m"][m["flank"]].min())
        arc_d = 2.0 * math.pi * r_in / p.sectors / d
        if arc_d < MIN_SECTOR_ARC_D:
            most = max(1, int(2.0 * math.pi * r_in / (MIN_SECTOR_ARC_D * d)))
            out.append(f"pile.sectors = {p.sectors} is too many for this heap: at the flank's innermost bin (r = "
                       f"{r_in:.3g} m) a sector is {arc_d:.2g} sphere diameters wide, and in a sector narrower than "
                       f"{MIN_SECTOR_ARC_D:g} the highest sphere may lie under the surface, which biases the angle "
                       f"(cases/lab/pile.toml's heap: 24.3-25.2 deg with 1-16 sectors, 22.1 with 128, 15.7 with 360); "
                       f"use at most {most} sectors, or start the flank further out (a lower pile.flank_high)")
    if share > REST_ENERGY_SHARE:
        out.append(f"the heap is not at rest {when}: its kinetic energy, {res['kinetic_energy_j']:.3g} J, is "
                   f"{share:.2g} of N·m·g·d (at rest: below {REST_ENERGY_SHARE:g}); its angle is not the angle "
                   "of repose: more pile.collapse_steps")
    return out


def pile_summary(case: PileCase, res: dict) -> dict:
    m = res["measure"]
    return {"scene": "pile", "name": case.scene.name, "seed": case.scene.seed, "case_file": case.path,
            "warnings": pile_warnings(case, res),
            "angle_of_repose_deg": m["angle_deg"], "heap_height_m": m["heap_height_m"],
            "fit": {"slope": m["fit_slope"], "intercept_m": m["fit_intercept_m"], "rms_m": m["rms_m"],
                    "bins": int(m["flank"].sum())},
            "method": "repose.repose_angle: median over sectors of the highest sphere top per radial bin; "
                      "least-squares line through the bins between flank_low and flank_high of the heap height",
            "particles": res["particles"], "base_particles": res["base_particles"], "dt_s": res["dt_s"],
            "steps": res["steps"], "simulated_time_s": res["time_s"], "final_kinetic_energy_j": res["kinetic_energy_j"],
            "wall_s": res["wall_s"], "profile": {"r_m": _finite(m["r_m"]), "h_m": _finite(m["h_m"])},
            "case": _case_record(case)}


def bed_summary(case: BedCase, res: dict) -> dict:
    return {"scene": "bed", "name": case.scene.name, "seed": case.scene.seed, "case_file": case.path,
            "particles": res["particles"], "contacts_per_particle": res["contacts_per_particle"],
            "list_entries_per_particle": res["list_entries_per_particle"], "bed_height_m": res["bed_height_m"],
            "dt_s": res["dt_s"], "steps": res["steps"], "simulated_time_s": res["time_s"],
            "final_kinetic_energy_j": res["kinetic_energy_j"], "wall_s": res["wall_s"], "case": _case_record(case)}


def _no_nan(x):
    """NaN (an angle that could not be fitted) as JSON null."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _no_nan(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_no_nan(v) for v in x]
    return x


def _finite(a) -> list:
    return [None if not math.isfinite(float(x)) else float(x) for x in a]


def _plot_bed(path: Path, pos: np.ndarray, case: BedCase) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = case.material.diameter_m
    r_cyl = case.bed.cylinder_radius_m
    edges = np.arange(0.0, pos[:, 2].max() + d, d)
    cnt, _ = np.histogram(pos[:, 2], edges)
    phi = cnt * (math.pi / 6.0) * d**3 / (math.pi * r_cyl**2 * d)   # solid fraction per slab of one diameter
    fig, ax = plt.subplots(figsize=(4.5, 4.0), dpi=120)
    ax.plot(phi, 0.5 * (edges[1:] + edges[:-1]), "-o", ms=2)
    ax.set_xlabel("solid fraction (centres per slab of one diameter)")
    ax.set_ylabel("z [m]")
    ax.set_title(f"{case.scene.name}: {len(pos)} spheres, seed {case.scene.seed}", fontsize=9)
    ax.axvline(0.0, color="0.6", lw=0.6)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def checkpoint_dir(out: Path) -> Path:
    """Where a delivery scene writing into ``out`` keeps its restart checkpoints: a hidden
    sibling of ``out`` (``out`` itself only ever holds a finished scene's outputs)."""
    out = Path(out)
    return out.with_name(f".{out.name}.checkpoints")


def build_lab(case) -> Engine:
    """The scene's engine as a run builds it, before its first step (`bfsim check`): the
    refusals that wait for the engine come here, an unsafe run.dt_s, a bed damping its step
    cannot hold, a bed with more particles than its lattice has sites."""
    if case.scene.kind == "delivery":
        from .delivery import build
        return build(case)[0]
    if isinstance(case, PileCase):
        return pile_engine(case, *pile_start(case))
    return bed_engine(case, bed_start(case))


def run_lab_case(case, out: Path, replace: bool = False, progress=None, resume: bool = False,
                 max_wall_min: float | None = None) -> dict:
    """Run a loaded lab case and put its outputs into ``out`` atomically; returns the summary.

    The files are written into a hidden sibling folder which is renamed onto ``out`` at the
    end (``out`` must be absent or empty unless ``replace``).  A delivery scene also writes
    restart checkpoints into ``checkpoint_dir(out)`` (removed once the outputs are in place),
    continues from the newest with ``resume``, and stops at one after ``max_wall_min``
    (delivery_restart.DeliveryStopped).
    """
    out = Path(out)
    if case.scene.kind == "delivery":
        from .delivery import delivery_summary, run_delivery, write_outputs
        res = run_delivery(case, progress=progress, checkpoint_dir=checkpoint_dir(out), resume=resume,
                           max_wall_min=max_wall_min)
        summary = delivery_summary(case, res)
    elif isinstance(case, PileCase):
        res = run_pile(case, progress=progress)
        summary = pile_summary(case, res)
    else:
        res = run_bed(case, progress=progress)
        summary = bed_summary(case, res)
    from . import threads as dem_threads
    summary.setdefault("threads", dem_threads.count())   # provenance: the results do not depend on it
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp{secrets.token_hex(4)}")
    tmp.mkdir()
    try:
        (tmp / "summary.json").write_text(json.dumps(_no_nan(summary), indent=1, allow_nan=False) + "\n")
        if summary["scene"] == "delivery":
            write_outputs(tmp, case, res, summary)
        elif isinstance(case, PileCase):
            np.savez(tmp / "final_positions.npz", position_m=res["position_m"], seed=case.scene.seed)
            plot_profile(tmp / "heap_profile.png", {"bfsim": res["measure"]},
                         title=f"{case.scene.name}: {res['particles']} spheres, seed {case.scene.seed}, "
                               f"angle of repose {res['measure']['angle_deg']:.2f}°")
        else:
            np.savez(tmp / "final_positions.npz", position_m=res["position_m"], seed=case.scene.seed)
            _plot_bed(tmp / "bed_profile.png", res["position_m"], case)
        (tmp / "case.toml").write_text(case.text)
        if out.exists():
            if replace:
                shutil.rmtree(out)
            else:
                out.rmdir()   # empty (the caller refused a non-empty one)
        os.rename(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if summary["scene"] == "delivery":
        shutil.rmtree(checkpoint_dir(out), ignore_errors=True)
    return summary
