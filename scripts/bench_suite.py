#!/usr/bin/env python
"""Where the test suite's time goes: the CPU each kind of process spends while pytest runs (Linux).

It runs pytest (by default the parallel part of the full suite, as `bash scripts/test.sh` runs it: two workers,
`-m "not serial"`) and samples, every 0.25 s from /proc, the CPU time of every process descended from it: the
pytest processes themselves, Chromium's renderers, its GPU process (SwiftShader draws every frame there), the
rest of Chromium, Playwright's driver, the explorer servers the tests start, the upload readers' processes and
any other child. It prints the wall time, the CPU by kind, and how much of the machine's cores was used: a suite
that uses them all is CPU-bound, and only less work (not more workers) makes it faster.

    python scripts/bench_suite.py                                  # the full suite's parallel part
    python scripts/bench_suite.py -- -n 2 -m "not e2e" tests/app   # any pytest arguments after --

A process that ends between two samples loses at most its last 0.25 s: the figures are a lower bound.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TICK = os.sysconf("SC_CLK_TCK")
DEFAULT = ["-q", "-n", "2", "--dist", "worksteal", "-m", "not serial", "-p", "no:cacheprovider"]
KINDS = ("pytest", "Chromium renderer", "Chromium GPU process", "Chromium, the rest", "Playwright driver",
         "explorer servers", "upload readers and other multiprocessing children", "explorer CLI", "other")


def kind(cmdline: str) -> str:
    """The kind of process a command line is (one of KINDS)."""
    if "chromium" in cmdline or "chrome" in cmdline.split(" ")[0]:
        if "--type=gpu-process" in cmdline:
            return "Chromium GPU process"
        if "--type=renderer" in cmdline:
            return "Chromium renderer"
        return "Chromium, the rest"
    if "playwright" in cmdline or os.path.basename(cmdline.split(" ")[0]) == "node":
        return "Playwright driver"
    if "launch.py" in cmdline or " serve" in cmdline or "--worker-of" in cmdline:
        return "explorer servers"
    if "multiprocessing" in cmdline:
        return "upload readers and other multiprocessing children"
    if "pytest" in cmdline or "execnet" in cmdline or "exec(eval(sys.stdin" in cmdline:
        return "pytest"
    if "-m explorer" in cmdline or "/bin/explorer" in cmdline:
        return "explorer CLI"
    return "other"


def _stat(pid: int):
    """(parent pid, start time, CPU seconds) of a process, or None once it is gone."""
    try:
        raw = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = raw[raw.rindex(")") + 2:].split()  # after the command name, which may hold spaces
    return int(fields[1]), int(fields[19]), (int(fields[11]) + int(fields[12])) / TICK


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace").strip()
    except OSError:
        return ""


class Sampler:
    """The CPU of `root` and of every process that was ever seen descended from it, by kind."""

    def __init__(self, root: int):
        self.root, self.cpu, self._seen, self._stop = root, Counter(), {}, threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def start(self):
        self._thread.start()

    def stop(self):
        self._stop.set()
        self._thread.join()

    def _run(self):
        while not self._stop.is_set():
            self.sample()
            self._stop.wait(0.25)
        self.sample()

    def sample(self):
        stats = {}
        for d in os.listdir("/proc"):
            if d.isdigit() and (s := _stat(int(d))) is not None:
                stats[int(d)] = s
        children: dict[int, list[int]] = {}
        for pid, (ppid, _, _) in stats.items():
            children.setdefault(ppid, []).append(pid)
        family, todo = set(), [self.root]
        while todo:
            pid = todo.pop()
            if pid in stats and pid not in family:
                family.add(pid)
                todo.extend(children.get(pid, ()))
        family |= {pid for pid, (_, start, _) in stats.items() if (pid, start) in self._seen}  # orphans we know
        for pid in family:
            _, start, cpu = stats[pid]
            key = (pid, start)
            if key not in self._seen:
                self._seen[key] = [kind(_cmdline(pid)), 0.0]
            k, last = self._seen[key]
            self.cpu[k] += cpu - last
            self._seen[key][1] = cpu


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("pytest_args", nargs="*", help="pytest's arguments (after --); default: " + " ".join(DEFAULT))
    args = ap.parse_args(argv)
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "pytest", *(args.pytest_args or DEFAULT)]
    print("running:", " ".join(cmd), flush=True)
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env)
    sampler = Sampler(proc.pid)
    sampler.start()
    code = proc.wait()
    sampler.stop()
    wall = time.perf_counter() - t0
    total = sum(sampler.cpu.values())
    cores = os.cpu_count() or 1
    print(f"\npytest exit {code}; wall {wall:.0f} s; CPU {total:.0f} s = {total / wall:.2f} of {cores} cores "
          f"({100 * total / (wall * cores):.0f} % of the machine)")
    for k in KINDS:
        if sampler.cpu[k]:
            print(f"  {sampler.cpu[k]:7.1f} s  {100 * sampler.cpu[k] / total:4.1f} %  {k}")
    return code


if __name__ == "__main__":
    sys.exit(main())
