"""coupling.environment: what a run ran on, in summary.json (a DEM run repeats to the bit only
within one install and processor)."""

import json

import numba
import numpy
import scipy

from coupling.environment import LIBRARIES, environment

from .conftest import DEMO, no_gas
from .helpers import run_text


def test_the_record_names_the_libraries_as_they_report_themselves():
    env = environment()
    assert env["numpy"] == numpy.__version__ and env["scipy"] == scipy.__version__
    assert env["numba"] == numba.__version__
    assert set(LIBRARIES) <= set(env) and env["python"].count(".") == 2
    assert isinstance(env["processor"], str) and env["processor"]


def test_a_runs_summary_records_it(tmp_path):
    text = no_gas(DEMO.read_text()).replace("cycles = 10", "cycles = 1", 1)
    run_text(tmp_path, "demo", text)
    s = json.loads((tmp_path / "demo" / "summary.json").read_text())
    assert s["environment"] == environment()
