"""run.h5's per-dump groups, from checkpoints written by `write_checkpoint` (coupling/h5io.py)."""
import json

import h5py
import numpy as np

from cases import load_case
from cases.loader import resolved_json
from coupling.h5io import consolidate, write_checkpoint

from .conftest import DEMO


def _record(dump, surface):
    return dict(cycle=1, dump=dump, material="coke", mass_kg=1.0, volume_m3=1.0, layer_volume_m3=1.0,
                time_s=0.0, surface=surface)


def test_the_filled_region_of_a_dump_is_a_dataset_in_metres(tmp_path):
    """A sector's filled radius reaches run.h5 as `surface_filled_below_m`; a checkpoint from before the
    key existed (a resumed old run) gives no dataset rather than an invented 0."""
    case = load_case(DEMO)
    state = dict(tops_z_m=np.zeros((1, 3)), layer_material=np.zeros(1, int), layer_dump=np.ones(1, int),
                 layer_cycle=np.ones(1, int))
    radii = [0.0, 1.0, 2.0]
    new = dict(radii_m=radii, z_m=[-1.0, -1.0, -0.5], filled_below_m=0.7875)
    old = dict(radii_m=radii, z_m=[-1.0, -0.9, -0.5])
    cps = []
    for dump, surface in ((1, new), (2, old)):
        cps.append(tmp_path / f"cp{dump}.h5")
        write_checkpoint(cps[-1], case, "test", _record(dump, surface), state, None, None)
    consolidate(tmp_path / "run.h5", case, "test", cps, [], state, dict(radii_m=radii))
    with h5py.File(tmp_path / "run.h5") as f:
        ds = f["dumps/00001/surface_filled_below_m"]
        assert ds[()] == 0.7875 and ds.attrs["units"] == "m"
        assert "surface_filled_below_m" not in f["dumps/00002"]
        assert list(f["dumps/00002/surface_z_m"][()]) == [-1.0, -0.9, -0.5]
        assert f.attrs["case_text"] == case.text and f.attrs["case_resolved"] == resolved_json(case)
        assert json.loads(f.attrs["case_resolved"])["case"]["seed"] == case.case.seed
