#!/usr/bin/env python
"""Key press -> frame: the explorer against bare viser's floor, measured in ONE run, interleaved.

Two servers in this process: the explorer (bones shown, the default first screen) and a bare viser page
with one slider, one text line and 60 line segments that move with the slider (viser's own floor on this
machine and browser). One headless Chromium (SwiftShader WebGL, the flags of tests/e2e) opens them in
turn, one page at a time (a page left open in the background still draws viser's 1 Hz heartbeat frame),
the order alternating round by round; each round presses an arrow key on a slider thumb and waits until
the page's text has changed and the next animation frame was drawn, as scripts/bench_gui.py does.

Besides the medians it prints, per press, the WebGL frames drawn, the browser's CPU (the GPU process
is where SwiftShader draws) and the messages the explorer's server queued for the tab. --trace writes
a Chrome trace of the explorer's last round (scripts/trace_summary.py summarises one).

    python scripts/bench_latency.py [--rounds 6] [--presses 15] [--size 1280x800] [--trace out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "e2e"))
sys.path.insert(0, str(ROOT))  # conftest imports tests.support

from conftest import CHROMIUM, CHROMIUM_ARGS, free_port  # noqa: E402

EXPLORER_TEXT = "() => { const m = document.body.innerText.match(/^ankle\\s+(-?\\d+)/m); return m ? m[1] : null; }"
FLOOR_TEXT = "() => { const m = document.body.innerText.match(/^value\\s+(-?\\d+)/m); return m ? m[1] : null; }"
FLOOR_SEGMENTS = 60
# animation frames that drew the WebGL canvas (three.js issues a draw on each render): counted per page
COUNT_FRAMES = """
(() => {
  window.__glFrames = 0;
  const orig = HTMLCanvasElement.prototype.getContext;
  HTMLCanvasElement.prototype.getContext = function (kind, ...rest) {
    const gl = orig.call(this, kind, ...rest);
    if (gl && (kind === 'webgl2' || kind === 'webgl') && !gl.__counted) {
      gl.__counted = true;
      let last = -1;
      const clear = gl.clear.bind(gl);
      gl.clear = (m) => { const f = window.__rafTick; if (f !== last) { last = f; window.__glFrames++; } return clear(m); };
    }
    return gl;
  };
  window.__rafTick = 0;
  const raf = window.requestAnimationFrame.bind(window);
  window.requestAnimationFrame = (cb) => raf((t) => { window.__rafTick++; cb(t); });
})();
"""


def floor_server(port):
    """Bare viser: one slider, one text line, 60 line segments moved on every slider change."""
    import viser

    server = viser.ViserServer(host="127.0.0.1", port=port, verbose=False)

    @server.on_client_connect
    def _(client):
        gui = client.gui
        slider = gui.add_slider("angle", min=-60.0, max=60.0, step=1.0, initial_value=0.0)
        text = gui.add_markdown("value 0")
        base = np.linspace(0, 1, FLOOR_SEGMENTS + 1)

        def pts(v):
            a = np.deg2rad(v)
            x = base * np.cos(a + base)
            y = base * np.sin(a + base)
            p = np.stack([x, y, np.zeros_like(x)], 1).astype(np.float32)
            return np.stack([p[:-1], p[1:]], 1)

        lines = client.scene.add_line_segments("/lines", pts(0.0), (200, 40, 40), thickness=0.012)

        @slider.on_update
        def _(_e):
            v = slider.value
            lines.points = pts(v)
            text.content = f"value {v:.0f}"

    return server


def stats(xs):
    xs = sorted(x * 1e3 for x in xs)
    p95 = xs[min(len(xs) - 1, int(0.95 * len(xs)))]
    return statistics.median(xs), p95


def open_page(ctx, url, text_js, size):
    pg = ctx.new_page()
    pg.add_init_script(COUNT_FRAMES)
    pg.set_viewport_size({"width": size[0], "height": size[1]})
    pg.goto(url)
    pg.wait_for_selector("[role=slider]", timeout=60000)
    pg.wait_for_function(f"() => ({text_js})() !== null", timeout=60000)
    return pg


def drive(page, text_js, presses, gap=0.0):
    thumb = page.locator("[role=slider]").first
    thumb.focus()
    out = []
    for k in range(presses):
        before = page.evaluate(text_js)
        key = "ArrowLeft" if k % 2 == 0 else "ArrowRight"
        t0 = time.perf_counter()
        page.keyboard.press(key)
        page.wait_for_function(f"(b) => ({text_js})() !== b", arg=before, polling="raf", timeout=10000)
        page.evaluate("() => new Promise(r => requestAnimationFrame(() => r()))")
        out.append(time.perf_counter() - t0)
        time.sleep(gap)
    return out


def browser_cpu_ms(profile_dir):
    out = {"gpu": 0.0, "renderer": 0.0}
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


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--presses", type=int, default=15, help="key presses per page per round")
    ap.add_argument("--size", default="1280x800")
    ap.add_argument("--no-bones", action="store_true")
    ap.add_argument("--trace", help="write a Chrome trace of the explorer's presses of one round to this file")
    ap.add_argument("--only", choices=("explorer", "floor"), help="measure one page only")
    ap.add_argument("--gap", type=float, default=0.0, help="seconds between presses (0: back to back, as bench_gui)")
    a = ap.parse_args()
    size = tuple(int(v) for v in a.size.split("x"))
    from playwright.sync_api import sync_playwright

    import explorer
    from explorer.app.server import App
    patch = None
    if os.environ.get("BENCH_PATCH"):  # an experiment (a module on sys.path with apply() and set_on(bool)): its
        patch = __import__(os.environ["BENCH_PATCH"])  # pages are measured as "variant", interleaved with the others
        patch.apply()

    ep, fp = free_port(), free_port()
    app = App(explorer.load_model(), port=ep, exports_dir=tempfile.mkdtemp())
    app.cache.grid(explorer.Options())
    floor = floor_server(fp)
    names = [n for n in ("explorer", "floor") if a.only in (None, n)] + (["variant"] if patch else [])
    urls = {"explorer": (f"http://127.0.0.1:{ep}/", EXPLORER_TEXT), "floor": (f"http://127.0.0.1:{fp}/", FLOOR_TEXT)}
    urls["variant"] = urls["explorer"]
    lat = {n: [] for n in names}
    cpu = {n: {"gpu": 0.0, "renderer": 0.0, "frames": 0} for n in names}
    server, msgs = [], []
    with sync_playwright() as pw, tempfile.TemporaryDirectory() as prof:
        ctx = pw.chromium.launch_persistent_context(prof, executable_path=CHROMIUM, args=CHROMIUM_ARGS,
                                                    headless=True)
        for r in range(a.rounds):
            for n in (names if r % 2 == 0 else names[::-1]):
                # one page open at a time: a page in the background still draws viser's 1 Hz heartbeat frame
                if patch:
                    patch.set_on(n == "variant")
                pg = open_page(ctx, *urls[n], size)
                time.sleep(1 if n == "floor" else 3)  # the explorer's side-panel images arrive after the grid
                if n != "floor" and a.no_bones:
                    for t in app.tabs.values():
                        t.scene.set_bones_visible(False)
                drive(pg, urls[n][1], 3)  # warm up
                time.sleep(0.5)
                tracing = a.trace and n == os.environ.get("TRACE_PAGE", "explorer") and r == a.rounds - 1
                if tracing:
                    cdp = ctx.new_cdp_session(pg)
                    start_trace(cdp)
                app.timing.clear()
                f0, c0 = pg.evaluate("window.__glFrames"), browser_cpu_ms(prof)
                sent = count_messages(app) if n == "explorer" else None
                lat[n] += drive(pg, urls[n][1], a.presses, a.gap)
                f1, c1 = pg.evaluate("window.__glFrames"), browser_cpu_ms(prof)
                if n == "explorer":
                    server += app.timing
                    msgs.append(sent())
                if tracing:
                    stop_trace(pg, cdp, a.trace)
                for k in c1:
                    cpu[n][k] += c1[k] - c0[k]
                cpu[n]["frames"] += f1 - f0
                pg.close()
                time.sleep(0.5)
        ctx.close()
    print(f"key press -> text changed and next frame drawn, {a.rounds} interleaved rounds x {a.presses} presses, "
          f"{size[0]}x{size[1]}, headless Chromium + SwiftShader, bones {'hidden' if a.no_bones else 'shown'}")
    res = {}
    for n in names:
        med, p95 = stats(lat[n])
        res[n] = med
        c, k = cpu[n], len(lat[n])
        print(f"  {n:9s}: median {med:6.1f} ms, p95 {p95:6.1f} ms (n={k}); per press: {c['frames'] / k:.1f} frames, "
              f"browser CPU gpu {c['gpu'] / k:.0f} ms ({c['gpu'] / max(c['frames'], 1):.0f} ms/frame), "
              f"renderer {c['renderer'] / k:.0f} ms")
    if "explorer" in res and "floor" in res:
        print(f"  ratio explorer / floor (medians): {res['explorer'] / res['floor']:.2f}")
    if "variant" in res and "floor" in res:
        print(f"  ratio variant / floor (medians): {res['variant'] / res['floor']:.2f}")
    if server:
        print(f"  explorer server-side update: median {statistics.median(server) * 1e3:.1f} ms")
    if msgs and msgs[0] is not None:
        tot = {}
        for m in msgs:
            for k, v in m.items():
                tot[k] = tot.get(k, 0) + v
        k = len(lat["explorer"])
        print("  explorer messages per press: " + ", ".join(f"{n} {v / k:.1f}" for n, v in
                                                            sorted(tot.items(), key=lambda x: -x[1])))
    print(f"  load average {os.getloadavg()[0]:.1f}")
    app.stop()
    floor.stop()


def count_messages(app):
    """Count the messages queued for the explorer's tab(s) from now on, by type; returns a function that stops
    counting and gives {type: n}. Reads viser's per-client connection (private): None where it differs."""
    conns = [getattr(t.client, "_websock_connection", None) for t in app.tabs.values()]
    conns = [c for c in conns if c is not None and hasattr(c, "queue_message")]
    if not conns:
        return lambda: None
    counts = {}
    for c in conns:
        orig = c.queue_message

        def queue(message, _orig=orig):
            n = type(message).__name__
            if os.environ.get("BENCH_DETAIL"):
                n += ":" + ",".join(sorted(getattr(message, "updates", None) or {})) + ":" + str(
                    getattr(message, "name", getattr(message, "id", "")))[:24]
            counts[n] = counts.get(n, 0) + 1
            return _orig(message)

        c.queue_message = queue

    def stop():
        for c in conns:
            c.__dict__.pop("queue_message", None)
        return dict(counts)

    return stop


def start_trace(cdp):
    cats = ["devtools.timeline", "disabled-by-default-devtools.timeline", "disabled-by-default-devtools.timeline.frame",
            "blink", "gpu", "cc", "v8.execute", "toplevel", "disabled-by-default-gpu.service", "viz", "benchmark",
            "blink.user_timing", "disabled-by-default-v8.cpu_profiler"]
    cdp._events = []
    cdp.on("Tracing.dataCollected", lambda e: cdp._events.extend(e["value"]))
    cdp.send("Tracing.start", {"traceConfig": {"includedCategories": cats}, "transferMode": "ReportEvents"})


def stop_trace(page, cdp, path):
    done = []
    cdp.on("Tracing.tracingComplete", lambda e: done.append(1))
    cdp.send("Tracing.end")
    t = time.time()
    while not done and time.time() - t < 60:
        page.wait_for_timeout(100)  # lets playwright dispatch the trace events
    Path(path).write_text(json.dumps({"traceEvents": cdp._events}))
    print(f"  trace: {path} ({len(cdp._events)} events)")


if __name__ == "__main__":
    main()
