"""A classroom: one presenter, any number of followers who mirror the presenter's view.

Plain Python, no GUI: each browser tab joins with two callbacks (the presenter's view, the
classroom's status). The presenter is guarded by a short code printed at server start (or, with
`--presenter`, the first tab from this machine). The presenter's `publish` only stores the view and
wakes a delivery thread, so it costs the same with 30 followers as with none. Each follower has a
mailbox that keeps only the latest view: a follower still busy evaluating the last one skips
straight to the newest, so a fast slider never builds a queue and nothing is recomputed for it.
"""

from __future__ import annotations

import hmac
import logging
import secrets
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

from explorer.dynamics.evaluation import Options
from explorer.teaching.class_results import clean_label

log = logging.getLogger("explorer.teaching.classroom")

CODE_ALPHABET = "ABCDEFGHJKLMNPQRSTUVWXYZ23456789"  # no 0/O, 1/I
CODE_LENGTH = 6
MAX_CODE_ATTEMPTS = 5
LOOPBACK = ("127.0.0.1", "::1", "localhost")


@dataclass(frozen=True)
class SharedView:
    """What a follower mirrors: the presenter's posture, options, quantity, selected muscle, trial frame
    and camera (plus the lesson caption on screen, if any)."""

    posture: tuple[float, ...]  # theta0..theta3, pelvic tilt (deg)
    options: Options = Options()
    quantity: str = "Support potential"
    muscle: str = ""
    trial_frame: int | None = None
    camera: tuple | None = None  # (position, look_at, up), each (3,) in the scene frame
    caption: str | None = None


@dataclass(frozen=True)
class Status:
    """The classroom as one tab sees it."""

    presenter: bool  # is there a presenter
    you_present: bool
    following: bool
    followers: int  # how many tabs follow the presenter
    poll: object | None = None  # predict_reveal.PollView while a question is open or revealed


@dataclass
class _Member:
    on_view: Callable[[SharedView], None]
    on_status: Callable[[Status], None]
    address: str = ""
    label: str = ""  # the anonymous label this tab chose (the class's results name students by it only)
    following: bool = False
    bad_codes: int = 0
    pending_view: SharedView | None = None
    pending_status: Status | None = None
    draining: bool = False
    delivered: int = field(default=0)


def deliver(client, *calls) -> int:
    """Each (callback, value) with a value, in order (a tab's status before its view); a failing callback is
    logged, never raised: one tab's failure never stops the others. How many were delivered."""
    n = 0
    for fn, arg in calls:
        if arg is None:
            continue
        try:
            fn(arg)
            n += 1
        except Exception:  # noqa: BLE001
            log.exception("classroom: delivering to %s failed", client)
    return n


def wait_drained(lock, mailboxes, timeout: float) -> bool:
    """Wait (at most `timeout` s) until none of `mailboxes()` (each with a `draining` flag, read under `lock`)
    is being drained."""
    import time

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        with lock:
            if not any(b.draining for b in mailboxes()):
                return True
        time.sleep(0.005)
    return False


def new_code() -> str:
    return "".join(secrets.choice(CODE_ALPHABET) for _ in range(CODE_LENGTH))


class Classroom:
    """The hub. `workers` delivery threads (default 1: the followers' evaluations then share one core's
    worth of the interpreter, and the presenter's own tab keeps the rest); `workers=0` delivers inline
    (tests)."""

    def __init__(self, code: str | None = None, presenter_from_loopback: bool = False, workers: int = 1):
        self.code = code or new_code()
        self.presenter_from_loopback = presenter_from_loopback
        self._members: dict[object, _Member] = {}
        self._presenter = None
        self._view: SharedView | None = None
        self._poll = None
        self._asked: list = []  # every poll of the present presenter's session (its results), gone with it
        self._lock = threading.RLock()
        self._pool = ThreadPoolExecutor(workers, thread_name_prefix="classroom") if workers else None

    # ------------------------------------------------------------ membership
    def join(self, client, on_view: Callable[[SharedView], None], on_status: Callable[[Status], None], address: str = "",
             label: str = ""):
        with self._lock:
            self._members[client] = _Member(on_view, on_status, address or "", clean_label(label))
            claim = (self.presenter_from_loopback and self._presenter is None
                     and (address or "").split("%")[0] in LOOPBACK)
            if claim:
                self.presenter_from_loopback = False  # only the first tab from this machine
                self._presenter = client
        self._notify_all()

    def leave_classroom(self, client):
        """The tab closed: forget it (and the presenter role if it held it)."""
        with self._lock:
            self._members.pop(client, None)
            if self._presenter == client:
                self._end_session()  # an open question ends with its presenter
        self._notify_all()

    def claim(self, client, code: str) -> bool:
        """Become the presenter with the server's code (a correct code also takes over from a tab that
        has the role, e.g. after the teacher reloads). After MAX_CODE_ATTEMPTS wrong codes a tab is refused."""
        with self._lock:
            m = self._members.get(client)
            if m is None or m.bad_codes >= MAX_CODE_ATTEMPTS:
                return False
            given = str(code or "").strip().upper()[:64]
            if not hmac.compare_digest(given.encode(), self.code.encode()):
                m.bad_codes += 1
                return False
            if self._presenter != client:
                self._end_session()
            self._presenter = client
            m.following = False
        self._notify_all()
        return True

    def resign(self, client):
        with self._lock:
            if self._presenter == client:
                self._end_session()
        self._notify_all()

    def _end_session(self):
        """The presenter's session ends (left, resigned, taken over): its question and its results go."""
        self._presenter = self._poll = None
        self._asked = []

    def set_label(self, client, label: str) -> str:
        """The anonymous label a tab chose for the results (cleaned; picks made later carry it)."""
        with self._lock:
            m = self._members.get(client)
            if m is None:
                return ""
            m.label = clean_label(label)
            return m.label

    def results(self, client) -> tuple:
        """The polls asked in this presenter's session, oldest first: for the presenter only."""
        with self._lock:
            return tuple(self._asked) if self.is_presenter(client) else ()

    def is_presenter(self, client) -> bool:
        return self._presenter is not None and self._presenter == client

    @property
    def presenter(self):
        """The presenting tab's key (None: nobody presents)."""
        return self._presenter

    def members(self) -> list:
        with self._lock:
            return list(self._members)

    # ------------------------------------------------------------ following
    def follow(self, client) -> bool:
        """Mirror the presenter from now on; the latest view arrives at once. False for the presenter."""
        with self._lock:
            m = self._members.get(client)
            if m is None or self.is_presenter(client):
                return False
            m.following = True
            if self._view is not None:
                self._post(client, m, view=self._view)
        self._notify_all()
        return True

    def unfollow(self, client):
        """Explore alone: keep the current view, stop mirroring."""
        with self._lock:
            m = self._members.get(client)
            if m is not None:
                m.following = False
        self._notify_all()

    def is_following(self, client) -> bool:
        m = self._members.get(client)
        return bool(m and m.following)

    def follower_count(self) -> int:
        with self._lock:
            return sum(m.following for c, m in self._members.items() if c != self._presenter)

    # ------------------------------------------------------------ the presenter's view
    def publish(self, client, view: SharedView) -> bool:
        """The presenter's view changed. Cheap: stores it and posts it to the followers' mailboxes."""
        with self._lock:
            if not self.is_presenter(client):
                return False
            self._view = view
            for c, m in self._members.items():
                if m.following and c != client:
                    self._post(c, m, view=view)
        return True

    @property
    def view(self) -> SharedView | None:
        return self._view

    # ------------------------------------------------------------ predict, then reveal
    def set_poll(self, client, poll) -> bool:
        """The presenter opens (a predict_reveal.Poll), reveals (the same object, revealed) or ends (None) a poll."""
        with self._lock:
            if not self.is_presenter(client):
                return False
            if poll is not None and not any(p is poll for p in self._asked):
                self._asked.append(poll)
            self._poll = poll
        self._notify_all()
        return True

    def reveal(self, client) -> bool:
        """The presenter reveals the open poll's answer (from the values at the posture it was asked at)."""
        with self._lock:
            if not self.is_presenter(client) or self._poll is None:
                return False
            self._poll.reveal()
        self._notify_all()
        return True

    @property
    def poll(self):
        return self._poll

    def pick(self, client, muscle: str):
        """A student's pick for the open poll (predict_reveal.Poll.pick raises on a bad one)."""
        with self._lock:
            if self._poll is None or client not in self._members or self.is_presenter(client):
                return False
            self._poll.pick(client, muscle, self._members[client].label or None)
        self._notify_all()
        return True

    # ------------------------------------------------------------ delivery
    def status(self, client) -> Status:
        with self._lock:
            m = self._members.get(client)
            poll = self._poll.view(client) if self._poll is not None else None
            return Status(self._presenter is not None, self.is_presenter(client), bool(m and m.following),
                          self.follower_count(), poll)

    def _notify_all(self):
        with self._lock:
            for c, m in self._members.items():
                self._post(c, m, status=self.status(c))

    def _post(self, client, m: _Member, view: SharedView | None = None, status: Status | None = None):
        """Leave the latest view/status in a member's mailbox; start draining it unless already draining."""
        if view is not None:
            m.pending_view = view
        if status is not None:
            m.pending_status = status
        if m.draining:
            return
        m.draining = True
        if self._pool is None:
            self._drain(client, m)
        else:
            self._pool.submit(self._drain, client, m)

    def _drain(self, client, m: _Member):
        while True:
            with self._lock:
                view, status = m.pending_view, m.pending_status
                m.pending_view = m.pending_status = None
                if view is None and status is None:
                    m.draining = False
                    return
                if view is not None and not m.following:
                    view = None  # left while the view was on its way
            m.delivered += deliver(client, (m.on_status, status), (m.on_view, view))

    def flush(self, timeout: float = 5.0) -> bool:
        """Wait until every mailbox is empty (tests, shutdown)."""
        return wait_drained(self._lock, self._members.values, timeout)

    def close(self):
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
