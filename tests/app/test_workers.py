"""explorer/app/workers.py: a room of two worker processes behind one port (`launch.py --workers 2`), driven by
websocket clients speaking viser's protocol: each tab served by one worker, the classroom one across both, a
killed worker started again, nothing left running after the room stops."""

from __future__ import annotations

import asyncio
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from tests.support import ROOT, free_port
from tests.support.viser_ws import ViserClient, run_isolated

pytestmark = pytest.mark.slow
CONNECTED = re.compile(r"INFO (worker-\d+) explorer\.app: client (\d+) connected")
THETA1 = "\u03b81"


class Room:
    """launch.py --workers 2 on a free port; its output read on a thread (the log says which worker has a tab)."""

    def __init__(self, tmp: Path, *extra):
        self.port = free_port()
        self.proc = subprocess.Popen([sys.executable, str(ROOT / "launch.py"), "--port", str(self.port), "--workers",
                                      "2", "--exports", str(tmp / "exports"), *extra], cwd=tmp, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True)
        self.lines: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()
        assert self.wait_line(lambda ln: "serving at" in ln, 120), "".join(self.lines)[-2000:]
        self.code = next(ln.split(": ")[1].split()[0] for ln in self.lines if ln.startswith("Presenter code"))

    def _read(self):
        for line in self.proc.stdout:
            self.lines.append(line)

    def wait_line(self, predicate, timeout=30.0, start=0):
        end = time.time() + timeout
        while time.time() < end:
            if any(predicate(ln) for ln in self.lines[start:]):
                return True
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        return any(predicate(ln) for ln in self.lines[start:])

    def workers(self) -> list[int]:
        """The front process's children that are workers (not the upload readers' forkserver)."""
        out = []
        for d in Path("/proc").iterdir():
            if d.name.isdigit():
                try:
                    stat = (d / "stat").read_text().rsplit(")", 1)[1].split()
                    cmd = (d / "cmdline").read_bytes()
                except OSError:
                    continue
                if int(stat[1]) == self.proc.pid and b"launch.py" in cmd:
                    out.append(int(d.name))
        return sorted(out)

    async def tab(self):
        """A connected client with its posture shown, and the worker that serves it (from the log)."""
        import viser

        start = len(self.lines)
        c = ViserClient(f"ws://127.0.0.1:{self.port}", viser.__version__)
        await c.connect(60)
        assert await c.wait(lambda: c.rows is not None, 60), "no posture text"
        assert self.wait_line(lambda ln: CONNECTED.search(ln) is not None, 10, start)
        # clients connect one at a time here: the first "connected" line after this one connected is its own
        worker = next(CONNECTED.search(ln).group(1) for ln in self.lines[start:] if CONNECTED.search(ln))
        return c, worker

    async def tabs_on_both(self, n_min=2, limit=24):
        """Clients connected one by one until both workers serve at least one (the kernel picks the worker)."""
        got = []
        while len(got) < limit:
            got.append(await self.tab())
            if len(got) >= n_min and len({w for _, w in got}) == 2:
                return got
        raise AssertionError(f"{limit} tabs, all on {got[0][1]}")

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(20)
            except subprocess.TimeoutExpired:
                self.proc.kill()


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    r = Room(tmp_path_factory.mktemp("room"), "--log-level", "INFO")
    yield r
    r.stop()


def test_each_tab_is_served_by_one_worker_and_the_presenter_is_followed_across_them(room):
    assert len(room.workers()) == 2

    async def go():
        tabs = await room.tabs_on_both(n_min=3)
        (teacher, tw), *students = tabs
        await teacher.set_value(teacher.widget("Presenter code"), room.code)
        await teacher.set_value(teacher.widgets["Present"]["uuid"], True)  # (exactly: "Presenter code" starts alike)
        for s, _ in students:
            assert await s.wait(lambda s=s: "Follow the presenter" in s.widgets, 10)
            await s.set_value(s.widget("Follow the presenter"), True)
        await asyncio.sleep(1.0)  # the follows reach the hub
        await teacher.set_value(teacher.slider(THETA1), -33.0)
        for s, w in students:  # the posture text shows ankle = -theta1, in the teacher's worker and the other
            assert await s.wait(lambda s=s: s.rows and s.rows["ankle"] == 33, 20), (w, tw, s.rows)
        assert {w for _, w in students} | {tw} == {"worker-0", "worker-1"}
        for c, _ in tabs:
            assert not c.red_notifications, c.red_notifications
            await c.close()

    run_isolated(go())


def test_a_killed_worker_is_started_again_and_serves_new_tabs(room):
    before = room.workers()
    start = len(room.lines)
    os.kill(before[0], signal.SIGKILL)
    assert room.wait_line(lambda ln: "starting it again" in ln, 30, start), "".join(room.lines[start:])[-2000:]
    end = time.time() + 60
    while len(room.workers()) < 2 and time.time() < end:
        time.sleep(0.2)

    async def go():
        tabs = await room.tabs_on_both()  # both workers serve again: the restarted one too
        for c, _ in tabs:
            await c.close()

    run_isolated(go())
    after = room.workers()
    assert len(after) == 2 and before[0] not in after and before[1] in after


def test_the_room_stops_with_every_worker(tmp_path):
    r = Room(tmp_path)
    workers = r.workers()
    assert len(workers) == 2
    r.stop()
    assert r.proc.returncode == 0
    time.sleep(0.5)
    assert not [p for p in workers if Path(f"/proc/{p}").exists()
                and "zombie" not in Path(f"/proc/{p}/status").read_text().lower()]


def test_bad_worker_counts_are_one_line_and_status_2(tmp_path):
    for bad in ("0", "17", "two"):
        p = subprocess.run([sys.executable, str(ROOT / "launch.py"), "--workers", bad], cwd=tmp_path,
                           capture_output=True, text=True, timeout=60)
        assert p.returncode == 2 and p.stderr.count("\n") == 1 and "--workers" in p.stderr, p.stderr


def test_an_upload_in_a_room_is_read_by_the_front_process_forkserver(room):
    """Each worker reads uploads in children of the one forkserver the front process started (not one per
    worker): a model uploaded in a tab on either worker loads."""
    gait = (ROOT / "assets" / "osim" / "gait2354_simbody.osim").read_bytes()

    async def go():
        tabs = await room.tabs_on_both()
        for c, w in ({w: (c, w) for c, w in tabs}).values():  # one tab on each worker
            assert await c.wait(lambda c=c: "Upload .osim" in c.uploads, 30)
            await c.upload("Upload .osim", f"mine-{w}.osim", gait)
            assert await c.wait(lambda c=c: any("loaded" in n["title"].lower() for n in c.notifications), 60), \
                (w, c.notifications)
            assert not c.red_notifications, c.red_notifications
        for c, _ in tabs:
            await c.close()

    run_isolated(go())
    forkservers = [p for p in Path("/proc").iterdir() if p.name.isdigit() and b"forkserver" in _cmdline(p)]
    assert len([p for p in forkservers if _ppid(p) == room.proc.pid]) == 1, "the front process's forkserver"
    assert not [p for p in forkservers if _ppid(p) in room.workers()], "a worker started a forkserver of its own"


def _cmdline(p: Path) -> bytes:
    try:
        return (p / "cmdline").read_bytes()
    except OSError:
        return b""


def _ppid(p: Path) -> int:
    try:
        return int((p / "stat").read_text().rsplit(")", 1)[1].split()[1])
    except (OSError, IndexError, ValueError):
        return -1
