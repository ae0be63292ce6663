"""Parcels at the bottom of the domain in finished DEM runs: the ones that fell through the support.

    .venv/bin/python docs/strays.py RUN_DIR [RUN_DIR ...]

RUN_DIR is a run's output folder (e.g. results/mio-1to3).  The script restores the state of
the run's last checkpoint (as `bfsim run --resume` does, `coupling.restore.restored_run`) and
prints, per run, the parcels whose bottom lies within 0.05 m of the domain bottom: how many,
how many of them belong to the initial bed's support, and each one's dump, radius r from
the axis, height and diameter.  In a batch scene without descent (mio-1to3) nothing
reaches the domain bottom unless it fell through the support (docs/tradeoff.md, "Why
parcels fell through the support").  No DEM step is taken.
"""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

BAND_M = 0.05


def strays(run_dir: Path) -> dict:
    from coupling.restore import restored_run

    model, _state = restored_run(run_dir)
    p = model.charger.all_particles()
    low = p.position_m[:, 2] - p.radius_m < model.throat.domain_bottom_m + BAND_M
    r = np.hypot(p.position_m[:, 0], p.position_m[:, 1])
    rows = [{"dump": int(p.dump_id[i]), "r_m": round(float(r[i]), 3), "z_m": round(float(p.position_m[i, 2]), 3),
             "diameter_m": round(float(2.0 * p.radius_m[i]), 4)} for i in np.flatnonzero(low)]
    return {"run": str(run_dir), "parcels": int(len(p)), "at_bottom": int(low.sum()),
            "support_at_bottom": int(np.count_nonzero(low & (p.dump_id == 0))), "strays": rows}


if __name__ == "__main__":
    warnings.filterwarnings("ignore")
    for a in sys.argv[1:]:
        print(json.dumps(strays(Path(a))))
