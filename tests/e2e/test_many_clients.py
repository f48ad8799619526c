"""End to end under load: K browser tabs on one server, each with its own posture, no cross-talk.

The server runs in this process (not launch.py) so the test can read its per-update timer (`App.timing`,
the one scripts/bench_gui.py reports). The browser part runs in a worker thread with its own Playwright,
so it cannot clash with the session-wide browser fixture; one Chromium, one context per tab.
"""

from __future__ import annotations

import logging
import os
import statistics
import threading
import time

import pytest
from conftest import CHROMIUM, CHROMIUM_ARGS, free_port
from helpers import derived_angles, set_slider_number

pytestmark = pytest.mark.serial  # measures time or load: run alone (bash scripts/test.sh)

K = 8
VIEWPORT = {"width": 480, "height": 360}
BUDGET_S = 75.0  # the whole browser part on a quiet 2-core machine, hard stop (scaled by load_factor())
MAX_FACTOR = 6.0  # a machine this busy gets at most 6 x the budget (7.5 min): a hang still fails
THETA1 = [-2.0 - 4.0 * k for k in range(K)]  # distinct, inside Table 1 (-40..0): ankle = -theta1 = 2..30


class _Errors(logging.Handler):
    def __init__(self):
        super().__init__(logging.ERROR)
        self.records = []

    def emit(self, record):
        self.records.append(record)


def load_factor() -> float:
    """How much slower than a quiet machine this one is now: the runnable processes per core over the last
    minute (os.getloadavg), measured before the test starts its own browser; 1 on a quiet machine."""
    try:
        busy = os.getloadavg()[0] / (os.cpu_count() or 1)
    except OSError:  # no load average on this platform
        busy = 1.0
    return min(MAX_FACTOR, max(1.0, busy))


def _settled(timing, quiet_s=0.5, limit_s=10.0):
    """Wait until the server's update timer has not grown for `quiet_s` (the tabs' first renders done)."""
    end, n, since = time.perf_counter() + limit_s, len(timing), time.perf_counter()
    while time.perf_counter() < end:
        time.sleep(0.05)
        if len(timing) != n:
            n, since = len(timing), time.perf_counter()
        elif time.perf_counter() - since >= quiet_s:
            return


def _percentile(xs, p):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(p / 100 * len(xs)))]


def _drive(url, out, stop_at, timing, factor):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        try:
            ctxs = [browser.new_context(viewport=VIEWPORT) for _ in range(K)]
            pages = [c.new_page() for c in ctxs]
            for pg in pages:
                pg.set_default_timeout(30000 * factor)
                pg.goto(url, wait_until="commit")
            for pg in pages:  # every tab connected and its side panel drawn
                pg.wait_for_function("() => document.body.innerText.includes('foot position')",
                                     timeout=max(1000, int((stop_at - time.perf_counter()) * 1000)))
            out["connected_s"] = time.perf_counter() - out["t0"]
            _settled(timing)  # the tabs' first side-panel renders done: what follows is slider moves only
            out["mark"] = len(timing)
            # two rounds of slider moves on every tab (load), the last one leaving each tab at its own theta1
            for rnd in range(2):
                for k, pg in enumerate(pages):
                    if time.perf_counter() > stop_at:
                        raise TimeoutError("many-clients test over its time budget")
                    v = THETA1[k] if rnd == 1 else THETA1[(k + 3) % K]
                    set_slider_number(pg.locator("[role=slider]").first, v)
            for k, pg in enumerate(pages):
                want = -THETA1[k]
                pg.wait_for_function(
                    "w => { const m = document.body.innerText.match(/^ankle\\s+(-?\\d+)/m); return m && +m[1] === w; }",
                    arg=want, timeout=max(1000, int((stop_at - time.perf_counter()) * 1000)))
            time.sleep(0.5)  # anything late (a stray update from another tab) would show now
            out["ankle"] = [derived_angles(pg).get("ankle") for pg in pages]
            out["text"] = [pg.inner_text("body") for pg in pages]
            for c in ctxs:
                c.close()
        finally:
            browser.close()


def test_many_clients_each_keep_their_posture(tmp_path):
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"{CHROMIUM} not installed")
    pytest.importorskip("playwright")
    import explorer
    from explorer.app.server import App

    errors = _Errors()
    logging.getLogger("explorer.app").addHandler(errors)
    app = App(explorer.load_model(), host="127.0.0.1", port=free_port(), exports_dir=str(tmp_path / "exports"))
    try:
        app.cache.grid(explorer.Options())
        factor = load_factor()
        budget = BUDGET_S * factor
        out = {"t0": time.perf_counter()}
        stop_at = out["t0"] + budget
        app.timing.clear()
        fail = []

        def run():
            try:
                _drive(app.url, out, stop_at, app.timing, factor)
            except BaseException as e:  # noqa: BLE001 - reported by the test thread
                fail.append(e)

        th = threading.Thread(target=run, daemon=True, name="many-clients")
        th.start()
        th.join(budget + 20)
        assert not th.is_alive(), "the browser part did not finish in time"
        if fail:
            raise fail[0]
        timing = list(app.timing)
        elapsed = time.perf_counter() - out["t0"]
        assert out["ankle"] == [-t for t in THETA1], f"cross-talk or lost updates: {out['ankle']}"
        for k, text in enumerate(out["text"]):
            assert " failed" not in text, f"tab {k}: an error notification: {text[text.find(' failed') - 60:][:200]}"
        assert not errors.records, f"server errors: {[r.getMessage()[:200] for r in errors.records]}"
        moves = [t * 1e3 for t in timing[out["mark"]:]]
        assert len(moves) >= 2 * K, f"{len(moves)} server-side updates for {2 * K} slider moves"

        def stats(ms):
            return (f"median {statistics.median(ms):.1f} ms, p95 {_percentile(ms, 95):.1f} ms, max {max(ms):.1f} ms "
                    f"(n={len(ms)})")

        print(f"\n{K} tabs ({VIEWPORT['width']}x{VIEWPORT['height']}), all connected in {out['connected_s']:.1f} s, "
              f"whole test {elapsed:.1f} s (budget {budget:.0f} s: load factor {factor:.1f})\n"
              "  server-side update (evaluate + scene + live text), slider moves with "
              f"{K} tabs open: {stats(moves)}\n  while connecting: {stats([t * 1e3 for t in timing[:out['mark']]])}")
    finally:
        logging.getLogger("explorer.app").removeHandler(errors)
        app.server.stop()
