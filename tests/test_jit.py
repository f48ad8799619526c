"""explorer.jit.jit: numba's on-disk cache where it can write, an in-memory compile where not."""

import numpy as np
import pytest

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


def test_cache_entries_are_saved_and_loaded_under_the_folders_lock():
    from explorer.paths.wrap import rounds as wrap_rounds

    entries = wrap_rounds.wrap_rows._cache._cache_file
    assert entries.save.__name__ == "locked_save" and entries.load.__name__ == "locked_load"


def test_an_edited_kernel_file_clears_the_installs_numba_cache(tmp_path):
    """The stamp covers every file holding a compiled loop: a changed helper file clears them all."""
    pkg, cache = tmp_path / "explorer", tmp_path / "cache"
    (pkg / "paths").mkdir(parents=True)
    (cache / "paths").mkdir(parents=True)
    helper = pkg / "paths" / "helpers.py"
    helper.write_text("from explorer.jit import jit\n")
    (pkg / "other.py").write_text("x = 1\n")
    cached = cache / "paths" / "helpers.f-1.py311.nbi"
    compiled._refresh(pkg, cache)
    assert (cache / "kernels.stamp").is_file()
    cached.write_bytes(b"index")
    compiled._refresh(pkg, cache)  # nothing changed: the cache stays
    assert cached.exists()
    (pkg / "other.py").write_text("x = 2\n")  # not a kernel file
    compiled._refresh(pkg, cache)
    assert cached.exists()
    helper.write_text("from explorer.jit import jit\n# edited\n")
    compiled._refresh(pkg, cache)
    assert not cached.exists()


def test_the_cache_lock_and_stamp_live_in_the_users_cache_folder_never_in_the_package():
    from explorer.paths.wrap import rounds as wrap_rounds

    folder = wrap_rounds.wrap_rows._cache._cache_path
    assert str(folder).startswith(str(compiled.CACHE_DIR)), folder
    assert compiled._PACKAGE not in [compiled.CACHE_DIR, *compiled.CACHE_DIR.parents]
    assert (compiled.CACHE_DIR / "kernels.stamp").is_file()
    written = [p for p in compiled._PACKAGE.rglob("*") if p.suffix in (".nbi", ".nbc", ".stamp")
               or p.name == compiled._LOCK_NAME]
    assert not written, written[:5]


def test_numba_cache_dir_is_honoured(tmp_path):
    import subprocess
    import sys

    from tests.support import ROOT

    out = subprocess.run([sys.executable, "-c", "from explorer import jit; print(jit.CACHE_DIR)"], cwd=ROOT,
                         env={**__import__("os").environ, "NUMBA_CACHE_DIR": str(tmp_path)}, capture_output=True,
                         text=True, check=True).stdout.strip()
    assert out.startswith(str(tmp_path / "explorer")), out


@pytest.mark.slow
def test_two_processes_compiling_two_signatures_at_once_leave_a_sound_cache(tmp_path):
    """Without the lock, two processes saving one function's first two overloads at once can leave the
    index naming the other's data file; each process here compiles one signature, both at once, again
    and again on a fresh cache, and a third then loads both and gets the right answers."""
    import subprocess
    import sys

    from tests.support import ROOT

    (tmp_path / "kern.py").write_text(
        "from explorer.jit import jit\n\n@jit\ndef twice(x):\n    s = x[0] * 0\n"
        "    for v in x:\n        s += 2 * v\n    return s\n")
    run = ("import sys, numpy as np, kern\n"
           "x = np.arange(5, dtype=sys.argv[1])\n"
           "print(repr(kern.twice(x)))\n")
    env = {**__import__("os").environ, "PYTHONPATH": f"{tmp_path}:{ROOT}"}
    for _ in range(3):
        for f in (tmp_path / "__pycache__").glob("kern.*.nb[ic]"):
            f.unlink()
        ps = [subprocess.Popen([sys.executable, "-c", run, dt], cwd=tmp_path, env=env, stdout=subprocess.PIPE, text=True)
              for dt in ("int64", "float64")]
        outs = [p.communicate(timeout=120)[0].strip() for p in ps]
        assert outs == ["20", "20.0"]
        check = [subprocess.run([sys.executable, "-c", run, dt], cwd=tmp_path, env=env, capture_output=True,
                                text=True, timeout=120).stdout.strip() for dt in ("int64", "float64")]
        assert check == ["20", "20.0"]
