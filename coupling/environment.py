"""What a run ran on: the numerical libraries' versions and the processor (summary.json's
``environment``, scatter.json's too).

A run is deterministic on one machine and install: the same case gives the same bits, on any
thread count, resumed or not (docs/dem.md).  Across installs and processors it need not be:
a library may round a last bit otherwise (another numba or LLVM, another numpy loop or BLAS
kernel for another instruction set), and a DEM heap's chaos grows such a difference to the
parcels' scatter within a dump (docs/physics.md, "A DEM run's scatter"; docs/dem.md, "Across
machines": OpenBLAS's kernels did, through scipy's solve_ivp in the chute slide, until the
slide was integrated without it).  This record says
whether two runs' outputs came from the same install and processor, so a comparison of them can
expect the same bits or only the same scatter.
"""

from __future__ import annotations

import functools
import platform
from importlib import metadata

LIBRARIES = ("numpy", "scipy", "numba", "llvmlite", "fipy", "h5py")


def environment() -> dict:
    """{python, <library>: version (None where not installed), machine, processor}: a copy of
    what the process read once (a summary is written after every dump)."""
    return dict(_read_environment())


@functools.lru_cache(maxsize=1)
def _read_environment() -> dict:
    out = {"python": platform.python_version()}
    for name in LIBRARIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    out["machine"] = platform.machine()
    out["processor"] = processor()
    return out


def processor() -> str:
    """The CPU's model name (Linux's /proc/cpuinfo), else what `platform` says."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"
