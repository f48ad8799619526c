"""`jit`: numba's njit for the wrap geometry, with its on-disk cache where it can write one.

A fresh process then loads the compiled wrap code (~0.1 s) instead of compiling it (seconds). The
cache goes next to the source (explorer/__pycache__/*.nbi, *.nbc) or, where that is read-only, to
numba's user-wide cache (NUMBA_CACHE_DIR, else ~/.cache/numba). Where neither is writable numba
refuses cache=True outright; we then compile in memory, once per process. numpy's error model:
NaN and inf flow through as in the numpy code and in OpenSim, no ZeroDivisionError.
"""

from __future__ import annotations

from numba import njit

_OPTIONS = dict(error_model="numpy", nogil=True)


def jit(fn):
    try:
        return njit(cache=True, **_OPTIONS)(fn)
    except RuntimeError:  # "cannot cache function ...: no locator available" (nowhere to write)
        return njit(cache=False, **_OPTIONS)(fn)
