"""The parcels' surface of a finished DEM run again, with the support's axis spheres held.

    .venv/bin/python docs/resurface.py RUN_DIR
    .venv/bin/python docs/resurface.py RUN_DIR --axis   # the parcels at the axis, per dump

For a run made before 2026-12-15 20:00, when the support's spheres on the axis counted in
the surface estimate (charging/dem_support.py: in the innermost ring's polar cells, narrower
than a parcel, a deep axis sphere stood for the surface there).  The script restores every
dump's checkpoint (`checkpoints/dump_*.h5`, as `bfsim run --resume` does), holds the axis
spheres as the code now does, takes the surface as the run did (the parcels' estimate, never
below the previous dump's surface, `DemCharger.surface`) and prints it beside the run's
summary.json.  No DEM step is taken; the parcels are the run's.  Only for a batch scene
(no descent between dumps, as mio-1to3): the surface before a dump is taken as the
previous dump's; a run with descent is refused.
"""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def resurface(run_dir: Path) -> list[dict]:
    from coupling.restore import restored_run

    summary = json.loads((run_dir / "summary.json").read_text())
    if any(d.get("wait_s", 0.0) > 0.0 for d in summary["dumps"][1:]):
        raise ValueError(f"{run_dir}: the burden descended between dumps; this script takes the surface before a "
                         "dump as the previous dump's, which holds only for a batch scene (mio-1to3)")
    out, previous = [], None
    for k, cp in enumerate(sorted((run_dir / "checkpoints").glob("dump_*.h5"))):
        model, state = restored_run(run_dir, cp)
        ch = model.charger
        p = ch.all_particles()
        on_axis = (p.dump_id == 0) & (np.hypot(p.position_m[:, 0], p.position_m[:, 1]) < 1e-9)
        ch.support[p.pid[on_axis]] = True
        burden = state.burden
        if previous is None:                     # the surface before this dump, as held now
            previous = model.new_burden().surface()
        burden.surface = lambda z=previous: z
        z = ch.surface(burden)
        ran = summary["dumps"][k]["surface"]
        out.append({"dump": k + 1, "radii_m": [round(float(r), 3) for r in ran["radii_m"]],
                    "z_m_as_run": [round(float(v), 3) for v in ran["z_m"]],
                    "z_m_axis_held": [round(float(v), 3) for v in np.interp(ran["radii_m"], burden.radii(z), z)]})
        previous = z
    return out


def axis_parcels(run_dir: Path, r_max_m: float = 0.066) -> list[dict]:
    """Per dump checkpoint: the charged parcels whose centres lie within ``r_max_m`` of the axis
    (the innermost ring of the surface estimate), highest first, and the highest top of the
    support's spheres there (`--axis`: is the surface at the axis a charged parcel's?)."""
    from coupling.restore import restored_run

    out = []
    for k, cp in enumerate(sorted((run_dir / "checkpoints").glob("dump_*.h5"))):
        model, _state = restored_run(run_dir, cp)
        p = model.charger.all_particles()
        r = np.hypot(p.position_m[:, 0], p.position_m[:, 1])
        top = p.position_m[:, 2] + p.radius_m
        near = r < r_max_m
        charged = np.flatnonzero(near & (p.dump_id > 0))
        charged = charged[np.argsort(-top[charged])]
        support = near & (p.dump_id == 0)
        out.append({"dump": k + 1, "r_max_m": r_max_m,
                    "charged": [{"dump": int(p.dump_id[i]), "r_m": round(float(r[i]), 3),
                                 "d_m": round(float(2.0 * p.radius_m[i]), 3), "top_z_m": round(float(top[i]), 3)}
                                for i in charged],
                    "support_top_z_m": round(float(top[support].max()), 3) if support.any() else None})
    return out


if __name__ == "__main__":
    warnings.filterwarnings("ignore")
    args = [a for a in sys.argv[1:] if a != "--axis"]
    rows = axis_parcels(Path(args[0])) if "--axis" in sys.argv[1:] else resurface(Path(args[0]))
    for row in rows:
        print(json.dumps(row))
