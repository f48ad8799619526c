"""explorer.jit.jit: numba's on-disk cache where it can write, an in-memory compile where not."""

import numpy as np

from explorer import jit as compiled


def test_falls_back_to_an_uncached_compile_where_numba_cannot_cache(monkeypatch):
    calls = []
    real = compiled.njit

    def njit(cache=False, **options):
        calls.append(cache)
        if cache:  # what numba raises when no cache directory is writable (read-only install)
            raise RuntimeError("cannot cache function 'f': no locator available for file 'f.py'")
        return real(cache=cache, **options)

    monkeypatch.setattr(compiled, "njit", njit)

    def f(x):
        return x / 0.0  # numpy's error model: inf, not ZeroDivisionError

    g = compiled.jit(f)
    assert calls == [True, False]
    assert g(1.0) == np.inf and np.isnan(g(0.0))


def test_wrap_kernels_are_cached_on_disk_where_writable():
    from explorer.paths.wrap import rounds as wrap_rounds

    assert wrap_rounds.wrap_rows._cache.__class__.__name__ == "FunctionCache"
