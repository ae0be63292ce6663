"""How many threads the DEM kernels of this process use (``bfsim run --threads N``).

One setting per process, because numba's thread pool is one per process.  With N = 1 (the
default) every engine runs the serial kernels; with N > 1 the prange kernels on N threads
(charging.dem.forces ``forces_parallel``, charging.dem.integrate).  Both give bit-identical
results for any N (tests/test_dem_kernels.py, tests/test_dem_threads.py), so the thread count
changes the wall time only; it is recorded in ``summary.json`` (``threads``) as provenance,
and a run may be resumed with another count.

An engine built with ``parallel=None`` (the default of ``Engine``) and an engine restored
from a checkpoint by a scene or the cycle take the setting from here.
"""

from __future__ import annotations

_threads = 1


def available() -> int:
    """The most threads numba may use in this process (NUMBA_NUM_THREADS, by default the cores)."""
    import numba

    return int(numba.config.NUMBA_NUM_THREADS)


def configure(n: int) -> int:
    """Use ``n`` threads from now on (1 ≤ n ≤ available()); returns n.  ValueError otherwise,
    naming the allowed range."""
    global _threads
    top = available()
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= top:
        raise ValueError(f"threads = {n!r}: must be a whole number in [1, {top}] (the cores numba may use "
                         "here; NUMBA_NUM_THREADS sets the top)")
    import numba

    numba.set_num_threads(n)
    _threads = n
    return n


def count() -> int:
    """The thread count set by configure (1 unless set)."""
    return _threads


def parallel() -> bool:
    """Whether engines use the prange kernels: more than one thread."""
    return _threads > 1
