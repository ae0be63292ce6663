"""`bfsim run --threads N` (charging/dem/threads.py): the prange kernels on N threads give the
serial run's bits in a whole delivery scene, also when a run stopped at a checkpoint is resumed
with another thread count; a thread count outside [1, cores] is refused before any work."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from cases.lab_schema import load_lab_case
from charging.dem import delivery_restart as rs
from charging.dem import threads as dem_threads
from charging.dem.delivery import delivery_summary, run_delivery
from coupling import cli

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "tests" / "data" / "delivery-quick.toml"
TWO = pytest.mark.skipif(dem_threads.available() < 2, reason="needs two cores for numba")


@pytest.fixture(autouse=True)
def one_thread_after():
    yield
    dem_threads.configure(1)


def _strip(s: dict) -> str:
    s = dict(s)
    for k in ("wall_s", "cpu_s", "resumed_at_s", "threads"):
        s.pop(k)
    return json.dumps(s, sort_keys=True)


def test_configure_takes_the_range_and_refuses_the_rest():
    top = dem_threads.available()
    assert dem_threads.configure(1) == 1 and dem_threads.count() == 1 and not dem_threads.parallel()
    for bad in (0, -1, top + 1, 1.5, True, "2"):
        with pytest.raises(ValueError, match=rf"\[1, {top}\]"):
            dem_threads.configure(bad)
    assert dem_threads.count() == 1                        # a refused value changes nothing


@TWO
def test_two_threads_give_the_serial_runs_bits_also_across_a_resume(tmp_path):
    case = load_lab_case(QUICK)
    serial = run_delivery(case)
    dem_threads.configure(2)
    par = run_delivery(case)
    s_par = delivery_summary(case, par)
    assert s_par["threads"] == 2
    ck = tmp_path / "ck"
    dem_threads.configure(1)                               # stopped on one thread ...
    with pytest.raises(rs.DeliveryStopped):
        run_delivery(case, checkpoint_dir=ck, stop_at_s=0.5)
    dem_threads.configure(2)                               # ... resumed on two
    resumed = run_delivery(case, checkpoint_dir=ck, resume=True)
    s_serial = delivery_summary(case, serial)
    assert s_serial["threads"] == 1
    for res in (par, resumed):
        for name, col in serial["records"].items():
            np.testing.assert_array_equal(res["records"][name], col, err_msg=name)
        assert res["max_overlap_ratio"] == serial["max_overlap_ratio"] > 0.0
    assert _strip(s_par) == _strip(s_serial) == _strip(delivery_summary(case, resumed))


def test_the_command_line_refuses_a_thread_count_out_of_range(tmp_path, capsys):
    out = tmp_path / "out"
    for bad in ("0", str(dem_threads.available() + 1)):
        assert cli.main(["run", str(QUICK), "--out", str(out), "--threads", bad, "--quiet"]) == 2
        err = capsys.readouterr().err
        assert f"--threads {bad}: must be a whole number in [1, {dem_threads.available()}]" in err
        assert "Traceback" not in err and not out.exists()


@TWO
def test_engines_take_the_setting_unless_told():
    from charging.dem.delivery import build
    case = load_lab_case(QUICK)
    assert not build(case)[0].parallel
    dem_threads.configure(2)
    eng = build(case)[0]
    assert eng.parallel
    eng.parallel = False                                   # an explicit choice still wins
    assert not eng.parallel
