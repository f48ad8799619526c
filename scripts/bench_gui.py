#!/usr/bin/env python
"""GUI latency benchmark, in a real (headless) browser on loopback.

Reports
  1. server-side time per posture update (evaluate one posture + scene + live text), from the app's own timer;
  2. browser input -> updated page: a key press on a slider thumb until the derived-angle text has changed
     and the next animation frame has been drawn (scene messages precede the text in each update);
  3. the same latency for one tab while K-1 other tabs are connected and all being updated at ~10 Hz each.

    python scripts/bench_gui.py [--presses 60] [--clients 10]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "e2e"))
sys.path.insert(0, str(ROOT))  # conftest imports tests.support

from conftest import CHROMIUM, CHROMIUM_ARGS, free_port  # noqa: E402

import explorer  # noqa: E402
from explorer.app.server import App  # noqa: E402

TEXT_JS = "() => { const m = document.body.innerText.match(/^ankle\\s+(-?\\d+)/m); return m ? m[1] : null; }"


def stats(xs, unit="ms", scale=1e3):
    xs = sorted(x * scale for x in xs)
    if not xs:
        return "n/a"
    p95 = xs[min(len(xs) - 1, int(0.95 * len(xs)))]
    return f"median {statistics.median(xs):.1f} {unit}, p95 {p95:.1f} {unit}, max {xs[-1]:.1f} {unit} (n={len(xs)})"


def open_page(ctx, url, w=1280, h=800):
    pg = ctx.new_page()
    pg.set_viewport_size({"width": w, "height": h})
    pg.goto(url)
    pg.wait_for_selector("[role=slider]", timeout=60000)
    pg.wait_for_function("() => document.body.innerText.includes('foot position')", timeout=60000)
    return pg


def browser_cpu_ms(profile_dir):
    """CPU time (ms) used so far by this browser's GPU process (software WebGL draws there) and renderers:
    a figure of the drawing cost that a loaded machine inflates far less than wall-clock latency."""
    out = {"gpu": 0, "renderer": 0}
    for d in Path("/proc").glob("[0-9]*"):
        try:
            cmd = (d / "cmdline").read_text()
            if profile_dir not in cmd:
                continue
            kind = "gpu" if "--type=gpu-process" in cmd else "renderer" if "--type=renderer" in cmd else None
            st = (d / "stat").read_text().rsplit(")", 1)[1].split()
            if kind:
                out[kind] += (int(st[11]) + int(st[12])) * 1000 / os.sysconf("SC_CLK_TCK")
        except OSError:
            pass
    return out


def drive(page, presses, slider=0):
    """Key presses on theta1 (its ankle angle = -theta1 changes each time); returns latencies (s)."""
    thumb = page.locator("[role=slider]").nth(slider)
    thumb.focus()
    out = []
    for k in range(presses):
        before = page.evaluate(TEXT_JS)
        key = "ArrowLeft" if k % 2 == 0 else "ArrowRight"
        t0 = time.perf_counter()
        page.keyboard.press(key)
        page.wait_for_function(f"(b) => ({TEXT_JS})() !== b", arg=before, polling="raf", timeout=10000)
        page.evaluate("() => new Promise(r => requestAnimationFrame(() => r()))")
        out.append(time.perf_counter() - t0)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--presses", type=int, default=60)
    ap.add_argument("--clients", type=int, default=10)
    ap.add_argument("--no-bones", action="store_true", help="hide the bone meshes (software WebGL is fill-bound)")
    ap.add_argument("--opaque-bones", action="store_true", help="3D view > Opaque bones (one pass, not two)")
    a = ap.parse_args()
    from playwright.sync_api import sync_playwright

    port = free_port()
    app = App(explorer.load_model(), port=port, exports_dir=tempfile.mkdtemp())
    app.cache.grid(explorer.Options())
    url = f"http://127.0.0.1:{port}/"
    with sync_playwright() as pw, tempfile.TemporaryDirectory() as prof:
        ctx = pw.chromium.launch_persistent_context(prof, executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        page = open_page(ctx, url)
        time.sleep(2)
        for t in app.tabs.values():
            if a.no_bones:
                t.scene.set_bones_visible(False)
            if a.opaque_bones:
                t.scene.set_bones_opaque(True)
        drive(page, 5)  # warm up
        app.timing.clear()
        c0 = browser_cpu_ms(prof)
        lat1 = drive(page, a.presses)
        c1 = browser_cpu_ms(prof)
        server1 = list(app.timing)
        bones = "off" if a.no_bones else "on, opaque" if a.opaque_bones else "on"
        print(f"1 client (1280x800 page, bones {bones}), {a.presses} slider key presses")
        print(f"  server-side update : {stats(server1)}")
        print(f"  input -> page      : {stats(lat1)}")
        print("  browser CPU/press  : " + ", ".join(f"{k} {(c1[k] - c0[k]) / a.presses:.0f} ms" for k in c1)
              + f"  (load average {os.getloadavg()[0]:.1f})")

        if a.clients <= 1:  # --clients 1: the single-tab figures only
            page.close()
            ctx.close()
            app.stop()
            return
        others = [open_page(ctx, url, 320, 240) for _ in range(a.clients - 1)]
        time.sleep(3)
        if a.no_bones:
            for t in app.tabs.values():
                t.scene.set_bones_visible(False)
        stop = threading.Event()
        tabs = [t for t in list(app.tabs.values()) if t.client.client_id != min(app.tabs)]

        def churn(t, phase):
            k = phase
            while not stop.is_set():
                k += 1
                t.report.guard("bench", t.state.set_posture, [-20 + (k % 20), 90, -100, -10])
                time.sleep(0.1)

        ths = [threading.Thread(target=churn, args=(t, i), daemon=True) for i, t in enumerate(tabs)]
        for t in ths:
            t.start()
        time.sleep(1)
        app.timing.clear()
        latk = drive(page, a.presses)
        serverk = list(app.timing)
        stop.set()
        for t in ths:
            t.join()
        print(f"{a.clients} clients connected (others 320x240 pages), the {a.clients - 1} others each updated at ~10 Hz")
        print(f"  server-side update : {stats(serverk)}  (all clients' updates)")
        print(f"  input -> page      : {stats(latk)}")
        for p in others:
            p.close()
        page.close()
        ctx.close()
    app.stop()


if __name__ == "__main__":
    main()
