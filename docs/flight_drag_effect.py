"""What the drag-free flight costs in accuracy: `model.flight_drag` on and off (docs/physics.md,
"Gas drag on the free flight").

    .venv/bin/python docs/flight_drag_effect.py [--case cases/demo.toml] [--cycles 20]

1. The landing radius's shift (drag on minus off) of the stream's centre line on a flat
   surface at the case's set point, for notches of the case's chute, for its materials and a
   5 mm sinter fine, at the case's gas velocity (from [gas]) and at 2 and 4 m/s, with the drag of
   a sphere and of a lump of the material's shape factor (`model.flight_drag_law`).
2. The case run --cycles cycles with its gas solve, drag off and on (each law): the largest
   difference of the last cycle's stock line and Lo/Lc at the output stations, and of its
   pressure drop and centre flow index.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def landing_shifts(case, velocities=(None, 2.0, 4.0), notches=(4, 7, 10)) -> list[dict]:
    """Rows of (notch, tilt, material, d32, shape factor, gas velocity, drag-free landing r, shift
    of a sphere's, shift of a lump's)."""
    from charging.flight_drag import FlightGas
    from charging.trajectory import stream_lines
    from coupling.model import build_model, flight_gas
    drag_case = dataclasses.replace(case, model=dataclasses.replace(case.model, flight_drag=True))
    model = build_model(case)
    base = flight_gas(drag_case, model.throat, model.materials, model.index)
    ch, ch_r = case.chute, model.throat.radius_m
    mats = [m for m in model.materials if m.kind != "mixed"]
    fine = dataclasses.replace(next(m for m in mats if m.kind == "ore"), name="sinter fine 5 mm", sauter_diameter_m=0.005)
    r = np.linspace(0.0, ch_r, 401)
    z = np.full_like(r, case.furnace.stockline_setpoint_m)
    rows = []
    for notch in notches:
        tilt = ch.notch_angles_deg[notch - 1]
        for mat in mats + [fine]:
            mu_l, mu_b, split = model.charger._frictions(mat)
            args = (ch.length_m, tilt, ch.rpm, mu_l, mu_b, model.charger.feed_speed_m_s, ch.pivot_height_m, 0.0,
                    r, z, ch_r)
            free = stream_lines(*args, friction_split_m=split, which=("centre",))["centre"]
            for w in velocities:
                row = {"notch": notch, "tilt_deg": tilt, "material": mat.name, "d32_mm": 1e3 * mat.sauter_diameter_m,
                       "shape_factor": mat.shape_factor, "r_m": free.r_m, "wall": free.hit_wall}
                for law in ("sphere", "haider_levenspiel"):
                    gas = FlightGas(base.density_kg_m3, base.viscosity_pa_s, base.velocity_m_s if w is None else w, law)
                    land = stream_lines(*args, friction_split_m=split, which=("centre",), drag=gas.on(mat))["centre"]
                    row[f"shift_{law}_m"], row["gas_m_s"] = land.r_m - free.r_m, gas.velocity_m_s
                rows.append(row)
    return rows


def run_pair(case, cycles: int, law: str = "haider_levenspiel") -> dict:
    """The last cycle's figures, drag off and on (by `law`), and their largest differences."""
    from coupling.model import build_model
    from coupling.simulation import Simulation
    out = {}
    for on in (False, True):
        c = dataclasses.replace(case, case=dataclasses.replace(case.case, cycles=cycles),
                                model=dataclasses.replace(case.model, flight_drag=on, flight_drag_law=law))
        sim = Simulation(build_model(c))
        out[on] = sim.run()
    a, b = out[False], out[True]
    za, zb = a["dumps"][-1]["surface"]["z_m"], b["dumps"][-1]["surface"]["z_m"]
    la, lb = a["cycles"][-1]["lo_lc"], b["cycles"][-1]["lo_lc"]
    ca, cb = a["cycles"][-1], b["cycles"][-1]
    return {"stock_line_m": max(abs(x - y) for x, y in zip(za, zb)),
            "lo_lc": max(abs(x - y) for x, y in zip(la, lb) if x is not None and y is not None),
            "pressure_drop_rel": (cb.get("pressure_drop_pa") or 0) / (ca.get("pressure_drop_pa") or 1) - 1,
            "centre_flow_index": (cb.get("centre_flow_index") or 0) - (ca.get("centre_flow_index") or 0),
            "periodic": (a["periodic"]["from_cycle"], b["periodic"]["from_cycle"])}


def main(argv=None) -> int:
    from cases import load_case
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--case", default=str(ROOT / "cases" / "demo.toml"))
    p.add_argument("--cycles", type=int, default=20)
    a = p.parse_args(argv)
    case = load_case(a.case)
    rows = landing_shifts(case)
    print("| notch (tilt) | material (d32 mm, shape factor) | gas m/s | drag-free landing r m | shift, sphere mm "
          "| shift, lump (Haider-Levenspiel) mm |")
    print("|---|---|---|---|---|---|")
    for row in rows:
        print(f"| {row['notch']} ({row['tilt_deg']:g}°) | {row['material']} ({row['d32_mm']:.1f}, "
              f"{row['shape_factor']:g}) | {row['gas_m_s']:.2f} | {row['r_m']:.3f}{' (wall)' if row['wall'] else ''} | "
              f"{1e3 * row['shift_sphere_m']:+.1f} | {1e3 * row['shift_haider_levenspiel_m']:+.1f} |")
    for law in ("sphere", "haider_levenspiel"):
        d = run_pair(case, a.cycles, law)
        print(f"\nafter {a.cycles} cycles, drag ({law}) on against off: stock line {1e3 * d['stock_line_m']:.1f} mm, "
              f"Lo/Lc {d['lo_lc']:.3f}, pressure drop {100 * d['pressure_drop_rel']:+.2f} %, centre flow index "
              f"{d['centre_flow_index']:+.4f}; periodic from cycle {d['periodic'][0]} / {d['periodic'][1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
