"""`jit`: numba's njit for every compiled loop of the explorer (kinematics, path points and moment arms,
wrapping, the 4-link placement, the SPD solve), with its on-disk cache where it can write one.

A fresh process then loads the compiled code (~0.1 s a module) instead of compiling it (seconds). The
cache goes next to the source (explorer/**/__pycache__/*.nbi, *.nbc) or, where that is read-only, to
numba's user-wide cache (NUMBA_CACHE_DIR, else ~/.cache/numba). Where neither is writable numba
refuses cache=True outright; we then compile in memory, once per process. numpy's error model:
NaN and inf flow through as in the numpy code and in OpenSim, no ZeroDivisionError.

Two things numba's cache does not do, done here:
- It keys a loop on its own file only: a loop that calls a helper of another file stays cached with
  the old helper after an edit. `_refresh` clears the package's cache whenever any file that holds a
  compiled loop changed (a stamp of their contents beside the cache).
- Two processes compiling one function for two signatures at once can leave its index naming the
  other's data file. Saving and loading a cache entry here hold a lock on the cache folder.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import os
from pathlib import Path

from numba import njit

_OPTIONS = dict(error_model="numpy", nogil=True)
_PACKAGE = Path(__file__).resolve().parent
_LOCK_NAME = ".explorer-numba.lock"


@contextlib.contextmanager
def _locked(folder: str | os.PathLike, shared: bool = False):
    """An advisory lock on `folder`'s lock file (nothing if the folder cannot hold one)."""
    try:
        fd = os.open(os.path.join(folder, _LOCK_NAME), os.O_RDWR | os.O_CREAT, 0o666)
    except OSError:
        yield
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_SH if shared else fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def _kernel_sources() -> list[Path]:
    """The package's files that hold compiled loops (they import this module), and this module."""
    out = [Path(__file__).resolve()]
    for p in sorted(_PACKAGE.rglob("*.py")):
        if p != out[0] and ("from explorer.jit import" in (t := p.read_text(errors="replace"))
                            or "from explorer import jit" in t):
            out.append(p)
    return out


def _refresh() -> None:
    """Clear the package's numba cache files if any compiled loop's file (or a helper's) changed."""
    cache = _PACKAGE / "__pycache__"
    try:
        cache.mkdir(exist_ok=True)
    except OSError:
        return
    if not os.access(cache, os.W_OK):
        return  # a read-only install: numba's user-wide cache, keyed by each file, and no edits to follow
    digest = hashlib.sha256()
    for p in _kernel_sources():
        digest.update(p.name.encode() + b"\0" + p.read_bytes())
    stamp, want = cache / "kernels.stamp", digest.hexdigest()
    with _locked(cache):
        try:
            if stamp.read_text() == want:
                return
        except OSError:
            pass
        for f in _PACKAGE.rglob("__pycache__/*.nb[ic]"):
            with contextlib.suppress(OSError):
                f.unlink()
        tmp = stamp.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(want)
        os.replace(tmp, stamp)


def _lock_cache(dispatcher) -> None:
    """Make this function's cache saves and loads hold the cache folder's lock."""
    cache = getattr(dispatcher, "_cache", None)
    entries = getattr(cache, "_cache_file", None)
    folder = getattr(cache, "_cache_path", None)
    if entries is None or folder is None:
        return
    save, load = entries.save, entries.load

    def locked_save(key, data):
        with _locked(folder):
            save(key, data)

    def locked_load(key):
        with _locked(folder, shared=True):
            return load(key)

    entries.save, entries.load = locked_save, locked_load


def jit(fn):
    try:
        compiled = njit(cache=True, **_OPTIONS)(fn)
    except RuntimeError:  # "cannot cache function ...: no locator available" (nowhere to write)
        return njit(cache=False, **_OPTIONS)(fn)
    _lock_cache(compiled)
    return compiled


_refresh()
