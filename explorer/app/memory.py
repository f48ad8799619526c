"""The server process's memory given back: glibc keeps freed memory in per-thread arenas (a server with
many threads grows one per thread) and returns little of it to the system on its own. `limit_arenas` caps
the arenas at start; `give_back` (after a tab closes) returns the free pages. No-ops without glibc.

Python's cycle collector: a full collection walks every object of the process (~260,000 with numba,
matplotlib and viser loaded, 0.25 s of CPU holding the GIL: every tab's updates stalled meanwhile, and
a class of 100 holds 200,000 more). So memory is given back only once no tab is open (a tab closing
while others stay leaves its cycles to Python's own collector), and `give_back` freezes what survives
it (gc.freeze: the server's own modules and shared caches, which no later collection walks again;
unfrozen and collected at the next `give_back`).

A room's worker, forked from the front process (app/workers.py), shares the front's pages until it writes
them, and a collection that walks an object writes its header: after `keep_inherited_frozen()` what the front
froze before the fork stays frozen for good (the modules, the grid, the meshes: kept for the server's life
anyway), and `give_back` collects only what the worker made itself."""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
import logging
import os
import threading
import time

log = logging.getLogger("explorer.app")
M_ARENA_MAX = -8  # glibc mallopt parameters
M_MMAP_THRESHOLD = -3
ARENAS = 1
MMAP_THRESHOLD = 64 * 1024  # bytes: larger blocks (images, scene buffers) are mapped, and unmapped when freed


def _libc():
    try:
        name = ctypes.util.find_library("c")
        lib = ctypes.CDLL(name) if name else None
        return lib if lib is not None and hasattr(lib, "malloc_trim") else None
    except OSError:
        return None


_LIBC = _libc()


def limit_arenas(n: int = ARENAS, mmap_threshold: int = MMAP_THRESHOLD) -> bool:
    """At most n arenas; blocks over `mmap_threshold` bytes always mapped (glibc otherwise raises the
    threshold after each large free, and large blocks then fragment the heap for good)."""
    if _LIBC is None:
        return False
    return bool(_LIBC.mallopt(M_ARENA_MAX, n)) and bool(_LIBC.mallopt(M_MMAP_THRESHOLD, mmap_threshold))


_inherited_frozen = False


def keep_inherited_frozen() -> None:
    """In a forked worker: never unfreeze (nor walk) what the parent froze before the fork (see above)."""
    global _inherited_frozen
    _inherited_frozen = True


# One give_back at a time: another thread's, between its unfreeze and its freeze, would find nothing frozen. A fork
# while one runs (a room's worker) leaves the child a released lock.
GIVING_BACK = threading.Lock()
os.register_at_fork(after_in_child=lambda: globals().update(GIVING_BACK=threading.Lock()))


def give_back() -> None:
    """Collect unreachable objects (the frozen ones too, except in a worker that keeps its parent's frozen),
    freeze the survivors, then return free heap pages to the system."""
    with GIVING_BACK:
        if _inherited_frozen:
            gc.collect()  # the permanent generation (the parent's) is not walked; the worker's own objects stay unfrozen
        else:
            gc.unfreeze()
            gc.collect()
            gc.freeze()
        if _LIBC is not None:
            _LIBC.malloc_trim(0)


GIVE_BACK_AFTER_S = (1.0, 3.0, 10.0)


class Later:
    """give_back() (or `work()`) after each of `delays` seconds (a daemon thread), until cancelled; only while
    `idle()` (if given: no tab is open)."""

    def __init__(self, delays=(), idle=None, work=None):
        self._cancel = threading.Event()
        self._idle = idle
        self._work = work
        self.thread = None
        if delays:
            self.thread = threading.Thread(target=self._run, args=(tuple(delays),), daemon=True, name="give-back")
            self.thread.start()

    def _run(self, delays):
        t0 = time.monotonic()
        for d in delays:
            if self._cancel.wait(max(0.0, t0 + d - time.monotonic())):
                return
            if self._idle is None or self._idle():
                (self._work or give_back)()

    def cancel(self) -> None:
        self._cancel.set()


def give_back_later(delays=GIVE_BACK_AFTER_S, idle=None) -> Later:
    return Later(delays, idle)


def rss_mb() -> float | None:
    """This process's resident memory (MB), from /proc (None elsewhere)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None
