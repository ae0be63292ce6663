import os
from pathlib import Path

os.environ.setdefault("FIPY_SOLVERS", "scipy")
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
os.environ.setdefault("NUMBA_CACHE_DIR", str(Path(__file__).resolve().parents[1] / ".numba_cache"))

import pytest  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "cases" / "demo.toml"


@pytest.fixture
def demo_text() -> str:
    return DEMO.read_text()


def edit_case(text: str, old: str, new: str) -> str:
    """Replace one exact snippet of a case text (fails loudly if it is not there)."""
    assert old in text, f"snippet not in case: {old!r}"
    return text.replace(old, new, 1)


GAS_ON = "[gas]\nenabled = true"


def no_gas(text: str) -> str:
    """The case without its gas solve (for tests of the other stages: faster)."""
    return text.replace(GAS_ON, "[gas]\nenabled = false", 1)


@pytest.fixture(autouse=True)
def _no_fault_point_counter_left():
    """charging.dem.atomic.fault_point counts in the process environment (_BFSIM_KILL_SEEN); a test
    that sets off a fault point in-process must not hand its count to the next test's runs (it made
    a subprocess's kill happen at the wrong write)."""
    yield
    os.environ.pop("_BFSIM_KILL_SEEN", None)
