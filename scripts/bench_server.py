#!/usr/bin/env python
"""Classroom load benchmark: N lightweight websocket clients (viser's own protocol, no browser) on loopback.

Each client is one tab: it connects, sets its own pelvic tilt (its identity: a client seeing another
tilt is cross-talk), then moves the theta1 slider at RATE Hz for DURATION s, open loop, as a student
dragging. Reported:
  - latency: from a slider message to the first posture text (the OpenSim angle rows) showing that
    position or a later one of the same client (a move the server skips waits for the next answer);
  - moves answered exactly (before the next one superseded them), final positions answered;
  - cross-talk (a posture text that is not this client's), errors (red notifications, disconnects,
    ERROR lines in the server log when the bench started the server);
  - session setup time, a new tab's first scene while the others move, bytes received;
  - server memory (PSS over its processes) before, peak, with N tabs, and after they leave; CPU per update
    over all its processes.

    python scripts/bench_server.py [--clients 30] [--rate 5] [--duration 20]        # starts its own server
    python scripts/bench_server.py --clients 100 --workers 2                        # ... a room of 2 workers
    python scripts/bench_server.py --port 8080 [--pid PID]                          # an already running server

Loops are bounded: every wait has a timeout, the run ends by itself.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import random
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import viser  # noqa: E402

from tests.support.viser_ws import ViserClient  # noqa: E402

THETA1 = "\u03b81"
TILT = "Pelvic tilt"
THIGH = "\u03b82"
THETA1_VALUES = list(range(-40, 1))  # Table 1, integer degrees: the posture text shows ankle = -theta1


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def tree(pid: int) -> list[int]:
    """The server's processes: `pid` and its descendants (a room's workers, the upload readers)."""
    parents = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                parents[int(d.name)] = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                pass
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        todo += [c for c, pp in parents.items() if pp == p]
    return out


def _status_kb(pid: int, path: str, key: str) -> int:
    try:
        for line in Path(f"/proc/{pid}/{path}").read_text().splitlines():
            if line.startswith(key):
                return int(line.split()[1])
    except (OSError, ValueError, IndexError):
        pass
    return 0


def rss_mb(pid: int | None) -> float | None:
    """The server's memory: the proportional set size (PSS) summed over its processes (pages a room's forked
    workers share are counted once); for one process about its RSS less its share of the system libraries."""
    if pid is None:
        return None
    return sum(_status_kb(p, "smaps_rollup", "Pss:") for p in tree(pid)) / 1024 or None


def rss_sum_mb(pid: int | None) -> float | None:
    """Each process's resident set summed (shared pages counted in every process that maps them)."""
    if pid is None:
        return None
    return sum(_status_kb(p, "status", "VmRSS:") for p in tree(pid)) / 1024 or None


def cpu_s(pid: int | None) -> float | None:
    """User + system CPU seconds the server's processes have used (threads and reaped children included)."""
    if pid is None:
        return None
    total = 0
    for p in tree(pid):
        try:
            fields = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()
            total += sum(int(fields[i]) for i in (11, 12, 13, 14))
        except (OSError, IndexError, ValueError):
            continue
    return total / os.sysconf("SC_CLK_TCK")


def identity(k: int) -> tuple[int, int]:
    """Client k's own (pelvic tilt, theta2), degrees, inside Table 1: distinct for up to 41 x 26 clients."""
    return -30 + k % 41, 75 + (k // 41 + 15) % 26


def pct(xs, p):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(p / 100 * len(xs)))] if xs else float("nan")


class Tab:
    """One benchmark client: its moves, their answers, its cross-talk."""

    def __init__(self, k, url, rate):
        self.k = k
        self.tilt, self.thigh = identity(k)
        self.rate = rate
        self.moves: list[tuple[float, int]] = []  # (t sent, theta1)
        self.answered: list[float | None] = []  # t answered (this move or a later one shown)
        self.exact: list[bool] = []
        self.next_unanswered = 0
        self.crosstalk = 0
        self.unexpected = 0
        self.ready = False
        self.texts = 0  # posture texts received while moving: one per posture the server computed for this tab
        self.c = ViserClient(url, viser.__version__, on_text=self.on_text)

    def on_text(self, c, rows, t):
        if not self.ready:
            return
        self.texts += 1
        if rows["pelvic tilt"] != self.tilt or rows["knee"] != -self.thigh:
            self.crosstalk += 1
            return
        theta1 = -rows["ankle"]
        for j in range(self.next_unanswered, len(self.moves)):
            if self.moves[j][1] == theta1:
                for i in range(self.next_unanswered, j + 1):
                    self.answered[i] = t
                self.exact[j] = True
                self.next_unanswered = j + 1
                return
        recent = [v for _, v in self.moves[max(0, self.next_unanswered - 3):self.next_unanswered]]
        if theta1 not in (recent or [0]):  # 0: the initial theta1, before any move was answered
            self.unexpected += 1  # neither a pending move nor a repeat of a recent answer

    async def setup(self, timeout):
        c = self.c
        await c.connect(timeout)
        if not await c.wait(lambda: c.rows is not None and THETA1 in " ".join(c.sliders), timeout):
            raise TimeoutError(f"client {self.k}: no posture text within {timeout:.0f} s")
        await c.set_value(c.slider(TILT), float(self.tilt))
        if self.thigh != 90:
            await c.set_value(c.slider(THIGH), float(self.thigh))
        if not await c.wait(lambda: c.rows["pelvic tilt"] == self.tilt and c.rows["knee"] == -self.thigh, timeout):
            raise TimeoutError(f"client {self.k}: its pelvic tilt {self.tilt} was not shown within {timeout:.0f} s")
        self.t_setup = time.perf_counter() - c.t_open
        self.ready = True

    async def move(self, t_start, duration, rng):
        c = self.c
        uuid = c.slider(THETA1)
        period = 1.0 / self.rate
        t_next = t_start + rng.uniform(0, period)
        step = 17 + self.k % 3  # co-prime with 41: a value recurs only every 41 moves
        i = rng.randrange(41)
        while t_next < t_start + duration and not c.closed.is_set():
            await asyncio.sleep(max(0.0, t_next - time.perf_counter()))
            i = (i + step) % 41
            v = THETA1_VALUES[i]
            if self.moves and self.moves[-1][1] == v:
                continue
            self.moves.append((time.perf_counter(), v))
            self.answered.append(None)
            self.exact.append(False)
            await c.set_value(uuid, float(v))
            t_next += period

    @property
    def final_answered(self):
        return bool(self.exact) and self.exact[-1]


async def probe_new_tab(url, timeout):
    """A tab opened while the others move: seconds to its GUI, first scene node, and first posture text."""
    c = ViserClient(url, viser.__version__)
    await c.connect(timeout)
    await c.wait(lambda: c.rows is not None and c.t_scene_node is not None, timeout)
    out = tuple(None if t is None else t - c.t_open for t in (c.t_gui, c.t_scene_node, c.t_text))
    errs = len(c.red_notifications) + len(c.errors)
    await c.close()
    return out, errs


async def run(a, url, pid):
    rng = random.Random(a.seed)
    report = {"rss_before": rss_mb(pid)}
    # a warm-up tab: the server's shared data (grid) is ready before the measured clients come
    # (a room: enough of them that each worker very likely had one; the kernel picks the worker)
    warms = [ViserClient(url, viser.__version__) for _ in range(1 if a.workers == 1 else 4 * a.workers)]
    await asyncio.gather(*(w.connect(a.timeout) for w in warms))
    await asyncio.gather(*(w.wait(lambda w=w: w.rows is not None, a.timeout) for w in warms))
    await asyncio.sleep(a.settle)
    await asyncio.gather(*(w.close() for w in warms))
    await asyncio.sleep(1.0)
    report["rss_idle"] = rss_mb(pid)

    tabs = [Tab(k, url, a.rate) for k in range(a.clients)]
    peak, peak_sum = [report["rss_idle"] or 0.0], [0.0]
    stop_sampling = asyncio.Event()

    async def sample():
        while not stop_sampling.is_set():
            r, r_sum = rss_mb(pid), rss_sum_mb(pid)
            if r:
                peak[0] = max(peak[0], r)
            if r_sum:
                peak_sum[0] = max(peak_sum[0], r_sum)
            await asyncio.sleep(0.5)

    sampler = asyncio.create_task(sample())
    t0 = time.perf_counter()
    results = await asyncio.gather(*(t.setup(a.timeout) for t in tabs), return_exceptions=True)
    setup_errors = [str(r) for r in results if isinstance(r, BaseException)]
    report["all_setup_s"] = time.perf_counter() - t0
    live = [t for t in tabs if t.ready]
    report["rss_connected"] = rss_mb(pid)

    t_start = time.perf_counter() + 0.5
    print(f"{len(live)} tabs ready; moving for {a.duration:g} s", file=sys.stderr, flush=True)
    cpu0, own0 = cpu_s(pid), time.process_time()
    texts0 = sum(t.texts for t in live)
    probes = [asyncio.create_task(_delayed(t_start + f * a.duration - time.perf_counter(), probe_new_tab, url,
                                           a.timeout)) for f in (0.3, 0.6, 0.9)]
    await asyncio.gather(*(t.move(t_start, a.duration, rng) for t in live))
    report["rss_moving"] = rss_mb(pid)
    cpu1 = cpu_s(pid)
    wall = max(1e-9, time.perf_counter() - t_start)
    report["cpu"] = None if cpu0 is None or cpu1 is None else (cpu1 - cpu0) / wall
    report["clients_cpu"] = (time.process_time() - own0) / wall  # this process: the N clients, on the same cores
    updates = sum(t.texts for t in live) - texts0
    report["cpu_per_update"] = None if report["cpu"] is None or not updates else report["cpu"] * wall / updates
    report["updates_per_s"] = updates / wall
    report["load"] = os.getloadavg()[0]
    # grace: every client's final position should be answered
    await asyncio.gather(*(t.c.wait(lambda t=t: t.final_answered, a.grace) for t in live))
    probe_results = await asyncio.gather(*probes, return_exceptions=True)
    report["rss_end"] = rss_mb(pid)
    errors = setup_errors + [e for t in tabs for e in t.c.errors]
    errors += [f"client {t.k}: {n['title']}: {n['body']}" for t in tabs for n in t.c.red_notifications]
    errors += [f"client {t.k}: disconnected" for t in live if t.c.closed.is_set()]
    bytes_in = sum(t.c.bytes_in for t in tabs)
    await asyncio.gather(*(t.c.close() for t in tabs))
    await asyncio.sleep(a.idle)
    report["rss_after"] = rss_mb(pid)
    stop_sampling.set()
    await sampler
    report["rss_peak"], report["rss_sum_peak"] = peak[0], peak_sum[0]

    lat = [(ans - t_sent) * 1e3 for t in live for (t_sent, _), ans in zip(t.moves, t.answered) if ans is not None]
    n_moves = sum(len(t.moves) for t in live)
    probe_ok = [p[0] for p in probe_results if not isinstance(p, BaseException)]
    errors += [f"new tab: {p}" for p in probe_results if isinstance(p, BaseException)]
    errors += [f"new tab: {p[1]} error notification(s)" for p in probe_results if not isinstance(p, BaseException)
               and p[1]]
    report.update(
        n_moves=n_moves, lat=lat, unanswered=n_moves - len(lat),
        exact=sum(sum(t.exact) for t in live) / max(1, n_moves),
        final=sum(t.final_answered for t in live), live=len(live),
        crosstalk=sum(t.crosstalk + t.unexpected for t in tabs), errors=errors,
        setup=[t.t_setup for t in live], probes=probe_ok, bytes_in=bytes_in,
        wall=time.perf_counter() - t_start)
    return report


async def _delayed(delay, fn, *args):
    await asyncio.sleep(max(0.0, delay))
    return await fn(*args)


def fmt(x, unit="", nd=0):
    return "n/a" if x is None or x != x else f"{x:.{nd}f}{unit}"


def print_report(a, r, log_errors):
    lat = r["lat"]
    first_scene = [p[1] for p in r["probes"] if p[1] is not None]
    first_text = [p[2] for p in r["probes"] if p[2] is not None]
    errors = r["errors"] + log_errors
    print(f"\n{a.clients} clients x {a.rate:g} Hz for {a.duration:g} s (theta1 moves; {r['n_moves']} sent)"
          + (f", server of {a.workers} worker processes" if a.workers > 1 else ""))
    rows = [
        ("slider -> posture text, median", fmt(statistics.median(lat) if lat else None, " ms")),
        ("slider -> posture text, p95", fmt(pct(lat, 95), " ms")),
        ("slider -> posture text, max", fmt(max(lat) if lat else None, " ms")),
        ("moves never answered", f"{r['unanswered']}"),
        ("moves answered before superseded", f"{100 * r['exact']:.0f} %"),
        ("final positions answered", f"{r['final']} / {r['live']}" + (f" (of {a.clients})" if r['live'] < a.clients
                                                                      else "")),
        ("cross-talk (texts not the client's own)", f"{r['crosstalk']}"),
        ("errors", f"{len(errors)}"),
        ("session setup (connect -> own posture shown), median / max",
         f"{fmt(statistics.median(r['setup']) if r['setup'] else None, ' s', 1)} / "
         f"{fmt(max(r['setup']) if r['setup'] else None, ' s', 1)}"),
        ("new tab while others move: first scene, max of 3",
         f"{fmt(max(first_scene) if first_scene else None, ' s', 2)} (posture text "
         f"{fmt(max(first_text) if first_text else None, ' s', 2)})"),
        ("server CPU while moving (cores busy; 1 = one core)", fmt(r.get("cpu"), "", 2)),
        ("the clients' own CPU meanwhile (this process, on the same cores)", fmt(r.get("clients_cpu"), "", 2)),
        ("posture updates computed per second (all tabs)", fmt(r.get("updates_per_s"), "", 0)),
        ("server CPU per posture update (everything it costs)", fmt(1e3 * (r.get("cpu_per_update") or float("nan")),
                                                                    " ms", 1)),
        ("machine load average (1 min) at the end of the moves", fmt(r.get("load"), "", 1)),
        ("this machine's speed: one posture evaluated (best of 200), before the server / after the tabs",
         " / ".join(fmt(r.get(k) and 1e3 * r[k], " ms", 3) for k in ("probe_before", "probe_after"))),
        ("received by the clients", f"{r['bytes_in'] / 1e6 / max(r['wall'], 1e-9):.1f} MB/s"),
        ("server memory (PSS, all its processes): idle / peak / with tabs / after they left",
         " / ".join(fmt(r[k], " MB") for k in ("rss_idle", "rss_peak", "rss_end", "rss_after"))),
        ("server RSS summed over its processes, peak", fmt(r.get("rss_sum_peak"), " MB")),
    ]
    w = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"  {k:<{w}}  {v}")
    for e in errors[:10]:
        print(f"  error: {e[:200]}")



def start_server(folder: Path, seconds: float = 60.0, workers: int = 1):
    """launch.py on a free port of 127.0.0.1, its exports and log in `folder`, once it serves: (process, port, log)."""
    port, log = free_port(), folder / "server.log"
    with open(log, "w") as fh:
        proc = subprocess.Popen([sys.executable, str(ROOT / "launch.py"), "--port", str(port), "--exports",
                                 str(folder / "exports"), "--log-level", "WARNING", "--workers", str(workers)],
                                cwd=folder, stdout=fh,
                                stderr=subprocess.STDOUT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    deadline = time.time() + seconds
    while "serving at" not in log.read_text():
        if proc.poll() is not None or time.time() > deadline:
            proc.kill()
            raise SystemExit(f"server did not start: {log.read_text()[-1000:]}")
        time.sleep(0.2)
    return proc, port, log


def stop_server(proc) -> None:
    proc.terminate()
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        proc.kill()


def log_errors(log: Path) -> list[str]:
    """The server log's ERROR lines and tracebacks."""
    return [ln for ln in log.read_text().splitlines() if " ERROR " in ln or ln.startswith("Traceback")]


def machine_speed() -> float:
    """Seconds of this process's CPU for one posture's `evaluate`, the best of 200: the same code runs 0.11-0.19 ms
    here from one hour to the next (the machine's speed, not the explorer's), which the server's figures follow."""
    import explorer

    model, posture = explorer.load_model(), [[0.0, -20.0, 60.0, 70.0]]
    explorer.evaluate(model, posture)
    best = float("inf")
    for _ in range(200):
        t = time.process_time()
        explorer.evaluate(model, posture)
        best = min(best, time.process_time() - t)
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients", type=int, default=30)
    ap.add_argument("--rate", type=float, default=5.0, help="slider moves per second per client")
    ap.add_argument("--duration", type=float, default=20.0, help="seconds of slider moves")
    ap.add_argument("--port", type=int, default=None, help="a running server on 127.0.0.1 (default: start one)")
    ap.add_argument("--pid", type=int, default=None, help="that server's process id (for its RSS)")
    ap.add_argument("--timeout", type=float, default=90.0, help="per-client setup timeout (s)")
    ap.add_argument("--grace", type=float, default=10.0, help="wait for final answers after the moves (s)")
    ap.add_argument("--settle", type=float, default=8.0, help="after the warm-up tab, before the clients (s)")
    ap.add_argument("--idle", type=float, default=5.0, help="after the clients leave, before the last RSS (s)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--keep-log", default=None, metavar="PATH", help="copy the server's log there at the end")
    ap.add_argument("--workers", type=int, default=1, help="the server's worker processes (explorer serve --workers)")
    a = ap.parse_args(argv)
    if a.clients < 1 or a.rate <= 0 or a.duration <= 0:
        ap.error("--clients, --rate and --duration must be positive")

    proc, log = None, None
    pid, port = a.pid, a.port
    tmp = tempfile.TemporaryDirectory(prefix="bench_server_")
    try:
        probe = machine_speed()  # before the server starts, and after its tabs left
        if port is None:
            proc, port, log = start_server(Path(tmp.name), workers=a.workers)
            pid = proc.pid
        r = asyncio.run(run(a, f"ws://127.0.0.1:{port}", pid))
        r["probe_after"], r["probe_before"] = machine_speed(), probe
        print_report(a, r, [f"server log: {e}" for e in (log_errors(log) if log is not None else [])])
    finally:
        if proc is not None:
            stop_server(proc)
        if a.keep_log and log is not None:
            shutil.copy(log, a.keep_log)
        tmp.cleanup()

if __name__ == "__main__":
    main()
