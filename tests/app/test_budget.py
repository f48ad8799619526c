"""explorer/app/budget.py: redraws one at a time, first come first served, paced while several tabs move."""

from __future__ import annotations

import threading
import time

import pytest

from explorer.app.budget import Budget

pytestmark = pytest.mark.serial  # measures time or load: run alone (bash scripts/test.sh)


def run_jobs(b, n, work_s):
    spans, order = [], []
    lock = threading.Lock()

    def job(k):
        with b.slot(timeout=30):
            t0 = time.monotonic()
            time.sleep(work_s)
            with lock:
                spans.append((t0, time.monotonic()))
                order.append(k)

    ths = []
    for k in range(n):
        th = threading.Thread(target=job, args=(k,))
        th.start()
        ths.append(th)
        time.sleep(0.01)  # arrival order 0, 1, 2, ...
    for th in ths:
        th.join(60)
    return sorted(spans), order


def test_one_at_a_time_in_arrival_order_back_to_back_when_nobody_moves():
    b = Budget(share=0.25)
    t = time.monotonic()
    spans, order = run_jobs(b, 5, 0.05)
    assert order == list(range(5))
    assert all(a[1] <= b_[0] + 1e-3 for a, b_ in zip(spans, spans[1:]))  # never overlapping
    assert time.monotonic() - t < 5 * 0.05 + 1.0  # no pacing


def test_paced_to_its_share_while_several_tabs_move():
    b = Budget(share=0.25, moving_s=30)
    for tab in range(3):
        b.moving(tab)
    spans, _ = run_jobs(b, 4, 0.05)
    gaps = [nxt[0] - cur[1] for cur, nxt in zip(spans, spans[1:])]
    assert min(gaps) >= 0.05 * 3 * 0.9, gaps  # 0.05 s of work -> 0.15 s closed


def test_one_mover_is_not_paced():
    b = Budget(share=0.25, moving_s=30)
    b.moving("only")
    spans, _ = run_jobs(b, 3, 0.05)
    gaps = [nxt[0] - cur[1] for cur, nxt in zip(spans, spans[1:])]
    assert max(gaps) < 0.1, gaps


def test_movers_expire_and_forget():
    now = [0.0]
    b = Budget(moving_s=1.0, clock=lambda: now[0])
    b.moving("a")
    b.moving("b")
    assert b.movers() == 2
    b.forget("a")
    assert b.movers() == 1
    now[0] = 5.0
    assert b.movers() == 0


class Held:
    """Someone holds the gate until release()."""

    def __init__(self, b):
        held, self._release = threading.Event(), threading.Event()

        def hold():
            with b.slot():
                held.set()
                self._release.wait(10)

        self.th = threading.Thread(target=hold)
        self.th.start()
        held.wait(5)

    def release(self):
        self._release.set()
        self.th.join(5)


def test_timeout_leaves_the_queue_clean():
    b = Budget()
    h = Held(b)
    with pytest.raises(TimeoutError):
        with b.slot(timeout=0.1):
            pass
    h.release()
    with b.slot(timeout=2):  # the gate still opens
        pass


def test_cancelled_while_waiting():
    from explorer.app.budget import Cancelled

    b = Budget()
    h = Held(b)
    gone = threading.Event()
    threading.Timer(0.1, gone.set).start()
    t = time.monotonic()
    with pytest.raises(Cancelled):
        with b.slot(cancelled=gone.is_set):
            pass
    assert time.monotonic() - t < 2
    h.release()


def test_the_share_falls_as_the_class_grows():
    b = Budget(share=0.25)
    assert b.share_for(0) == b.share_for(1) == 1.0  # one tab, or none: not paced
    assert b.share_for(2) == b.share_for(5) == 0.25
    assert b.share_for(10) == pytest.approx(0.125)
    assert b.share_for(30) == pytest.approx(0.08)  # never below MIN_SHARE
    assert [b.share_for(n) for n in range(2, 40)] == sorted((b.share_for(n) for n in range(2, 40)), reverse=True)
