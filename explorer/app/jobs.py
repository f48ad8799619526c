"""Small concurrency helpers for the panels: failures shown once in the tab, slow redraws coalesced (uploads:
upload_answers)."""

from __future__ import annotations

import contextlib
import logging
import threading
import time
import traceback

from explorer.app.budget import BUDGET, Cancelled

log = logging.getLogger("explorer.app")
REPEAT_WINDOW_S = 8.0


class Reporter:
    """Shows a failure in the tab as a one-line notification (once per repeat window) and logs it; the
    server keeps serving. `guard(what, fn, *a)` runs fn and reports instead of raising."""

    def __init__(self, client):
        self.client = client
        self._last = (None, 0.0)

    def __call__(self, what: str, e: BaseException):
        cid = getattr(self.client, "client_id", "?")
        log.error("client %s: %s failed: %s\n%s", cid, what, e, "".join(traceback.format_exception(e)))
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        now = time.monotonic()
        if self._last[0] == (what, msg) and now - self._last[1] < REPEAT_WINDOW_S:
            return  # the same failure again (e.g. on every slider move): shown once already
        self._last = ((what, msg), now)
        try:
            self.client.add_notification(f"{what} failed", msg, color="red", auto_close_seconds=8.0)
        except Exception:  # noqa: BLE001
            pass

    def guard(self, what: str, fn, *a, **k):
        try:
            return fn(*a, **k)
        except Exception as e:  # noqa: BLE001 - every failure is shown and logged
            self(what, e)
            return None


def one_at_a_time(fn):
    """`fn` for widget callbacks that read the widgets' values: viser runs each update's callback in its thread
    pool, so two can run at once and finish out of order (an older slider value shown last, or sent back to
    the slider being moved). Wrapped, they run one at a time, and the last to run reads the newest values.
    Re-entrant: a value set inside the callback runs the widgets' callbacks at once, in the same thread."""
    lock = threading.RLock()

    def serial(*a, **k):
        with lock:
            return fn(*a, **k)

    return serial


class Quiet:
    """Echoes ignored in one thread only: a widget value set from the server runs the widget's callbacks at once,
    in the setting thread (viser), so `with quiet:` around the setting marks them as echoes (`if quiet:` is
    true there), while a user's move arriving meanwhile in viser's other threads still counts. Nests."""

    def __init__(self):
        self._depth = threading.local()

    def __bool__(self):
        return getattr(self._depth, "n", 0) > 0

    def __enter__(self):
        self._depth.n = getattr(self._depth, "n", 0) + 1
        return self

    def __exit__(self, *exc):
        self._depth.n -= 1
        return False


PACE_S = 1.0  # while the posture keeps moving, a side-panel figure or table is redrawn at most this often


class Latest:
    """Run `fn(*args)` for the newest request only, `delay` seconds after the last one (a burst of slider
    moves redraws a figure once), and at most once per `pace` seconds (moves slower than `delay` apart
    would otherwise redraw after every move: each redraw is images and tables the browser re-renders
    while it draws the 3D view). One worker thread per burst; calls never overlap."""

    def __init__(self, fn, delay: float, report, what: str, alive=None, pace: float = PACE_S, gated=True, daemon=True):
        self.fn, self.delay, self.report, self.what, self.pace = fn, delay, report, what, pace
        # daemon=False: a worker that may be inside a long C++ drawing (matplotlib) is joined at exit, never
        # frozen mid-call while the interpreter finalises (that crashed the process at exit, SIGSEGV/abort)
        self.daemon = daemon
        self.gated = gated  # inside the redraw budget every tab's redraws share (BUDGET)
        self.alive = alive or (lambda: True)  # False once the tab is gone: pending redraws are dropped
        self._lock = threading.Lock()
        self._args = None
        self._at = 0.0
        self._ran = -float("inf")  # when the last call started (monotonic)
        self._busy = False

    def request(self, *args):
        with self._lock:
            self._args, self._at = args, time.monotonic() + self.delay
            if self._busy:
                return
            self._busy = True
        threading.Thread(target=self._work, daemon=self.daemon).start()

    def _work(self):
        while True:
            with self._lock:
                wait = max(self._at, self._ran + self.pace) - time.monotonic()
                if wait <= 0 and self._args is None:
                    self._busy = False
                    return
            if wait > 0:
                time.sleep(wait)
                continue
            try:
                gate = BUDGET.slot(cancelled=lambda: not self.alive()) if self.gated else contextlib.nullcontext()
                with gate:  # gated: every tab's paced redraws share the budget's slots
                    with self._lock:
                        args, self._args = self._args, None
                    if args is None or not self.alive():
                        continue
                    self._ran = time.monotonic()
                    try:
                        self.fn(*args)
                    except Exception as e:  # noqa: BLE001
                        self.report(self.what, e)
            except Cancelled:
                with self._lock:
                    self._args, self._busy = None, False
                return


class AfterQuiet(Latest):
    """Run `fn()` once, `delay` seconds after the last `request()` (a burst of requests runs it once, after
    the burst): a Latest without pace, outside the redraw budget."""

    def __init__(self, fn, delay: float, report, what: str):
        super().__init__(fn, delay, report, what, pace=0.0, gated=False)


def in_background(client, button, title: str, detail: str, what: str, fn, report):
    """Run fn in a thread behind a loading notification, `button` disabled meanwhile."""
    def job():
        note = client.add_notification(title, detail, loading=True, with_close_button=False)
        try:
            fn()
        except Exception as e:  # noqa: BLE001
            report(what, e)
        finally:
            note.remove()
            button.disabled = False

    button.disabled = True
    threading.Thread(target=job, daemon=True).start()
