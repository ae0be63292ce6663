"""The numba decorators of the DEM kernels, so every kernel is compiled alike.

``error_model="numpy"``: float division by zero gives inf/nan instead of a Python
exception check in every division (faster; the kernels guard their own divisions).
No ``fastmath``: results must be bit-identical between the serial and the prange
variants, so the compiler may not reassociate sums.

Cache guard: numba keys a cached kernel on the source of the file that defines it, not
on the files of the functions it inlines (contact_*.py into forces.py).  On import, a
digest of the kernel sources of charging/dem (the files that import this module; plain
Python modules such as scenes do not invalidate the cache) is compared with the one stored beside the cache;
if they differ, this package's cache files are removed so every kernel recompiles.
"""

from __future__ import annotations

import glob
import hashlib
import os

from numba import njit, prange  # noqa: F401  (prange re-exported for the kernels)

jit = njit(cache=True, error_model="numpy")
jit_parallel = njit(cache=True, error_model="numpy", parallel=True)
#: small model functions, inlined into their callers at the numba IR level (no call
#: overhead).  They take scalars and tuples only: an array argument of an inlined
#: function costs numba a reference-count pair (two atomic calls) per call.
jit_inline = njit(cache=True, error_model="numpy", inline="always")


def _anchor():  # a function of this directory, to ask numba where its cache lives
    return 0


def _guard_cache() -> None:
    if os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"):
        return
    here = os.path.dirname(os.path.abspath(__file__))
    digest = hashlib.sha256()
    for path in sorted(glob.glob(os.path.join(here, "*.py"))):
        with open(path, "rb") as fh:
            src = fh.read()
        if path == os.path.abspath(__file__) or b"from ._jit import" in src:
            digest.update(os.path.basename(path).encode() + b"\0" + src)
    try:
        from numba.core import caching

        impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl")

        locator = None
        for cls in impl._locator_classes:
            locator = cls.from_function(_anchor, __file__)
            if locator is not None:
                break
        if locator is None:
            return
        cache_dir = locator.get_cache_path()
    except Exception:  # numba internals moved: fall back to numba's own invalidation
        return
    stamp = os.path.join(cache_dir, "bfsim_dem_sources.sha256")
    try:
        with open(stamp) as fh:
            if fh.read().strip() == digest.hexdigest():
                return
    except OSError:
        pass
    for path in glob.glob(os.path.join(cache_dir, "*.nb[ic]")):
        try:
            os.remove(path)
        except OSError:
            pass
    try:
        os.makedirs(cache_dir, exist_ok=True)
        tmp = f"{stamp}.{os.getpid()}"
        with open(tmp, "w") as fh:
            fh.write(digest.hexdigest())
        os.replace(tmp, stamp)
    except OSError:
        pass


_guard_cache()
