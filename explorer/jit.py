"""`jit`: numba's njit for every compiled loop of the explorer (kinematics, path points and moment arms,
wrapping, the 4-link placement, the SPD solve, the bone frames of the 3D view), with its on-disk cache in
the user's cache folder.

A fresh process then loads the compiled code (~0.1 s a module) instead of compiling it (seconds). The
cache, its lock and its stamp live under `CACHE_DIR`: $NUMBA_CACHE_DIR/explorer if that is set, else
the platform's user cache folder (platformdirs: ~/.cache/explorer/numba on Linux). Nothing is ever
written into the installed package: a read-only install works, and `pip uninstall` leaves nothing
behind. Each install (each folder holding the package) has its own sub-folder, so a wheel and an
editable checkout never share entries. Where the cache folder cannot be written, the loops compile
in memory, once per process. numpy's error model: NaN and inf flow through as in the numpy code and
in OpenSim, no ZeroDivisionError.

Two things numba's cache does not do, done here:
- It keys a loop on its own file only: a loop that calls a helper of another file stays cached with
  the old helper after an edit. `_refresh` clears this install's cache whenever any file that holds a
  compiled loop changed (a stamp of their contents beside the cache).
- Two processes compiling one function for two signatures at once can leave its index naming the
  other's data file. Saving and loading a cache entry here hold a lock on the cache folder.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import os
import tempfile
from pathlib import Path

from numba import njit

_OPTIONS = dict(error_model="numpy", nogil=True)
_PACKAGE = Path(__file__).resolve().parent
_LOCK_NAME = ".explorer-numba.lock"


def _cache_root() -> Path:
    """Where every compiled loop of the explorer is cached (see the module docstring)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"]) / "explorer"
    import platformdirs

    return Path(platformdirs.user_cache_dir("explorer", appauthor=False)) / "numba"


def _install_folder(root: Path, package: Path) -> Path:
    """This install's own cache folder: one per folder the package sits in."""
    return root / f"{package.name}-{hashlib.sha1(str(package).encode()).hexdigest()[:16]}"


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
        return True
    except OSError:
        return False


CACHE_DIR = _install_folder(_cache_root(), _PACKAGE)


def _locator_class():
    """A numba cache locator that puts the package's loops under CACHE_DIR (None: numba has no such hook,
    and the loops then compile in memory rather than be cached inside the package)."""
    try:
        from numba.core import caching
    except ImportError:  # pragma: no cover - numba moved its caching module
        return None
    base = getattr(caching, "UserProvidedCacheLocator", None) or getattr(caching, "_UserProvidedCacheLocator", None)
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    if base is None or impl is None or not isinstance(getattr(impl, "_locator_classes", None), list):
        return None

    class ExplorerCacheLocator(base):
        """numba's user-provided-folder locator, rooted at CACHE_DIR, for the package's own files only."""

        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            rel = Path(os.path.abspath(py_file)).parent.relative_to(_PACKAGE)
            self._cache_path = str(CACHE_DIR.joinpath(*rel.parts))

        @classmethod
        def from_function(cls, py_func, py_file):
            try:
                Path(os.path.abspath(py_file)).relative_to(_PACKAGE)
            except ValueError:
                return None  # not one of the package's files: numba's own locators
            self = cls(py_func, py_file)
            try:
                self.ensure_cache_path()
            except OSError:
                return None
            return self

    if not any(c.__name__ == "ExplorerCacheLocator" for c in impl._locator_classes):
        impl._locator_classes.insert(0, ExplorerCacheLocator)
    return ExplorerCacheLocator


_LOCATOR = _locator_class() if _writable(CACHE_DIR) else None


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


def _kernel_sources(package: Path) -> list[Path]:
    """The package's files that hold compiled loops (they import this module), and this module."""
    this = package / "jit.py"
    out = [this] if this.is_file() else []
    for p in sorted(package.rglob("*.py")):
        if p != this and ("from explorer.jit import" in (t := p.read_text(errors="replace"))
                          or "from explorer import jit" in t):
            out.append(p)
    return out


def _refresh(package: Path | None = None, cache: Path | None = None) -> None:
    """Clear `cache`'s numba files (this install's, by default) if any compiled loop's file (or a
    helper's) of `package` changed since they were written."""
    package = package or _PACKAGE
    cache = cache or CACHE_DIR
    if not _writable(cache):
        return
    digest = hashlib.sha256()
    for p in _kernel_sources(package):
        digest.update(p.relative_to(package).as_posix().encode() + b"\0" + p.read_bytes())
    stamp, want = cache / "kernels.stamp", digest.hexdigest()
    with _locked(cache):
        try:
            if stamp.read_text() == want:
                return
        except OSError:
            pass
        for f in cache.rglob("*.nb[ic]"):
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


def _inside_package(fn) -> bool:
    try:
        Path(os.path.abspath(fn.__code__.co_filename)).relative_to(_PACKAGE)
        return True
    except ValueError:
        return False


def jit(fn):
    """numba.njit with the explorer's options, cached under CACHE_DIR (in memory where it cannot be)."""
    if _inside_package(fn) and _LOCATOR is None:
        return njit(cache=False, **_OPTIONS)(fn)  # never a cache inside the package
    try:
        compiled = njit(cache=True, **_OPTIONS)(fn)
    except RuntimeError:  # "cannot cache function ...: no locator available" (nowhere to write)
        return njit(cache=False, **_OPTIONS)(fn)
    _lock_cache(compiled)
    return compiled


_refresh()
