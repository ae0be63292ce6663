"""Every symmetry and spread measure of single delivery scenes, for comparing seeds run one by one.

    .venv/bin/python docs/tata_seed_pairs.py SCENE_DIR [SCENE_DIR ...]

The series tables of `docs/tata_resolution.py`, `docs/tata_rings.py` and `docs/tata_spread.py`
need all three chutes of a series in one results folder.  The 1× runs of D1
(`cases/tata/cg1/`, and their second seeds, copies of those files with only `seed` and
`output.dir` changed) are single scenes in their own folders, so this prints, per SCENE_DIR
(holding `delivery.h5`, `case.toml` and `summary.json`), one markdown row with the same
functions:

* mean ring CoV / mass-weighted CoV on 10 rings to 4.1 m, at 36, 12 and 6 sectors
  (`tata_resolution.figures`);
* mass-weighted CoV and the mass-weighted excess CoV over the counting floor on 20 rings × 36
  sectors and 10 × 36 (`tata_rings.scene_measures`);
* the radial spread, the mass-weighted standard deviation of r over the holds
  (`tata_spread.spread`);
* the centroid offset from the axis and the seed, as the run recorded them in `summary.json`.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from tata_resolution import figures  # noqa: E402
from tata_rings import scene_measures  # noqa: E402
from tata_spread import spread  # noqa: E402


def row(scene_dir: Path) -> str:
    res = figures(scene_dir / "delivery.h5")
    rings = scene_measures(scene_dir / "delivery.h5")
    summary = json.loads((scene_dir / "summary.json").read_text())
    cells = [f"{res[ns][1]:.4f} ({res[ns][0]:.4f})" for ns in (36, 12, 6)]
    cells += [f"{rings[(20, 36)][0]:.4f}", f"{rings[(10, 36)][1]:.4f}",
              f"{spread(scene_dir)['mean_sd_m']:.3f}", f"{summary['delivery']['centroid_offset_m']:.4f}"]
    return f"| {summary['name']} | {summary['seed']} | " + " | ".join(cells) + " |"


def main(dirs: list[Path]) -> str:
    lines = ["| scene | seed | mass-weighted CoV (mean ring CoV), 10 rings × 36 | × 12 | × 6 "
             "| mass-weighted CoV, 20 × 36 | excess CoV, 10 × 36 | radial spread [m] | centroid offset [m] |",
             "|---|---|---|---|---|---|---|---|---|"]
    return "\n".join(lines + [row(d) for d in dirs])


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    print(main([Path(a) for a in sys.argv[1:]]))
