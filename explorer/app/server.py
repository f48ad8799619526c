"""The viser server: one Tab (state, scene, panels) per browser tab; the models' grids and meshes shared."""

from __future__ import annotations

import errno
import logging
import socket
import threading
from pathlib import Path

import viser

import explorer
from explorer.app import bone_nodes, memory, uploads, validation, viser_door
from explorer.app.cache import Caches
from explorer.app.tab import Tab
from explorer.app.updates import Updates
from explorer.app.view_geometry import INITIAL_CAMERA
from explorer.teaching.classroom import Classroom

log = logging.getLogger("explorer.app")
UPDATE_WORKERS = 2  # posture updates of every tab share these threads (the machine has 2 cores)


class PortInUse(RuntimeError):
    """The port is taken by a live server (exit status 1)."""


class BadHost(ValueError):
    """--host names no interface of this machine (a bad command-line value: exit status 2)."""


def _check_port(host: str, port: int):
    """Fail early, with the reason, where viser would silently move to another port. The probe binds as
    viser's own server does (SO_REUSEADDR): connections of a just-stopped server left in TIME_WAIT do not
    count as "in use", so a restart on the same port works at once."""
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except socket.gaierror as e:
        raise BadHost(f"--host {host!r}: not a host name or address of this machine ({e.strerror})") from None
    except OverflowError:
        raise PortInUse(f"port {port}: not a port number (0-65535)") from None
    family, kind, proto, _, addr = infos[0]
    with socket.socket(family, kind, proto) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(addr)
        except OSError as e:
            if e.errno in (errno.EADDRNOTAVAIL, errno.EAFNOSUPPORT):
                raise BadHost(f"--host {host!r}: not an address of this machine ({e.strerror})") from None
            if e.errno == errno.EACCES:
                raise PortInUse(f"port {port} on {host}: permission denied (ports below 1024 need privileges)") \
                    from None
            raise PortInUse(f"port {port} on {host} is already in use ({e.strerror})") from None


class App:
    def __init__(self, model, host="127.0.0.1", port=8080, exports_dir="exports", prewarm=True, trial=None,
                 grf=None, lesson=None, presenter=False, code=None, session=None, classroom=None, caches=None,
                 share_port=False):
        """`classroom`, `caches` and `share_port`: a worker of a room served by several processes
        (explorer.app.workers): the front process's classroom, its shared read-only data, its port."""
        self.model = model
        self.trial, self.grf = trial, grf  # --trial / --grf: each tab's initial trial (default: the real motion-capture one)
        self.session = session  # --session: an OpenCap session (its model is `model`) opened in every tab
        self.caches = caches if caches is not None else Caches(model)
        self.exports_dir = Path(exports_dir).expanduser().resolve()  # printed at start, shown in Export
        self.tabs: dict[int, Tab] = {}
        self._gone: set[int] = set()  # clients that left, possibly while their tab was being built
        self._building = 0
        self._tabs_lock = threading.Lock()
        self._trim, self._stopped = memory.Later(), False
        memory.limit_arenas()
        self.lesson = lesson  # --lesson: loaded in every new tab
        self.classroom = classroom if classroom is not None else Classroom(code, presenter_from_loopback=presenter)
        self.timing: list[float] = []
        self._updates = Updates(UPDATE_WORKERS)
        viser_door.check_version()  # before anything else: viser outside the tested range is refused by name
        viser_door.share_prop_hints()
        if share_port:
            viser_door.share_port()  # the front process checked the port; the other workers listen on it too
        else:
            _check_port(host, port)
        self.server = viser.ViserServer(host=host, port=port, label="STS explorer", verbose=False)
        if self.server.get_port() != port:
            got = self.server.get_port()
            self.server.stop()
            raise PortInUse(f"port {port} on {host} is already in use (viser would have moved to {got})")
        self.server.scene.set_up_direction("+y")
        self.server.initial_camera.position, self.server.initial_camera.look_at = INITIAL_CAMERA
        self.server.initial_camera.up = (0.0, 1.0, 0.0)
        self.server.initial_camera.fov = 0.7
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)
        if prewarm:
            threading.Thread(target=self.cache.grid, args=(explorer.Options(),), daemon=True).start()
            threading.Thread(target=uploads.start_readers, daemon=True).start()  # the first upload waits for none
            threading.Thread(target=bone_nodes.load_compiled, daemon=True).start()
        memory.give_back()  # what the server loaded is frozen: the collections while tabs are open skip it
        self._first_tab = True  # ... and what the first tab loaded for every tab (lazy imports, shared caches)

    @property
    def cache(self):
        """The default model's shared cache."""
        return self.caches.get(self.model)

    @property
    def url(self):
        host = self.server.get_host()
        return f"http://{'127.0.0.1' if host in ('0.0.0.0', '') else host}:{self.server.get_port()}/"

    def open_tabs(self) -> int:
        """Tabs in memory: connected, or still being built."""
        return len(self.tabs) + self._building

    def _connect(self, client: viser.ClientHandle):
        cid = client.client_id
        validation.install(client, lambda title, body: client.add_notification(title, body, color="yellow",
                                                                                auto_close_seconds=8.0))
        with self._tabs_lock:
            self._building += 1
        try:
            tab = Tab(client, self.caches, self.model, self.exports_dir, self._updates.submit, self.timing, self.trial,
                      self.grf, self.classroom, self.lesson, self._address(cid), session=self.session)
        except Exception as e:  # noqa: BLE001
            with self._tabs_lock:
                self._building -= 1
            log.exception("client %d: setup failed", cid)
            try:
                client.add_notification("Setup failed", str(e).splitlines()[0], color="red")
            except Exception:  # noqa: BLE001
                pass
            return
        with self._tabs_lock:
            self._building -= 1
            gone = cid in self._gone
            if not gone:
                self.tabs[cid] = tab
            first, self._first_tab = self._first_tab, False
        if first:
            threading.Thread(target=memory.give_back, daemon=True, name="give-back").start()
        if gone:  # the browser closed the tab while it was being built: nothing of it stays
            tab.close()
            self._forget(cid)
            log.info("client %d left during setup", cid)
        else:
            log.info("client %d connected (%d open)", cid, len(self.tabs))

    def _disconnect(self, client: viser.ClientHandle):
        cid = client.client_id
        with self._tabs_lock:
            self._gone.add(cid)
            t = self.tabs.pop(cid, None)
        if t is not None:
            t.close()
            self._forget(cid)
        log.info("client %d disconnected (%d open)", cid, len(self.tabs))

    def _forget(self, cid):
        """After a tab is closed: its id leaves the left-clients set; free memory goes back to the system
        once the disconnects of a class leaving have settled (and again later: a closed tab's last
        references, e.g. a redraw still waiting for the budget, go a few seconds after it closed)."""
        with self._tabs_lock:
            self._gone.discard(cid)
            self._trim.cancel()
            if not self._stopped:  # the tabs a stopping server closes start no collection
                self._trim = memory.give_back_later(idle=lambda: self.open_tabs() == 0)

    def _address(self, client_id) -> str:
        """The tab's remote IP (for --presenter: the first tab from 127.0.0.1); '' when viser does not say."""
        return viser_door.remote_address(self.server, client_id)

    def stop(self):
        with self._tabs_lock:
            self._stopped = True  # a stopped server collects nothing more
            self._trim.cancel()
        self.classroom.close()
        self.server.stop()
        self._updates.shutdown(wait=False, cancel_futures=True)
