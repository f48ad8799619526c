"""One budget for the slow redraws of every tab (side-panel figures), so that posture updates stay fast
when a classroom drags sliders at once.

Redraws pass a FIFO gate one at a time. While more than one tab's posture is changing (tabs report each
posture update with `moving(tab)`), a redraw that took d seconds closes the gate for another
d (1 - share) / share seconds: the redraws of all tabs together then take at most `share` of the time,
and each tab's figures catch up at a rate that falls as the class grows. Beyond FULL_SHARE_MOVERS moving
tabs the share itself falls (30 tabs: 8 %): the posture text and scene of every tab come first. With one
tab moving, or none, redraws run back to back. A redraw is always of the newest state (callers take their arguments after
passing the gate), so nothing is drawn twice.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from contextlib import contextmanager

SHARE = 0.25  # of the time, for redraws, while several tabs move ...
FULL_SHARE_MOVERS = 5  # ... up to this many; beyond, the share falls in proportion (a class: every posture
MIN_SHARE = 0.08  # update costs the one Python process more than any figure), to no less than this
MOVING_S = 0.6  # a tab counts as moving this long after its last posture update
POLL_S = 0.5  # a waiting redraw checks this often whether it is still wanted (its tab open) or timed out


class Cancelled(Exception):
    """The redraw is no longer wanted."""


class Budget:
    def __init__(self, share: float = SHARE, moving_s: float = MOVING_S, clock=time.monotonic):
        self.share, self.moving_s, self.clock = share, moving_s, clock
        self._lock = threading.Lock()
        self._queue: deque = deque()
        self._busy = False
        self._open_at = 0.0
        self._moving: dict = {}  # tab -> last posture update (clock)

    def moving(self, tab) -> None:
        """Tab `tab` just updated its posture."""
        self._moving[tab] = self.clock()

    def forget(self, tab) -> None:
        self._moving.pop(tab, None)

    def share_for(self, movers: int) -> float:
        """The share of the time redraws get while `movers` tabs move (1: not paced)."""
        if movers <= 1:
            return 1.0
        return max(min(MIN_SHARE, self.share), self.share * min(1.0, FULL_SHARE_MOVERS / movers))

    def movers(self) -> int:
        now = self.clock()
        for k, t in list(self._moving.items()):
            if now - t > self.moving_s:
                self._moving.pop(k, None)
        return len(self._moving)

    @contextmanager
    def slot(self, timeout: float | None = None, cancelled=None):
        """Hold the gate for one redraw (first come, first served). TimeoutError past `timeout` s; Cancelled
        as soon as `cancelled()` is true while waiting (checked every POLL_S s: e.g. its tab closed).

        Each waiting redraw sleeps on its own event, woken only when it reaches the head of the queue or
        the gate is released while it is there: 30 tabs moving keep ~150 redraws waiting here (five
        panels each), which a shared condition woke all at every release and every 0.25 s."""
        ticket = threading.Event()
        end = None if timeout is None else self.clock() + timeout
        with self._lock:
            self._queue.append(ticket)
        try:
            while True:
                ticket.clear()  # a wake-up from here on is seen by the wait below
                with self._lock:
                    head = self._queue[0] is ticket
                    wait = self._open_at - self.clock()
                    if head and not self._busy and wait <= 0:
                        self._queue.popleft()
                        self._busy = True
                        break
                now = self.clock()
                if end is not None and now >= end:
                    raise TimeoutError("redraw budget: waited too long")
                if cancelled is not None and cancelled():
                    raise Cancelled()
                pause = wait if head and not self._busy else POLL_S  # the head waits for the gate to open
                ticket.wait(max(0.005, min(pause, POLL_S, float("inf") if end is None else end - now)))
        except BaseException:
            with self._lock:
                was_head = bool(self._queue) and self._queue[0] is ticket
                self._queue.remove(ticket)
                if was_head and self._queue:
                    self._queue[0].set()
            raise
        t0 = self.clock()
        try:
            yield
        finally:
            d = self.clock() - t0
            share = self.share_for(self.movers())
            pause = d * (1 - share) / share
            with self._lock:
                self._busy = False
                self._open_at = self.clock() + pause
                if self._queue:
                    self._queue[0].set()  # only the next in line wakes (at the gate's opening)

BUDGET = Budget()
