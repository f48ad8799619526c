"""Every upload answered: each file a tab uploads (model, trial, GRF, lesson, session) gets exactly one
answer in that tab, a notification naming the file as the user named it: loaded, refused with the
reason, or busy.

A tab's uploads are read one at a time, in arrival order, on two upload workers shared by every tab
(never on viser's callback threads, which every tab's slider messages need): a classroom of hostile
files delays only other uploads, and one tab never changes its model from two threads at once. While
BUSY_AFTER of a tab's uploads are waiting or being read, or while those would keep a further one waiting for
its answer more than ANSWER_WITHIN_S (as long as uploads take lately), it is answered at once:
"busy: N uploads of this tab are still being read, try again".

viser sets an upload button's value and then hands its callback an event that only points at the
button: by the time the callback reads the value, the next upload may have replaced it (uploads sent
back to back were answered under another file's name, or twice, and some never). viser_door.upload_files
keeps every file as viser sets it, so each callback takes its own.
"""

from __future__ import annotations

import logging
import threading
import time
import weakref
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from pathlib import PurePosixPath

from explorer.app import viser_door

log = logging.getLogger("explorer.app")
BUSY_AFTER = 4  # uploads of one tab waiting or being read; more are answered "busy" at once
ANSWER_WITHIN_S = 2.0  # an upload that would wait longer than this for its answer is answered "busy" at once
_workers = ThreadPoolExecutor(max_workers=2, thread_name_prefix="upload")  # app/uploads reads 2 at once
_tabs: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # tab state -> its Uploads
_tabs_lock = threading.Lock()


class _ReadTime:
    """How long an upload takes to read and take in, lately: the longest of every tab's last 8 (s)."""

    def __init__(self, start: float = 0.5):
        self.seconds, self._recent, self._lock = start, deque(maxlen=8), threading.Lock()

    def add(self, seconds: float) -> None:
        with self._lock:
            self._recent.append(seconds)
            self.seconds = max(self._recent)


READ_TIME = _ReadTime()


def answer_uploads(button, state, client, kind: str, read, loaded: str | None = None, refused: str | None = None):
    """Answer every file uploaded through `button` of the tab whose state is `state` (see Uploads.button): the
    tab's uploads of every button share one queue."""
    with _tabs_lock:
        u = _tabs.get(state)
        if u is None:
            ref = weakref.ref(state)  # the queue must not keep the tab's state alive (a weak key's value)
            u = _tabs[state] = Uploads(client, closed=lambda: ref() is None or bool(getattr(ref(), "closed", False)))
    u.button(button, kind, read, loaded, refused)
    return u


class Refused(Exception):
    """An upload refused for a reason the user can act on (the message: one line, without the file name)."""


def file_name(f) -> str:
    """The file's own name as the user gave it (folders dropped), for the answer."""
    name = PurePosixPath(str(getattr(f, "name", "") or "").replace("\\", "/")).name
    return name[:120] or "(no name)"


class Uploads:
    """One tab's uploads: its queue and its answers (`client.add_notification`)."""

    def __init__(self, client, closed=lambda: False):
        self.client, self.closed = client, closed
        self._lock = threading.Lock()
        self._queue: deque = deque()
        self._running = False  # a worker has (or is about to have) this tab's next upload
        self._reading = 0  # 1 while one of them is being read
        self._started = 0.0  # when it began (monotonic)

    def button(self, button, kind: str, read, loaded: str | None = None, refused: str | None = None):
        """Answer every file uploaded through `button`: `read(file)` takes it into the tab and returns the
        rest of the "loaded" line (e.g. "54 muscles"); it raises explorer.InputError / ModelError / Refused
        (or ValueError) to refuse it. Titles: `loaded` ("<kind> loaded"), `refused` ("<kind> not loaded")."""
        take = viser_door.upload_files(button)
        titles = (loaded or f"{kind} loaded", refused or f"{kind} not loaded")
        button.on_upload(lambda _event: self.arrived(take(), read, titles))

    def pending(self) -> int:
        """This tab's uploads waiting or being read."""
        with self._lock:
            return len(self._queue) + self._reading

    def expected_wait(self) -> float:
        """Seconds until this tab's waiting and current uploads are read, as uploads take lately (under the lock)."""
        typical = READ_TIME.seconds
        current = max(0.0, typical - (time.monotonic() - self._started)) if self._reading else 0.0
        return current + len(self._queue) * typical

    def arrived(self, f, read, titles):
        name = file_name(f)
        with self._lock:
            n = len(self._queue) + self._reading
            busy = n >= BUSY_AFTER or (n > 0 and self.expected_wait() + READ_TIME.seconds > ANSWER_WITHIN_S)
            if not busy:
                self._queue.append((f, name, read, titles))
                start, self._running = not self._running, True
        if busy:
            log.info("upload %s: busy (%d of this tab's uploads being read)", name, n)
            return self._answer(titles[1], f"{name}: busy: {n} uploads of this tab are still being read, "
                                           "try again", "yellow")
        if start:
            _workers.submit(self._next)

    def _next(self):
        """Read the oldest waiting upload; then queue the next one behind the other tabs' (no tab holds a worker)."""
        with self._lock:
            f, name, read, titles = self._queue.popleft()
            self._reading, self._started = 1, time.monotonic()
        try:
            self._read(f, name, read, titles)
            READ_TIME.add(time.monotonic() - self._started)
        finally:
            with self._lock:
                self._reading = 0
                more = self._running = bool(self._queue)
            if more:
                _workers.submit(self._next)

    def _read(self, f, name, read, titles):
        if self.closed():
            return
        from explorer.errors import InputError, ModelError

        try:
            detail = read(f)
        except (InputError, ModelError, Refused, ValueError) as e:
            msg = str(e).splitlines()[0] if str(e) else type(e).__name__
            log.info("upload %s refused: %s", name, msg)
            return self._answer(titles[1], msg if msg.startswith(name) else f"{name}: {msg}", "red")
        except Exception as e:  # noqa: BLE001 - a bug: logged with its traceback, and the tab still told
            log.exception("upload %s: reading failed", name)
            return self._answer(titles[1], f"{name}: not read ({type(e).__name__}: {str(e)[:120]})", "red")
        self._answer(titles[0], f"{name}: {detail}" if detail else name, None)

    def _answer(self, title, body, color):
        if self.closed():
            return
        try:
            self.client.add_notification(title, body.replace("\n", " "), color=color, auto_close_seconds=10.0)
        except Exception:  # noqa: BLE001 - the tab went away meanwhile
            log.info("upload answer not delivered: %s", body)
