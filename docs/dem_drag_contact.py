"""Where does the DEM's drag move a dump: in the flight, or on the heap?  (docs/physics.md,
"On the DEM path".)

    .venv/bin/python docs/dem_drag_contact.py BASE_RUN ON_CASE --dump K --out DIR
    .venv/bin/python docs/dem_drag_contact.py BASE_RUN ON_CASE --dump K --out DIR --only nudged
    .venv/bin/python docs/dem_drag_contact.py --report DIR [DIR ...] [--json F.json] [--figure F.png]

A run of the first form recharges dump K of the DEM run in BASE_RUN (made without drag) twice
from that run's checkpoint after dump K−1 (or from the start for K = 1): once with the run's
own case (no drag) and once with ON_CASE (the same case with `model.flight_drag`), so both
charge the same bed, with the same seed, the parcels leaving in the same order.  The second
form recharges it once more without drag, with the dump's first parcel moved 1 µm once it
is in flight: what the chaos of a heap alone does to the same figures.  For every parcel of
the dump it records where it was released (the chute tip's stream), its last state before
its first contact, where its **first contact** began (the first step block of 10 steps,
1.6 ms on demo-dem, after which its contact force is nonzero) and where it came to rest.
DIR/off.npz, DIR/on.npz and DIR/nudged.npz hold them.

The report gives, per size class and for the dump, against the run without drag:

* the shift of the mass-weighted mean radius at the first contact (the flight, and where the
  stream meets a heap that the dump's earlier parcels have built differently), beside the
  flight's own share: the fast path's flight with drag from each parcel's release state to
  the height of its first contact without drag, against the drag-free parabola's;
* the shift at rest, and the median distance between a parcel's two places of rest;
* the mean speed just before the first contact and the radial run-out from there to rest;

whether the recharge without drag, run in blocks and watched, is the base run's dump to the
bit, and the DEM's flight of each parcel of the drag run against the fast path's ODE
(charging/flight_drag.flight, DOP853) from its release state to its last state before the
first contact.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

BLOCK_STEPS = 10
NUDGE_M = 1e-6


class ContactLog:
    """Wraps an engine's `run`: runs it in blocks of BLOCK_STEPS and notes, per parcel of the
    dump (pid >= the engine's next pid at the start), its state (t, x, y, z, vx, vy, vz) when
    first seen (its release), at the end of the last block after which it touched nothing
    (its last free state) and at the end of the first block after which its contact force is
    nonzero (its first contact), and its radius and mass."""

    def __init__(self, engine, size: int = 1 << 14, nudge_m: float = 0.0):
        self.engine, self.pid0, self.nudge_m = engine, engine.next_pid, nudge_m
        self.release, self.free, self.contact = (np.full((size, 7), np.nan) for _ in range(3))
        self.radius_mass = np.full((size, 2), np.nan)
        self._run = engine.run
        engine.run = self.run

    def run(self, steps: int) -> None:
        left = int(steps)
        while left > 0:
            n = min(BLOCK_STEPS, left)
            self._run(n)
            left -= n
            self._note()

    def _note(self) -> None:
        e = self.engine
        p = e.particles
        sel = np.flatnonzero(p.pid >= self.pid0)
        if len(sel) == 0:
            return
        k = p.pid[sel] - self.pid0
        if k.max() >= len(self.release):
            grow = max(int(k.max()) + 1 - len(self.release), len(self.release))
            for name in ("release", "free", "contact", "radius_mass"):
                a = getattr(self, name)
                setattr(self, name, np.concatenate([a, np.full((grow, a.shape[1]), np.nan)]))
        state = np.column_stack([np.full(len(sel), e.time_s), p.position_m[sel], p.velocity_m_s[sel]])
        new = np.isnan(self.release[k, 0])
        if self.nudge_m and new.any() and np.isnan(self.release[:, 0]).all():   # the dump's first parcel
            p.position_m[sel[np.flatnonzero(new)[0]], 0] += self.nudge_m
        self.release[k[new]] = state[new]
        self.radius_mass[k[new]] = np.column_stack([p.radius_m[sel[new]], p.mass_kg[sel[new]]])
        open_ = np.isnan(self.contact[k, 0])
        touch = (p.force_n[sel] != 0.0).any(axis=1)
        self.contact[k[open_ & touch]] = state[open_ & touch]
        self.free[k[open_ & ~touch]] = state[open_ & ~touch]

    def rows(self, pids: np.ndarray) -> dict:
        k = pids - self.pid0
        return {"release": np.column_stack([self.release[k], self.radius_mass[k]]), "free": self.free[k],
                "contact": self.contact[k]}


def recharge(base: Path, case_text: str, case_path: str, dump_no: int, drag: bool, nudge_m: float = 0.0) -> dict:
    """Charge dump `dump_no` of the run in `base` again with `case_text` (module docstring)."""
    from cases import loads_case
    from coupling.restore import restored_state
    from coupling.model import build_model
    from coupling.simulation import Simulation, fresh_state
    model = build_model(loads_case(case_text, case_path))
    if dump_no == 1:
        state = fresh_state(model)
    else:
        state = restored_state(model, base, base / "checkpoints" / f"dump_{dump_no - 1:05d}.h5")
    ch = model.charger
    if ch.engine is None:
        ch._start(state.burden)
    # a checkpoint restores the engine's drag table of the run it was made by (none): the case's
    ch.engine.drag = ch.engine._checked_drag(ch._drag_table() if drag else None)
    log = ContactLog(ch.engine, nudge_m=nudge_m)
    sim = Simulation(model, [], state)
    sim.step()
    allp = ch.all_particles()
    sel = allp.dump_id == dump_no
    rest = {int(pid): (*pos,) for pid, pos in zip(allp.pid[sel], allp.position_m[sel])}
    pids = np.array(sorted(rest), np.int64)
    cg = {c.dem_material: c.diameter_m / c.true_diameter_m for cl in ch.classes.values() for c in cl}
    law = getattr(getattr(ch, "flight_gas", None), "law", "sphere")
    phi = {c.dem_material: math.nan if law == "sphere" else float(model.materials[mi].shape_factor)
           for mi, cl in ch.classes.items() for c in cl}
    mat = {int(pid): int(m) for pid, m in zip(allp.pid[sel], allp.material[sel])}
    return {"pid": pids, **log.rows(pids),
            "rest_m": np.array([rest[int(k)] for k in pids]),
            "coarse_grain": np.array([cg[mat[int(k)]] for k in pids]),
            "sphericity": np.array([phi[mat[int(k)]] for k in pids]),
            "drag_table": ch.engine.drag, "dt_s": ch.engine.dt_s}


def _run_pair(args) -> None:
    import h5py
    base = Path(args.base)
    with h5py.File(base / "run.h5", "r") as f:
        off_text = str(f.attrs["case_text"])
    if args.off_case:      # a variant of the base run's case (its bed is still the base run's)
        off_text = Path(args.off_case).read_text()
    on_text = Path(args.on_case).read_text()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    which = args.only or ["off", "on"]
    for name in which:
        res = recharge(base, on_text if name == "on" else off_text, args.on_case if name == "on"
                       else args.off_case or str(base / "case.toml"), args.dump, name == "on",
                       NUDGE_M if name == "nudged" else 0.0)
        np.savez(out / f"{name}.npz", **res, dump=args.dump, base=str(base), case_text=on_text if name == "on"
                 else off_text)
        print(f"{out / name}.npz: {len(res['pid'])} parcels, {np.isfinite(res['contact'][:, 0]).sum()} with a contact")


def _radius(xyz: np.ndarray) -> np.ndarray:
    return np.hypot(xyz[:, 0], xyz[:, 1])


def _drag_of(run: dict, i: int, row):
    from charging.dem.gas_drag import C_MU, C_RHO_G, C_W
    from charging.flight_drag import FlightDrag
    rad, mass = run["release"][i, 7], run["release"][i, 8]
    phi = float(run["sphericity"][i])
    return FlightDrag(2.0 * rad / run["coarse_grain"][i], mass / (4.0 / 3.0 * math.pi * rad**3), row[C_RHO_G],
                      row[C_MU], row[C_W], None if math.isnan(phi) else phi)


def _released(run: dict, i: int) -> tuple[float, float, float, float, float]:
    """Parcel i's release state as the fast path's flight takes it: (r0, z0, v_r, v_t, v_z)."""
    _t0, x, y, z, vx, vy, vz = run["release"][i, :7]
    r0 = math.hypot(x, y)
    return r0, z, (x * vx + y * vy) / r0, (x * vy - y * vx) / r0, vz


def _ode_radius(run: dict, i: int, drag, t_s: float) -> float:
    """The radius of parcel i at t_s after its release state, by the fast path's ODE."""
    from charging.flight_drag import flight
    r0, z, ur, ut, vz = _released(run, i)
    st = flight(r0, z, ur, ut, vz, drag, z - 50.0, 1e3).state(t_s)
    return math.hypot(st[0], st[1])


def flight_shift_m(off: dict, on: dict, i: int) -> float:
    """What the flight alone does to parcel i: the radius where the fast path's drag flight from
    its release state (off's) falls through the height of its first contact in `off`, less the
    radius where the drag-free parabola does."""
    from charging.flight_drag import flight
    r0, z, ur, ut, vz = _released(off, i)
    z_c = off["contact"][i, 3]
    t_free = (vz + math.sqrt(vz * vz + 2.0 * 9.81 * (z - z_c))) / 9.81
    fl = flight(r0, z, ur, ut, vz, _drag_of(on, i, _row(on)), z_c, 1e3)
    st = fl.state(fl.t_end)
    return math.hypot(st[0], st[1]) - math.hypot(r0 + ur * t_free, ut * t_free)


def _row(run: dict):
    from charging.dem.gas_drag import C_ON
    return run["drag_table"][run["drag_table"][:, C_ON] == 1.0][0]    # the gas is every row's


def ode_check(on: dict) -> dict:
    """The drag run's radius at each parcel's last state before its first contact against the fast
    path's DOP853 flight from the parcel's release state to that time (module docstring)."""
    rel, free, row = on["release"], on["free"], _row(on)
    errs = []
    for i in range(len(rel)):
        if np.isfinite(free[i, 0]) and np.isfinite(rel[i, 0]) and free[i, 0] > rel[i, 0]:
            r = _ode_radius(on, i, _drag_of(on, i, row), t_s=free[i, 0] - rel[i, 0])
            errs.append(r - math.hypot(free[i, 1], free[i, 2]))
    errs = np.abs(errs)
    return {"parcels": len(errs), "max_abs_mm": 1e3 * float(errs.max()), "median_abs_mm": 1e3 * float(np.median(errs))}


def shifts(off: dict, other: dict, flight_m: np.ndarray | None = None) -> list[dict]:
    """Per size class and for the dump: the shift (other − off) of the mass-weighted mean radius at the
    first contact (of the parcels released at the same time in both) and at rest, the median
    distance between a parcel's two places of rest, and in each run the mean speed just before the
    first contact and the mean radial run-out from it to rest (all means weighted by mass); with
    `flight_m` (per parcel, `flight_shift_m`), its mean over the parcels of the first contact's."""
    assert np.array_equal(off["pid"], other["pid"])
    mass = off["release"][:, 8]
    d_mm = np.round(2e3 * off["release"][:, 7] / off["coarse_grain"], 6)
    same_all = (np.isfinite(off["contact"][:, 0]) & np.isfinite(other["contact"][:, 0])
                & (np.abs(off["release"][:, 0] - other["release"][:, 0]) < 1e-12))
    rows = []
    for cls in [*np.unique(d_mm[np.isfinite(d_mm)]), "all"]:
        sel = np.isfinite(d_mm) if cls == "all" else d_mm == cls
        same = sel & same_all
        row = {"class_mm": cls if cls == "all" else float(cls), "parcels": int(sel.sum()),
               "same_release": int(same.sum())}
        w = mass[same]
        row["contact_r_off_m"] = float(np.average(_radius(off["contact"][same, 1:4]), weights=w))
        row["contact_shift_mm"] = 1e3 * float(np.average(
            _radius(other["contact"][same, 1:4]) - _radius(off["contact"][same, 1:4]), weights=w))
        if flight_m is not None:
            row["flight_shift_mm"] = 1e3 * float(np.average(flight_m[same], weights=w))
        r_off = np.average(_radius(off["rest_m"][sel]), weights=mass[sel])
        row["rest_r_off_m"] = float(r_off)
        row["rest_shift_mm"] = 1e3 * float(np.average(_radius(other["rest_m"][sel]), weights=mass[sel]) - r_off)
        for name, run in (("off", off), ("other", other)):   # speed just before the first contact; the run-out after it
            ok = sel & np.isfinite(run["free"][:, 0])
            row[f"impact_speed_{name}_m_s"] = float(np.average(np.linalg.norm(run["free"][ok, 4:7], axis=1),
                                                               weights=mass[ok]))
            row[f"runout_{name}_m"] = float(np.average(_radius(run["rest_m"][sel]) - _radius(run["contact"][sel, 1:4]),
                                                       weights=mass[sel]))
        moved = np.linalg.norm(other["rest_m"][sel] - off["rest_m"][sel], axis=1)
        row["rest_moved_median_mm"] = 1e3 * float(np.median(moved))
        rows.append(row)
    return rows


def base_rest(base: Path, dump_no: int) -> tuple[np.ndarray, np.ndarray]:
    """(pid, position) of dump `dump_no`'s parcels in the base run's checkpoint after that dump
    (restored as `bfsim run --resume` does: the engine's and the bank's), by pid."""
    from coupling.restore import restored_run
    model, _state = restored_run(base, base / "checkpoints" / f"dump_{dump_no:05d}.h5")
    p = model.charger.all_particles()
    sel = np.flatnonzero(p.dump_id == dump_no)
    sel = sel[np.argsort(p.pid[sel])]
    return p.pid[sel], p.position_m[sel]


def report(folder: Path) -> dict:
    runs = {n: dict(np.load(folder / f"{n}.npz", allow_pickle=False)) for n in ("off", "on", "nudged")
            if (folder / f"{n}.npz").exists()}
    off = runs["off"]
    import tomllib
    case = tomllib.loads(str(off["case_text"]))
    dumps = case["program"]["dumps"]
    out = {"folder": str(folder), "dump": int(off["dump"]), "seed": case["case"]["seed"],
           "material": dumps[(int(off["dump"]) - 1) % len(dumps)]["material"],
           "coarse_grain": float(np.median(off["coarse_grain"])), "gas_m_s": None}
    # the recharge without drag, run in blocks and watched, against the base run's own dump
    pid, pos = base_rest(Path(str(off["base"])), int(off["dump"]))
    out["off_is_base_run"] = bool(np.array_equal(pid, off["pid"]) and np.array_equal(pos, off["rest_m"]))
    if "on" in runs:
        out["gas_m_s"] = float(_row(runs["on"])[-1])
        on = runs["on"]
        assert np.array_equal(off["pid"], on["pid"])
        ok = np.isfinite(off["contact"][:, 0]) & np.isfinite(off["release"][:, 0])
        flight_m = np.array([flight_shift_m(off, on, i) if ok[i] else np.nan for i in range(len(ok))])
        out["on"] = shifts(off, on, flight_m)
        out["ode_check_on"] = ode_check(runs["on"])
    if "nudged" in runs:
        out["nudged"] = shifts(off, runs["nudged"])
    return out


def figure(results: list[dict], path: Path) -> None:
    """Left: per run folder, the dump's shift of the mean radius at the first contact and at rest,
    with drag (on − off) and with the nudge (nudged − off).  Right: per size class, the radial
    run-out from the first contact to rest without and with drag, each folder's."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1.4, 1]})
    labels, seen = [], set()
    coarsest = {}
    for res in results:
        coarsest[res["material"]] = max(coarsest.get(res["material"], 0.0), res["coarse_grain"])
    for j, res in enumerate(results):
        labels.append(f"{res['material']}\n{res['coarse_grain']:g}×, seed {res['seed']}" +
                      (f"\n{res['gas_m_s']:.2g} m/s" if res["gas_m_s"] is not None else ""))
        for dx, key, what, colour in ((-0.3, "on", "contact", "tab:blue"), (-0.1, "on", "rest", "tab:orange"),
                                      (0.1, "nudged", "contact", "tab:green"), (0.3, "nudged", "rest", "tab:red")):
            if key in res:
                v = next(r for r in res[key] if r["class_mm"] == "all")[f"{what}_shift_mm"]
                label = (f"{'drag' if key == 'on' else 'nudge 1 µm'}: at {'first contact' if what == 'contact' else 'rest'}"
                         if (key, what) not in seen else None)
                seen.add((key, what))
                ax.bar(j + dx, v, 0.18, color=colour, label=label)
        if "on" in res:
            rows = [r for r in res["on"] if r["class_mm"] != "all"]
            cls = [r["class_mm"] for r in rows]
            finer = res["coarse_grain"] < coarsest[res["material"]]   # a run at a finer coarse-graining
            tag = f" ({res['coarse_grain']:g}×)" if finer else ""
            for key, style, colour, name in (
                    ("runout_off_m", "^-" if finer else "o-", "0.4", "no drag" + tag),
                    ("runout_other_m", "^:" if finer else "s--",
                     "tab:orange" if res["gas_m_s"] < 2.0 else "tab:purple", f"drag, {res['gas_m_s']:.2g} m/s" + tag)):
                bx.plot(cls, [-r[key] for r in rows], style, color=colour, lw=0.8,
                        label=name if name not in seen else None)
                seen.add(name)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xticks(range(len(results)), labels, fontsize=7)
    ax.set_ylabel("shift of the dump's mean radius [mm]")
    ax.legend(fontsize=7, ncol=2)
    bx.set_xlabel("size class (true diameter) [mm]; each material's run")
    bx.set_ylabel("inward run-out, first contact to rest [m]")
    bx.legend(fontsize=7)
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=120)
    tmp.replace(path)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("base", nargs="?")
    p.add_argument("on_case", nargs="?")
    p.add_argument("--dump", type=int, default=2)
    p.add_argument("--out")
    p.add_argument("--only", action="append", choices=("off", "on", "nudged"))
    p.add_argument("--off-case", help="the case of the runs without drag (default: the base run's own)")
    p.add_argument("--report", nargs="+")
    p.add_argument("--json")
    p.add_argument("--figure")
    args = p.parse_args(argv)
    if args.report:
        from concurrent.futures import ProcessPoolExecutor
        with ProcessPoolExecutor(max_workers=min(len(args.report), os.cpu_count() or 1)) as pool:
            res = list(pool.map(report, [Path(f) for f in args.report]))
        print(json.dumps(res, indent=1))
        if args.json:
            Path(args.json).write_text(json.dumps(res, indent=1) + "\n")
        if args.figure:
            figure(res, Path(args.figure))
        return 0
    _run_pair(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
