"""A room served by several worker processes behind the one port (`explorer serve --workers N`).

One Python process answers about 200 posture updates a second with this scene; a lecture hall of 100 tabs
moving a slider at 5 Hz asks 500. The front process loads the model, computes what every tab shares (the
grid) and then forks the workers, which therefore share those pages until one writes them. Each worker runs
its own viser server on the same port with SO_REUSEPORT: Linux hands each new connection (a browser tab's
websocket) to one worker, and the tab stays on it. The classroom stays one: its hub lives in the front
process (explorer.teaching.classroom_link), so presenter, followers, polls and the class's results work
across the workers. A worker that dies is started again; its tabs reconnect to whichever worker the kernel
picks (viser's page reconnects by itself), the others keep serving.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import threading
import time

log = logging.getLogger("explorer.app")
MAX_WORKERS = 16
START_WITHIN_S = 180.0  # a worker not serving after this long is reported (the first import compiles numba's loops)


class WorkerFailed(RuntimeError):
    """A worker could not start serving (its reason, one line)."""


class Room:
    """The front process: the hub, the workers, their restarts. `app_kwargs` are App's (host, port, ...)."""

    def __init__(self, model, workers: int, code=None, presenter=False, **app_kwargs):
        from explorer.app.cache import Caches
        from explorer.app.server import _check_port  # the port is checked once here, before any worker binds it
        from explorer.teaching.classroom import Classroom
        from explorer.teaching.classroom_link import HubLink

        if not 1 <= int(workers) <= MAX_WORKERS:
            raise ValueError(f"--workers {workers}: use 1 to {MAX_WORKERS}")
        _check_port(app_kwargs.get("host", "127.0.0.1"), app_kwargs.get("port", 8080))
        self.model, self.n, self.app_kwargs = model, int(workers), app_kwargs
        self.classroom = Classroom(code, presenter_from_loopback=presenter)
        self.link = HubLink(self.classroom)
        self.caches = Caches(model)
        _share_before_fork(self.caches.get(model))
        self._ctx = multiprocessing.get_context("fork")
        self._ready = self._ctx.SimpleQueue()
        self._procs: dict[int, multiprocessing.Process] = {}
        self._stopping = threading.Event()
        self.url = None
        fronts = [self._start(k) for k in range(self.n)]  # every fork before the first link thread starts
        for k, front in enumerate(fronts):
            self.link.attach(k, front)
        for _ in range(self.n):
            self._wait_ready()

    def _start(self, k: int):
        """Fork worker k; the front end of its pipe (for the hub's link)."""
        front, back = self._ctx.Pipe(duplex=True)
        p = self._ctx.Process(target=_worker, name=f"worker-{k}", daemon=False,
                              args=(k, back, self.classroom.code, self.model, self.caches, self.app_kwargs, self._ready))
        p.start()
        back.close()
        self._procs[k] = p
        return front

    def _wait_ready(self) -> None:
        end = time.monotonic() + START_WITHIN_S
        while time.monotonic() < end:
            if not self._ready.empty():
                k, ok, text = self._ready.get()
                if not ok:
                    self.stop()
                    raise WorkerFailed(f"worker {k}: {text}")
                self.url = text
                return
            if any(not p.is_alive() for p in self._procs.values()):
                self.stop()
                raise WorkerFailed("a worker stopped while starting (see the log above)")
            time.sleep(0.05)
        self.stop()
        raise WorkerFailed(f"the workers were not serving after {START_WITHIN_S:.0f} s")

    def watch(self, period: float = 1.0) -> None:
        """Until stopped (Ctrl-C or SIGTERM): a worker that died is started again."""
        while not self._stopping.wait(period):
            for k, p in list(self._procs.items()):
                if not p.is_alive() and not self._stopping.is_set():
                    log.warning("worker %d stopped (exit status %s): starting it again", k, p.exitcode)
                    self.link.detach(k)
                    self.link.attach(k, self._start(k))
                    try:
                        self._wait_ready()
                    except WorkerFailed as e:
                        log.error("%s", e)
                        return

    def stop_soon(self) -> None:
        """Make `watch` return (a signal handler's part; `stop` follows)."""
        self._stopping.set()

    def stop(self) -> None:
        """Stop the workers (each closes its tabs' connections), then the hub."""
        self._stopping.set()
        for p in self._procs.values():
            if p.is_alive():
                p.terminate()
        for p in self._procs.values():
            p.join(10)
            if p.is_alive():
                p.kill()
        self.classroom.close()


def _share_before_fork(cache) -> None:
    """What every worker's first tab would compute on its own, computed once here: the forked workers share these
    pages (about 130 MB a worker): the grid, the bone meshes (full and light), the modules a tab imports, and the
    upload readers' forkserver (`_adopt_readers`)."""
    import explorer
    import explorer.app.tab  # noqa: F401 - viser, the panels and the figures
    from explorer.app import bone_nodes, exporting, memory, uploads  # noqa: F401 - (PIL)
    from explorer.app.view_geometry import meshes_for

    bodies = cache.grid(explorer.Options()).result.bodies
    meshes_for(cache, bodies)
    meshes_for(cache, bodies, moving=True)
    bone_nodes.load_compiled()
    uploads.start_readers()
    memory.give_back()  # collected and frozen: the workers never walk (and so never copy) these objects


def _adopt_readers() -> None:
    """A worker uses the front process's forkserver for its upload readers (one ~100 MB process for the room,
    not one per worker). multiprocessing checks that its forkserver is alive with waitpid, which only the
    process that started it may call; a worker asks with signal 0 instead, and starts its own if it is gone."""
    from multiprocessing import forkserver

    fs = forkserver._forkserver
    started = fs.ensure_running

    def ensure_running():
        pid = fs._forkserver_pid
        if pid is not None:
            try:
                os.kill(pid, 0)
                return
            except ProcessLookupError:
                os.close(fs._forkserver_alive_fd)
                fs._forkserver_address = fs._forkserver_alive_fd = fs._forkserver_pid = None
        started()

    fs.ensure_running = ensure_running


def _worker(k, conn, code, model, caches, app_kwargs, ready):
    """A worker process: an App on the shared port whose classroom is the front process's hub."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the front process, which stops the workers
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    parent = os.getppid()
    _adopt_readers()
    from explorer.app import memory

    memory.keep_inherited_frozen()
    from explorer.app.server import App
    from explorer.teaching.classroom_link import RemoteClassroom

    try:
        app = App(model, classroom=RemoteClassroom(conn, k, code), caches=caches, share_port=True, **app_kwargs)
    except Exception as e:  # noqa: BLE001 - the front process reports it in one line
        ready.put((k, False, str(e).splitlines()[0] if str(e) else type(e).__name__))
        return
    ready.put((k, True, app.url))
    while not stop.wait(1.0):
        if os.getppid() != parent:  # the front process is gone: so is the room
            break
    app.stop()
