"""The parcels' surface of a finished DEM run again, with the support's axis spheres held.

    .venv/bin/python docs/resurface.py RUN_DIR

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
    from coupling.cli import restored_run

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


if __name__ == "__main__":
    warnings.filterwarnings("ignore")
    for row in resurface(Path(sys.argv[1])):
        print(json.dumps(row))
