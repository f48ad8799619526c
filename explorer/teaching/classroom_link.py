"""One classroom over several worker processes: the hub (a `Classroom`) in the front process, and in each
worker a `RemoteClassroom` its tabs join as they would join the hub itself.

A room served by several worker processes (`explorer serve --workers N`) still has one presenter, one
poll and one class's results: every call a tab makes goes down its worker's pipe to the `HubLink`, which
calls the hub under one lock and answers. The hub's deliveries (the presenter's view, a tab's status) come
back up the same pipe and wait in the tab's mailbox in the worker, which keeps only the latest of each, as
the hub's own mailboxes do: a slow follower skips to the newest view, and nothing queues.

Who presents is known in every worker without asking (each posture update of every tab asks): the link
sends it to all workers whenever it changes, before it answers the call that changed it.

Each worker's messages go out through an `_Outbox` sent by a thread of its own: a worker that stops reading its
pipe while alive holds up only its own deliveries, never the hub's lock, the other workers' answers or the hub's
delivery thread; and while it does not read, its newest presenter, view and status per tab replace the older
ones waiting, so its outbox stays bounded.
Plain Python over `multiprocessing` connections (pickled frozen dataclasses and polls), no GUI.
"""

from __future__ import annotations

import logging
import os
import socket
import threading
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor
from multiprocessing.reduction import ForkingPickler

from explorer.teaching.classroom import Classroom, deliver, wait_drained

log = logging.getLogger("explorer.teaching.classroom")

CALLS = frozenset({"join", "leave_classroom", "claim", "resign", "set_label", "results", "follow", "unfollow",
                   "is_following", "publish", "set_poll", "reveal", "pick", "status", "poll",
                   "view"})
ANSWER_WITHIN_S = 10.0  # a hub that does not answer a call in this time is reported (never a hang)


class HubLink:
    """The front process's side: serves the workers' calls on the hub (`Classroom`), one thread per worker."""

    def __init__(self, hub: Classroom):
        self.hub = hub
        self._lock = threading.RLock()  # one call at a time: the presenter broadcast then precedes each answer
        self._pipes: dict[int, _Outbox] = {}
        self._presenter = None

    def attach(self, worker: int, conn) -> threading.Thread:
        """Serve worker `worker` on connection `conn` until it closes (the worker's tabs then leave)."""
        with self._lock:
            self._pipes[worker] = _Outbox(conn, worker)
            self._send(worker, ("presenter", self._presenter))
        t = threading.Thread(target=self._serve, args=(worker, conn), daemon=True, name=f"hub-link-{worker}")
        t.start()
        return t

    def _send(self, worker, msg) -> None:
        """Queue `msg` for the worker (pickled here: one that cannot be pickled raises in the caller)."""
        box = self._pipes.get(worker)
        if box is not None:
            box.put(msg)

    def _serve(self, worker, conn):
        while True:
            try:
                kind, req, name, args = conn.recv()
            except (EOFError, OSError):
                break
            except Exception:  # noqa: BLE001 - a message that cannot be read is answered, never fatal
                log.exception("classroom link: unreadable message from worker %d", worker)
                continue
            answer = self._call(worker, req, name, args)
            try:  # (pickled whole before a byte is written: an answer that cannot cross leaves the pipe as it was)
                self._send(worker, answer)
            except Exception as e:  # noqa: BLE001 - e.g. an exception that cannot be pickled: its text crosses
                what = answer[2] if answer[0] == "err" else e
                self._send(worker, ("err", req, RuntimeError(f"{name}: {str(what) or type(what).__name__}")))
        self.detach(worker, conn)

    def _call(self, worker, req, name, args):
        if name not in CALLS:
            return ("err", req, f"classroom: no call {name!r}")
        with self._lock:
            try:
                if name == "join":
                    key, address, label = args
                    value = self.hub.join((worker, key), self._deliver(worker, "view", key),
                                          self._deliver(worker, "status", key), address, label)
                elif name in ("poll", "view"):
                    value = getattr(self.hub, name)
                else:
                    value = getattr(self.hub, name)((worker, args[0]), *args[1:])
                answer = ("ret", req, value)
            except Exception as e:  # noqa: BLE001 - the caller raises it (e.g. a bad pick) in its own thread
                answer = ("err", req, e)
            self._broadcast_presenter()
            return answer

    def _deliver(self, worker, kind, key):
        return lambda value: self._send(worker, (kind, key, value))

    def _broadcast_presenter(self):
        p = self.hub.presenter
        if p != self._presenter:
            self._presenter = p
            for w in list(self._pipes):
                self._send(w, ("presenter", p))

    def detach(self, worker: int, conn=None) -> None:
        """Worker `worker` (if `conn`: still served on it, not restarted since) stopped: its tabs leave (a presenter too)."""
        with self._lock:
            if conn is not None and getattr(self._pipes.get(worker), "conn", None) is not conn:
                return
            box = self._pipes.pop(worker, None)
            if box is not None:
                box.close()
            for key in [k for k in self.hub.members() if isinstance(k, tuple) and k[0] == worker]:
                self.hub.leave_classroom(key)
            self._broadcast_presenter()


LATEST_ONLY = ("presenter", "view", "status")  # deliveries of which only the newest matters (per tab)


class _Outbox:
    """What the hub sends one worker, in order, by a thread of its own. A waiting presenter, or a waiting view or
    status of one tab, is replaced in its place by a newer one; answers all go. `waiting`: what is queued."""

    def __init__(self, conn, worker: int):
        self.conn, self._cv, self._closed = conn, threading.Condition(), False
        self._queue: deque = deque()  # pickled answers (bytes), or the key of a latest-only delivery
        self._latest: dict = {}  # key -> the pickled newest delivery of that key, while it waits
        self.waiting = self._queue.__len__
        threading.Thread(target=self._send_all, daemon=True, name=f"hub-outbox-{worker}").start()

    def put(self, msg) -> None:
        data = bytes(ForkingPickler.dumps(msg))
        key = ((msg[0],) if msg[0] == "presenter" else msg[:2]) if msg[0] in LATEST_ONLY else None
        with self._cv:
            if self._closed:
                return
            if key is None:
                self._queue.append(data)
            elif key in self._latest:
                self._latest[key] = data  # the waiting one is replaced where it waits
                return
            else:
                self._latest[key] = data
                self._queue.append(key)
            self._cv.notify()

    def close(self) -> None:
        with self._cv:
            self._closed = True
            self._queue.clear()
            self._latest.clear()
            self._cv.notify()

    def _send_all(self):
        while True:
            with self._cv:
                while not self._queue and not self._closed:
                    self._cv.wait()
                if self._closed:
                    return
                item = self._queue.popleft()
                data = item if isinstance(item, bytes) else self._latest.pop(item)
            try:
                self.conn.send_bytes(data)
            except (OSError, EOFError, ValueError):  # that worker is gone; its tabs leave when its reader stops
                return self.close()


class _Mailbox:
    """A tab's latest view and status from the hub, delivered on the worker's delivery thread."""

    __slots__ = ("on_view", "on_status", "view", "status", "draining")

    def __init__(self, on_view, on_status):
        self.on_view, self.on_status = on_view, on_status
        self.view = self.status = None
        self.draining = False


class RemoteClassroom:
    """A worker's classroom: `Classroom`'s interface, every call answered by the hub in the front process."""

    def __init__(self, conn, worker: int, code: str):
        self.code = code  # printed by the front process; kept for the tabs that show it
        self.worker = worker
        self._conn, self._send_lock, self._lock = conn, threading.Lock(), threading.Lock()
        self._waiting: dict[int, Future] = {}
        self._next = 0
        self._boxes: dict[object, _Mailbox] = {}
        self._presenter = None
        self._gone = False  # the hub's end closed: every call fails at once
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="classroom")
        self._reader = threading.Thread(target=self._read, daemon=True, name="classroom-link")
        self._reader.start()

    # ------------------------------------------------------------ calls
    def _call(self, name, *args):
        with self._lock:
            self._next += 1
            req, fut = self._next, Future()
            self._waiting[req] = fut
            if self._gone:
                fut.set_exception(EOFError())
        try:
            with self._send_lock:
                self._conn.send(("call", req, name, args))
            kind, value = fut.result(ANSWER_WITHIN_S)
        except TimeoutError:
            raise RuntimeError("the classroom hub did not answer (the server's front process)") from None
        except (OSError, EOFError, ValueError):  # (EOFError: set by the reader when the pipe closed)
            raise RuntimeError("the classroom hub is gone (the server's front process stopped)") from None
        finally:
            with self._lock:
                self._waiting.pop(req, None)
        if kind == "err":
            raise value if isinstance(value, Exception) else RuntimeError(str(value))
        return value

    def join(self, client, on_view, on_status, address: str = "", label: str = ""):
        with self._lock:
            self._boxes[client] = _Mailbox(on_view, on_status)
        return self._call("join", client, address, label)

    def leave_classroom(self, client):
        try:
            self._call("leave_classroom", client)
        finally:
            with self._lock:
                self._boxes.pop(client, None)

    def is_presenter(self, client) -> bool:
        return self._presenter is not None and self._presenter == (self.worker, client)

    def __getattr__(self, name):
        if name in CALLS and name not in ("poll", "view"):
            return lambda client, *args: self._call(name, client, *args)
        raise AttributeError(name)

    @property
    def poll(self):
        return self._call("poll")

    @property
    def view(self):
        return self._call("view")

    # ------------------------------------------------------------ deliveries
    def _read(self):
        while True:
            try:
                msg = self._conn.recv()
            except (EOFError, OSError):
                break
            except Exception:  # noqa: BLE001
                log.exception("classroom link: unreadable message from the hub")
                continue
            kind = msg[0]
            if kind in ("ret", "err"):
                with self._lock:
                    fut = self._waiting.get(msg[1])
                if fut is not None and not fut.done():
                    fut.set_result((kind, msg[2]))
            elif kind == "presenter":
                self._presenter = msg[1]
            elif kind in ("view", "status"):
                self._post(msg[1], kind, msg[2])
        with self._lock:
            self._gone = True
            waiting = list(self._waiting.values())
        for fut in waiting:
            if not fut.done():
                fut.set_exception(EOFError())

    def _post(self, client, kind, value):
        with self._lock:
            box = self._boxes.get(client)
            if box is None:
                return
            setattr(box, kind, value)
            if box.draining:
                return
            box.draining = True
        try:
            self._pool.submit(self._drain, client, box)
        except RuntimeError:  # closing
            pass

    def _drain(self, client, box: _Mailbox):
        while True:
            with self._lock:
                view, status = box.view, box.status
                box.view = box.status = None
                if view is None and status is None:
                    box.draining = False
                    return
            deliver(client, (box.on_status, status), (box.on_view, view))

    def flush(self, timeout: float = 5.0) -> bool:
        """Wait until every mailbox of this worker is empty (tests, shutdown)."""
        return wait_drained(self._lock, self._boxes.values, timeout)

    def close(self):
        """Leave the hub: the pipe is shut down both ways (the reader waiting on it wakes; the hub sees its end)."""
        self._pool.shutdown(wait=False, cancel_futures=True)
        try:
            with socket.socket(fileno=os.dup(self._conn.fileno())) as s:
                s.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        self._reader.join(2.0)
        try:
            self._conn.close()
        except OSError:
            pass
