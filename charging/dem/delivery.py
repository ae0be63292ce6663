"""Seed 003's delivery scenes: a hopper stream on the rotating, tilting U-chute, a sampling plane.

The scene (seed 003 §3, Fig. 8; case schema ``cases/delivery_schema.py``):

* a constant stream of ṁ = ``charge.rate_t_s`` leaves a vertical spout on the furnace axis,
  ``charge.spout_gap_m`` above the chute's pivot, downwards at ``charge.spout_speed_m_s``
  (``insertion.StreamInsertion``: parcels placed without overlap, mass due ṁ·t), until the
  charge's mass M has been drawn (charge time T = M/ṁ);
* the stream falls onto the U-chute (``chute.UChute``: straight, rock-box or hybrid liner)
  turning at ``chute.rpm`` and tilted along the charging table (``charge_program`` below),
  moved by ``chute.ChuteDriver`` between short run chunks;
* a horizontal plane z = ``delivery.plane_z_m`` under the chute tips
  (``sampling.SamplingPlane``) records every parcel crossing it downwards (x, y of the
  crossing, mass) and removes it; only the parcels in flight and on the chute are alive;
* a vertical throat wall of radius ``delivery.throat_radius_m``, from the plane to 50 m above
  the spout, stops the parcels thrown furthest.

The charging table gives w_k % of the weight at angle α_k (from the vertical; charged from
higher to lower angles).  The angle follows the mass discharged (seed 003 assumption 4: "the
angle is determined solely by the mass of burden remaining in the hopper"): the chute leaves
α_k for α_{k+1} when the discharged mass reaches Σ_{j≤k} w_j·M, and moves at the finite rate
α̇ (assumption 8: 1.5 deg/s), material flowing meanwhile.  So the stream spends

    hold_0 = w_0·T,   hold_k = w_k·T − |α_k − α_{k−1}|/α̇   (k ≥ 1)

at α_k, the move counted to the angle it goes to.  A hold that comes out negative (the move
is longer than the angle's share, D5's 10°) is set to 0 and the deficit is taken from the
next hold (the chute touches the angle and goes on).  Angles with w = 0 are passed through
without a hold.  Σ holds + Σ moves = T whenever the last hold stays ≥ 0.

Results (``symmetry_figures``, sampling.py): the delivered mass per ring and sector,
M[k, s]; the circumferential coefficient of variation per ring CoV_k = std_s M/mean_s M;
its mean over the rings with mass; the offset of the delivered-mass centroid from the axis;
and the mass balance, inserted = delivered + left (parcels still on the chute or in flight
at the end), exact to rounding.
"""

from __future__ import annotations

import math
import time

import numpy as np

from cases.spec import CaseError

from .atomic import fault_point
from .chute import ChuteDriver, TiltProgram, UChute, wall_step_bound_m
from .costs import coarse_grain
from .engine import Engine
from .insertion import SizeClasses, StreamInsertion
from .particles import Particles
from .registry import ContactRegistry, Material, PairModel
from .sampling import SamplingPlane, symmetry_figures
from .timestep import UnsafeTimestepError
from .walls import Cylinder

G = 9.81


# ---- the tilt program of a charging table -----------------------------------------------
def charge_program(angles_deg, weight_percent, charge_time_s: float, tilt_rate_deg_s: float) -> TiltProgram:
    """The TiltProgram of a charging table (module docstring: holds by the mass discharged)."""
    keep = [(float(a), float(w)) for a, w in zip(angles_deg, weight_percent) if w > 0.0]
    if not keep:
        raise ValueError("charging table: no angle with weight > 0")
    tilts, holds = [], []
    debt = 0.0
    for k, (a, w) in enumerate(keep):
        share = w / 100.0 * charge_time_s
        move = 0.0 if k == 0 else abs(a - keep[k - 1][0]) / tilt_rate_deg_s
        h = share - move - debt
        debt = max(0.0, -h)
        tilts.append(a)
        holds.append(max(0.0, h))
    return TiltProgram(tuple(tilts), tuple(holds), tilt_rate_deg_s)


# ---- the scene ------------------------------------------------------------------------------
THROAT_ABOVE_SPOUT_M = 50.0    # the throat wall's top above the spout's (build)


def parcels_of(case):
    """costs.CoarseGraining of the case's size classes (parcels of ℓ·d, same mass fractions)."""
    m = case.material
    return coarse_grain(m.diameters_m, m.mass_fractions, m.coarse_graining_factor)


def wall_step_m(case, radius_m: np.ndarray) -> float:
    """Largest chute motion per run chunk [m] (chute.ChuteDriver's max_wall_step_m), for
    parcels of radii ``radius_m`` (the insertion's classes, as its template).

    The plates are held at a chunk's mid-time position, so at a chunk boundary they jump by
    up to this step, and the jump's normal part is overlap added at once to a parcel lying on
    them.  The bound, checked at load (delivery_schema.delivery_checks), is half the overlap
    the guard allows the smallest parcel, 0.5·run.overlap_guard·r_min.  The default (key 0)
    is 0.04·R_max, the ChuteDriver's 0.1·skin at the engine's default skin 0.4·R_max, capped
    at the bound.  It does not follow ``run.skin_m``: with the skin at 1 m the plates jumped
    0.1 m a chunk, and tata-d1-hybrid stopped at the overlap guard at 2.6 s; with the step
    pinned at 0.00375 m it ran on past 57 s.
    """
    if case.chute.max_wall_step_m:
        return float(case.chute.max_wall_step_m)
    return min(0.1 * (0.4 * float(radius_m.max())), wall_step_bound_m(radius_m, case.run.overlap_guard))


def registry_of(case) -> ContactRegistry:
    """Burden and wall materials; one PairModel ([contact]) for burden–burden and burden–wall
    (seed 003 Table 1 gives the same coefficients for both), with the coarse-graining's
    scaling of the length-carrying parameters (costs.CoarseGraining.registry)."""
    m, w, c = case.material, case.wall, case.contact
    mats = [Material(m.name, m.youngs_modulus_pa, m.poisson_ratio, m.density_kg_m3),
            Material(w.name, w.youngs_modulus_pa, w.poisson_ratio, 0.0)]
    model = PairModel(normal=c.normal, damping=c.damping, tangential=c.tangential, rolling=c.rolling,
                      twisting=c.twisting, twisting_friction=c.twisting_friction,
                      restitution=c.restitution, friction=c.friction, rolling_friction=c.rolling_friction,
                      kn_n_m=c.kn_n_m, kt_n_m=c.kt_n_m, k_roll_n_m=c.k_roll_n_m,
                      gamma_roll_n_s_m=c.gamma_roll_n_s_m, tangential_damping=c.tangential_damping)
    try:
        reg = ContactRegistry(mats, pairs={(m.name, m.name): model, (m.name, w.name): model,
                                           (w.name, w.name): model})
    except ValueError as exc:
        raise CaseError(f"the contact model is refused: {exc}", file=case.path, key="contact", value=None) from None
    return parcels_of(case).registry(reg)


def uchute_of(case) -> UChute:
    ch, w = case.chute, case.wall
    return UChute(ch.length_m, ch.width_m, ch.side_height_m, ch.pivot_z_m, liner=ch.liner,
                  rib_height_m=ch.rib_height_m, rib_spacing_m=ch.rib_spacing_m, rib_fraction=ch.rib_fraction,
                  s_top_m=ch.s_top_m, material=w.name)


def ring_edges_m(case) -> np.ndarray:
    d = case.delivery
    outer = d.ring_outer_m if d.ring_outer_m > 0.0 else d.throat_radius_m
    return np.linspace(0.0, outer, d.rings + 1)


def build(case):
    """(engine, chute, program, insertion, plane, charge time) of a delivery case."""
    cg = parcels_of(case)
    m, ch, q, dl, run = case.material, case.chute, case.charge, case.delivery, case.run
    sizes = SizeClasses(tuple(float(d) for d in cg.parcel_diameter_m), tuple(float(f) for f in cg.mass_fraction))
    chute = uchute_of(case)
    T = q.mass_t / q.rate_t_s
    prog = charge_program(q.angles_deg, q.weight_percent, T, ch.tilt_rate_deg_s)
    az0 = ch.azimuth0_deg
    # the throat wall reaches 50 m above the spout (the furnace top closes it; finite, as the
    # checkpoint's arrays are): ending it at the spout's top let a parcel bouncing at
    # contact.restitution = 1 fly over it, and one landing outside read as 6.5 radii of overlap
    walls = chute.plates(prog.tilts_deg[0], az0, ch.rpm) + [
        Cylinder(dl.throat_radius_m, material=case.wall.name, z_min_m=dl.plane_z_m,
                 z_max_m=ch.pivot_z_m + q.spout_gap_m + q.spout_height_m + THROAT_ABOVE_SPOUT_M)]
    try:
        eng = Engine(Particles.empty(), registry_of(case), walls=walls, dt_s=run.dt_s or None,
                     skin_m=run.skin_m or None, overlap_guard=run.overlap_guard,
                     max_impact_speed_m_s=run.max_impact_speed_m_s,
                     template=StreamInsertion.template(sizes, m.density_kg_m3))
    except UnsafeTimestepError as exc:
        raise CaseError(str(exc), file=case.path, key="run.dt_s", value=run.dt_s) from None
    seed = np.random.SeedSequence([case.scene.seed, 0x003])
    ins = StreamInsertion(eng, (0.0, 0.0, ch.pivot_z_m + q.spout_gap_m), q.spout_radius_m, q.spout_height_m,
                          q.rate_t_s, sizes, m.density_kg_m3, q.spout_speed_m_s, material=0,
                          seed=np.random.default_rng(seed))
    return eng, chute, prog, ins, SamplingPlane(dl.plane_z_m), T


def run_delivery(case, progress=None, checkpoint_dir=None, resume: bool = False,
                 max_wall_min: float | None = None, stop_at_s: float | None = None) -> dict:
    """Run the scene (module docstring); the records, the figures and the mass balance.

    ``checkpoint_dir``: write a restart checkpoint there every ``delivery.checkpoint_every_min``
    minutes of wall time (delivery_restart.py); ``resume``: continue from its newest one;
    ``max_wall_min`` (or ``stop_at_s`` simulated seconds): stop at a checkpoint once past it,
    or on a stop request (charging.stop_request: SIGTERM, Ctrl-C) at the next chunk (raises
    delivery_restart.DeliveryStopped)."""
    from .. import stop_request
    from . import delivery_restart as rs
    from . import threads as dem_threads

    t_wall, t_cpu = time.perf_counter(), time.process_time()
    eng, chute, prog, ins, plane, T = build(case)
    q, dl, ch = case.charge, case.delivery, case.chute
    state = dict(next_ins=0.0, next_chk=0.0, last_cross=0.0, peak=0, backlog=0, phase="stream", t_stream=None,
                 resumed_at_s=[])
    spent = dict(wall_s=0.0, cpu_s=0.0)
    t0_driver = 0.0
    if resume:
        cp = rs.latest(checkpoint_dir)
        if cp is None:
            raise rs.CheckpointError(f"{checkpoint_dir}: no checkpoint to resume from")
        eng, state, spent, t0_driver = rs.restore(cp, case, eng, ins, plane,
                                                  StreamInsertion.template(ins.sizes, ins.density, ins.material))
        state["resumed_at_s"] = state.get("resumed_at_s", []) + [eng.time_s]
    drv = ChuteDriver(eng, chute, prog, ch.rpm, azimuth0_deg=ch.azimuth0_deg, first_wall=0,
                      max_wall_step_m=wall_step_m(case, 0.5 * np.asarray(ins.sizes.diameters_m, float)))
    drv.t0_s = t0_driver
    last_report = [0.0]
    every_s = 60.0 * dl.checkpoint_every_min
    last_ckpt = [time.perf_counter()]

    def callback(d):
        t = eng.time_s
        if t >= state["next_ins"] and ins.inserted_kg + 1e-9 < 1000.0 * q.mass_t:
            rep = ins.insert(min(t, T))
            state["backlog"] = max(state["backlog"], rep.backlog)
            state["next_ins"] = t + q.insert_every_s
        if t >= state["next_chk"]:
            if plane.check(eng):
                state["last_cross"] = t
            state["next_chk"] = t + dl.check_every_s
            state["peak"] = max(state["peak"], len(eng.particles))
            if progress is not None and time.perf_counter() - last_report[0] > 1.0:
                last_report[0] = time.perf_counter()
                progress(dict(time_s=t, charge_s=T, alive=len(eng.particles), inserted_kg=ins.inserted_kg,
                              delivered_kg=plane.delivered_mass_kg()))

    def between_chunks():
        """A checkpoint on the schedule, and the stop at the limits or on request (after a checkpoint)."""
        if checkpoint_dir is None:
            return
        fault_point("delivery_chunk")
        now = time.perf_counter()
        stop = ((max_wall_min is not None and now - t_wall >= 60.0 * max_wall_min)
                or (stop_at_s is not None and eng.time_s >= stop_at_s) or stop_request.requested())
        if stop or (every_s > 0.0 and now - last_ckpt[0] >= every_s):
            sp = dict(wall_s=spent["wall_s"] + now - t_wall, cpu_s=spent["cpu_s"] + time.process_time() - t_cpu)
            path = rs.save(checkpoint_dir, case, eng, ins, plane, dict(state), sp, drv.t0_s)
            last_ckpt[0] = time.perf_counter()
            if stop:
                raise rs.DeliveryStopped(path, eng.time_s)

    # the stream: until the whole charge is drawn (T), and placed (a backlog waits)
    step_s = max(q.insert_every_s, dl.check_every_s)
    if state["phase"] == "stream":
        while eng.time_s < T - 0.5 * eng.dt_s or (ins.backlog_k and eng.time_s < T + 5.0):
            drv.advance(min(step_s, max(T - eng.time_s, eng.dt_s)), callback)
            between_chunks()
        ins.insert(T)                      # the last parcels due at the end of the charge time
        state["phase"], state["t_stream"] = "drain", eng.time_s
    t_stream = state["t_stream"]
    # the drain: until nothing crosses for 2 s (parcels resting in the rock boxes stay), or drain_s
    while eng.time_s < t_stream + dl.drain_s - 0.5 * eng.dt_s and len(eng.particles):
        drv.advance(min(0.1, t_stream + dl.drain_s - eng.time_s), callback)
        if eng.time_s - max(state["last_cross"], t_stream) > 2.0:
            break
        between_chunks()
    plane.check(eng)
    rec = plane.records()
    p = eng.particles
    left = float(p.mass_kg.sum()) if len(p) else 0.0
    edges = ring_edges_m(case)
    fig = symmetry_figures(rec["x_m"], rec["y_m"], rec["mass_kg"], edges, dl.sectors)
    return dict(records=rec, figures=fig, ring_edges_m=edges, inserted_kg=ins.inserted_kg,
                delivered_kg=plane.delivered_mass_kg(), left_kg=left, left_particles=len(p),
                inserted_particles=int(eng.next_pid), delivered_particles=len(rec["mass_kg"]),
                peak_alive=state["peak"], max_backlog=state["backlog"], charge_time_s=T, stream_end_s=t_stream,
                resumed_at_s=list(state["resumed_at_s"]), threads=dem_threads.count(),
                simulated_s=eng.time_s, steps=eng.steps_done, dt_s=eng.dt_s, rebuilds=eng.rebuilds,
                max_overlap_ratio=float(eng.peak_overlap[0]), program=prog,
                wall_s=spent["wall_s"] + time.perf_counter() - t_wall, cpu_s=spent["cpu_s"] + time.process_time() - t_cpu)


# ---- the reference: the profile model's trajectory to the plane -------------------------------
def trajectory_radius_m(case, tilt_deg: float, friction: float, feed_speed_m_s: float | None = None) -> float:
    """Radius at which the profile model's centre stream line (trajectory.chute_exit, then the
    free-flight parabola of trajectory.landing_point) crosses the plane z = delivery.plane_z_m.

    The feed is the spout stream's speed where it meets the chute near the pivot, the fall
    from the middle of the insertion cylinder to the pivot height:
    v = sqrt(v_spout² + 2·g·(spout_gap + spout_height/2))."""
    from ..trajectory import chute_exit, landing_point

    ch, q, dl = case.chute, case.charge, case.delivery
    if feed_speed_m_s is None:
        feed_speed_m_s = math.sqrt(q.spout_speed_m_s**2 + 2.0 * G * (q.spout_gap_m + 0.5 * q.spout_height_m))
    ex = chute_exit(ch.length_m, tilt_deg, ch.rpm, friction, feed_speed_m_s, ch.pivot_z_m)
    r = np.array([0.0, dl.throat_radius_m])
    land = landing_point(ex, r, np.full(2, dl.plane_z_m), dl.throat_radius_m)
    return float(land.r_m)


# ---- summary ------------------------------------------------------------------------------------
def counting_cov(x_m, y_m, mass_kg, r_edges_m) -> tuple[np.ndarray, np.ndarray]:
    """Per ring: parcels, Σm, Σm² (for the CoV a perfectly uniform delivery of the same parcels shows).

    If each parcel of a ring fell into one of S sectors at random, the sector masses would
    have mean Σm/S and variance Σm²·(1/S)(1 − 1/S), so

        CoV_counting = sqrt((S − 1)·Σm²) / Σm      (= sqrt((S − 1)/N) for N equal parcels)

    A ring whose measured CoV is not well above this is as uniform as its number of parcels
    can show (the price of coarse-graining: fewer, heavier parcels)."""
    r = np.hypot(np.asarray(x_m, float), np.asarray(y_m, float))
    m = np.asarray(mass_kg, float)
    k = np.searchsorted(np.asarray(r_edges_m, float), r, side="right") - 1
    nr = len(r_edges_m) - 1
    ok = (k >= 0) & (k < nr)
    n = np.bincount(k[ok], minlength=nr)
    s1 = np.bincount(k[ok], weights=m[ok], minlength=nr)
    s2 = np.bincount(k[ok], weights=m[ok] ** 2, minlength=nr)
    return n, s1, s2


def _finite_list(a) -> list:
    return [None if not math.isfinite(float(x)) else float(x) for x in np.asarray(a, float).ravel()]


def delivery_summary(case, res: dict) -> dict:
    from .lab import _case_record

    fig, rec = res["figures"], res["records"]
    edges = res["ring_edges_m"]
    m = rec["mass_kg"]
    r = np.hypot(rec["x_m"], rec["y_m"])
    tot = float(m.sum())
    cg = parcels_of(case)
    bal = res["inserted_kg"] - res["delivered_kg"] - res["left_kg"]
    prog = res["program"]
    n_ring, s1, s2 = counting_cov(rec["x_m"], rec["y_m"], m, edges)
    S = case.delivery.sectors
    with np.errstate(invalid="ignore", divide="ignore"):
        cov_count = np.where(s1 > 0.0, np.sqrt((S - 1) * s2) / np.where(s1 > 0.0, s1, 1.0), np.nan)
    has = np.isfinite(cov_count)
    return {
        "scene": "delivery", "name": case.scene.name, "seed": case.scene.seed, "case_file": case.path,
        "delivery": {
            "ring_radii_m": _finite_list(0.5 * (edges[1:] + edges[:-1])),
            "ring_edges_m": _finite_list(edges),
            "sectors": case.delivery.sectors,
            "ring_cov": _finite_list(fig["ring_cov"]),
            "ring_mass_kg": _finite_list(fig["ring_mass_kg"]),
            "mean_cov": fig["mean_cov"],
            "mass_weighted_cov": fig["mass_weighted_cov"],
            "ring_parcels": [int(v) for v in n_ring],
            "ring_cov_counting": _finite_list(cov_count),
            "mean_cov_counting": float(cov_count[has].mean()) if has.any() else None,
            "centroid_offset_m": fig["centroid_offset_m"],
            "area_cov": fig["area_cov"],
            "area_cov_radial": fig["area_cov_radial"],
            "area_cov_circumferential": fig["area_cov_circumferential"],
            "mean_radius_m": float(np.dot(m, r) / tot) if tot > 0 else None,
            "plane_z_m": case.delivery.plane_z_m,
            "mass_outside_rings_kg": tot - float(fig["map_kg"].sum()),
        },
        "mass": {"inserted_kg": res["inserted_kg"], "delivered_kg": res["delivered_kg"], "left_kg": res["left_kg"],
                 "balance_rel_error": abs(bal) / max(res["inserted_kg"], 1e-300),
                 "charge_kg": 1000.0 * case.charge.mass_t},
        "particles": {"inserted": res["inserted_particles"], "delivered": res["delivered_particles"],
                      "left": res["left_particles"], "peak_alive": res["peak_alive"],
                      "max_insertion_backlog": res["max_backlog"]},
        "coarse_graining": {"factor": cg.factor, "number_factor": cg.number_factor,
                            "full_size_diameters_m": _finite_list(cg.diameter_m),
                            "parcel_diameters_m": _finite_list(cg.parcel_diameter_m),
                            "mass_fractions": _finite_list(cg.mass_fraction)},
        "program": {"tilts_deg": list(prog.tilts_deg), "hold_s": [float(h) for h in prog.hold_s],
                    "duration_s": prog.duration_s(), "charge_time_s": res["charge_time_s"]},
        "dt_s": res["dt_s"], "steps": res["steps"], "rebuilds": res["rebuilds"], "simulated_time_s": res["simulated_s"],
        "max_overlap_ratio": res["max_overlap_ratio"],
        "stream_end_s": res["stream_end_s"], "wall_s": res["wall_s"], "cpu_s": res["cpu_s"],
        "resumed_at_s": res.get("resumed_at_s", []), "threads": res.get("threads", 1), "case": _case_record(case),
    }


# ---- outputs ----------------------------------------------------------------------------------
def xy_map(records: dict, radius_m: float, cell_m: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
    """Delivered mass per unit area [kg/m²] on a square grid of ``cell_m`` over ±radius (rows: y;
    0.2 m: a cell holds about as much as a ring × sector bin of the map, ~0.1–0.5 m²/36)."""
    n = int(math.ceil(2.0 * radius_m / cell_m))
    edges = np.linspace(-radius_m, radius_m, n + 1)
    h, _, _ = np.histogram2d(records["y_m"], records["x_m"], bins=[edges, edges], weights=records["mass_kg"])
    return h / (edges[1] - edges[0]) ** 2, edges


def write_outputs(folder, case, res: dict, summary: dict) -> None:
    """delivery.h5 (map, rings, records, seed, units) and delivery_map.png into ``folder``."""
    import h5py

    from pathlib import Path

    folder = Path(folder)
    rec, fig = res["records"], res["figures"]
    dmap, edges = xy_map(rec, case.delivery.throat_radius_m)
    with h5py.File(folder / "delivery.h5", "w") as f:
        f.attrs["seed"] = case.scene.seed
        f.attrs["case_text"] = case.text
        f.attrs["scene"] = case.scene.name

        def put(name, data, units):
            ds = f.create_dataset(name, data=np.asarray(data))
            ds.attrs["units"] = units

        put("map/ring_sector_mass_kg", fig["map_kg"], "kg")
        put("map/ring_edges_m", res["ring_edges_m"], "m")
        put("map/sector_edges_deg", np.linspace(0.0, 360.0, case.delivery.sectors + 1), "deg")
        put("map/ring_cov", fig["ring_cov"], "1")
        put("map/xy_mass_per_area_kg_m2", dmap, "kg/m2")
        put("map/xy_edges_m", edges, "m")
        for k, u in (("time_s", "s"), ("x_m", "m"), ("y_m", "m"), ("velocity_m_s", "m/s"), ("mass_kg", "kg"),
                     ("pid", "1")):
            put(f"records/{k}", rec[k], u)
    plot_map(folder / "delivery_map.png", dmap, edges, case, summary)


def plot_map(path, dmap, edges, case, summary, ax=None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    own = ax is None
    if own:
        fig, ax = plt.subplots(figsize=(5.0, 4.4), dpi=120)
    R = case.delivery.throat_radius_m
    top = float(np.percentile(dmap[dmap > 0], 99.0)) if np.any(dmap > 0) else 1.0   # one heavy parcel saturates
    im = ax.pcolormesh(edges, edges, dmap, cmap="viridis", vmin=0.0, vmax=top, shading="flat")
    t = np.linspace(0.0, 2.0 * math.pi, 361)
    ax.plot(R * np.cos(t), R * np.sin(t), color="0.5", lw=0.6)
    ax.set_aspect("equal")
    d = summary["delivery"]
    ax.set_title(f"{case.scene.name} (seed {case.scene.seed})\nmean ring CoV {d['mean_cov']:.2f}, "
                 f"centroid offset {d['centroid_offset_m']:.2f} m",
                 fontsize=8)
    ax.set_xlabel("x [m]", fontsize=7)
    ax.set_ylabel("y [m]", fontsize=7)
    ax.tick_params(labelsize=6)
    if own:
        fig.colorbar(im, ax=ax, label="delivered mass [kg/m²]")
        fig.tight_layout()
        fig.savefig(path)
        plt.close(fig)
