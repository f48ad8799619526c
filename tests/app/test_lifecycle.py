"""A classroom on one server, over websockets (viser's own protocol, tests/viser_ws.py): tabs closed at any
moment leave nothing behind, memory comes back, hostile uploads cost the others nothing, uploads leave no
file. The server runs in this process so the test can count its tabs, threads and memory."""

from __future__ import annotations

import asyncio
import os
import statistics
import tempfile
import threading
import time

import pytest

from explorer.app import memory
from explorer.osim.loading import bundled_osim
from tests.support.viser_ws import client_for, run_isolated, running_app

THETA1 = "\u03b81"
ATTACKERS = 10
UPLOAD = "Upload .osim"



@pytest.fixture()
def app(tmp_path, monkeypatch):
    """An App on a free port whose temporary files go to a folder of this test's own."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    with running_app(tmp_path / "exports") as a:
        a.tmp = tmp
        yield a


client = client_for


def tab_threads():
    """Threads other than the bounded pools' (viser's callback pool and the posture-update workers)."""
    return [t.name for t in threading.enumerate() if not t.name.startswith(("ThreadPoolExecutor", "update"))]


def quiet(_threads, at_most=None, timeout=30.0):
    """Wait until no more than `at_most` non-pool threads run (default: until their number stops falling)."""
    end, last = time.monotonic() + timeout, None
    while time.monotonic() < end:
        now = tab_threads()
        if (at_most is not None and len(now) <= at_most) or (at_most is None and now == last):
            return now
        last = now
        time.sleep(0.5)
    return tab_threads()


async def settle(app, n_open, timeout=30.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end and app.open_tabs() != n_open:
        await asyncio.sleep(0.1)
    return app.open_tabs()


async def visit(app, moves=5):
    """One tab: connect, see its posture, move theta1 a few times, leave."""
    c = client(app)
    await c.connect()
    assert await c.wait(lambda: c.rows is not None, 60), "no posture text"
    for k in range(moves):
        await c.set_value(c.slider(THETA1), float(-5 - 5 * k))
        await c.wait(lambda k=k: c.rows["ankle"] == 5 + 5 * k, 30)
    await c.close()
    return c


def test_tabs_closed_during_setup_leave_no_tab(app):
    async def run():
        await visit(app)  # warm
        await settle(app, 0)
        before = tab_threads()
        cs = [client(app) for _ in range(10)]
        await asyncio.gather(*(c.connect() for c in cs))
        await asyncio.sleep(0.05)
        await asyncio.gather(*(c.close() for c in cs))
        left = await settle(app, 0, timeout=90)  # every setup finished, and cleaned up after itself
        await asyncio.sleep(2.0)
        return left, app.open_tabs(), before

    left, later, before = run_isolated(run())
    assert left == 0 and later == 0, f"{later} tabs left after 10 closed during setup"
    after = quiet(tab_threads(), at_most=len(before))  # the closed tabs' threads ending (was a fixed 1 s wait)
    assert len(after) <= len(before), f"threads before: {before}, after: {after}"


@pytest.mark.slow
def test_memory_comes_back_after_the_class_leaves(app):
    async def run(n):
        await asyncio.gather(*(visit(app) for _ in range(n)))
        await settle(app, 0)

    run_isolated(run(2))  # warm: the first tabs load what every later tab shares
    idle_threads = len(quiet(tab_threads()))
    memory.give_back()
    base = memory.rss_mb()
    run_isolated(run(10))
    quiet(tab_threads(), idle_threads)  # the tabs' last redraws ended (they are dropped, not finished)
    memory.give_back()
    after = memory.rss_mb()
    assert app.open_tabs() == 0
    assert after <= base * 1.10, f"RSS {base:.0f} MB before 10 tabs, {after:.0f} MB after they left"


def _evil_osim() -> bytes:
    data = bundled_osim("gait2354").read_bytes()
    data = data.replace(b"<mesh_file>femur_r.vtp</mesh_file>", b"<mesh_file>/etc/passwd</mesh_file>")
    data = data.replace(b"<mesh_file>tibia_r.vtp</mesh_file>", b"<mesh_file>/dev/stdin</mesh_file>")
    return data.replace(b"<mesh_file>pelvis.vtp</mesh_file>", b"<mesh_file>../../../../etc/hostname</mesh_file>")


async def _latencies(c, n, values):
    out = []
    for k in range(n):
        v = values[k % len(values)]
        t = time.perf_counter()
        await c.set_value(c.slider(THETA1), float(v))
        assert await c.wait(lambda v=v: c.rows["ankle"] == -v, 30), f"theta1 {v} not shown"
        out.append(time.perf_counter() - t)
    return out


@pytest.mark.slow
@pytest.mark.serial  # measures latency: run alone (bash scripts/test.sh)
def test_hostile_uploads_leave_the_others_at_normal_latency(app):
    evil = _evil_osim()

    async def run():
        other = client(app)
        await other.connect()
        assert await other.wait(lambda: other.rows is not None, 60)
        normal = await _latencies(other, 15, (-10, -20))
        attackers = [client(app) for _ in range(ATTACKERS)]
        await asyncio.gather(*(a.connect() for a in attackers))
        assert all([await a.wait(lambda a=a: UPLOAD in a.uploads, 90) for a in attackers])
        await asyncio.sleep(1.0)
        for i in range(40):  # 40 uploads at once, 4 per attacking tab, each a different file
            await attackers[i % ATTACKERS].upload(UPLOAD, f"evil{i}.osim", evil + f"<!-- {i} -->".encode())
        during = await _latencies(other, 15, (-10, -20))
        done = [await a.wait(lambda a=a: len([n for n in a.notifications if n["title"].startswith("Model")]) >= 4,
                             180) for a in attackers]
        answers = [n for a in attackers for n in a.notifications if n["title"].startswith("Model")]
        await asyncio.gather(*(c.close() for c in (other, *attackers)))
        return normal, during, done, answers

    normal, during, done, answers = run_isolated(run())
    assert all(done), f"only {len(answers)} of 40 uploads answered"
    assert all("/dev/stdin" not in n["body"] or "skipped" in n["body"] for n in answers)
    med_n, med_d = statistics.median(normal), statistics.median(during)
    assert med_d <= max(3 * med_n, med_n + 0.3), f"median {med_n * 1e3:.0f} ms before, {med_d * 1e3:.0f} ms during"
    assert not [p for p in app.tmp.iterdir() if not p.name.startswith("pymp-")], "an upload left a file"


@pytest.mark.slow  # a load of uploads
def test_six_uploads_of_one_model_and_no_file_left(app):
    data = bundled_osim("gait2354").read_bytes()

    async def run():
        c = client(app)
        await c.connect()
        assert await c.wait(lambda: UPLOAD in c.uploads, 60)
        await c.upload(UPLOAD, "mine.osim", data)  # the first: its grid and meshes are computed once
        assert await c.wait(lambda: any(n["title"] == "Model loaded" for n in c.notifications), 120)
        await asyncio.sleep(3)
        memory.give_back()
        base = memory.rss_mb()
        ok = True
        for k in range(6):  # one after the other, as a student would
            await c.upload(UPLOAD, f"copy{k}.osim", data)
            ok &= await c.wait(lambda k=k: len([n for n in c.notifications if n["title"] == "Model loaded"]) >= k + 2,
                               60)
        await asyncio.sleep(2)
        memory.give_back()
        await c.close()
        return ok, base, memory.rss_mb()

    ok, base, after = run_isolated(run())
    assert ok, "not every upload was answered"
    assert after - base < 150, f"six uploads of one model: {base:.0f} -> {after:.0f} MB"
    assert not [p for p in app.tmp.iterdir() if not p.name.startswith("pymp-")], "an upload left a file"
    assert os.path.isdir(app.tmp)


def test_a_stopped_server_starts_no_collection_when_its_tabs_close(app):
    """App.stop closes every tab: a tab's close noticed after it (viser's disconnect callbacks may still run)
    starts no give-back timer."""

    async def go():
        c = client(app)
        await c.connect(60)
        assert await c.wait(lambda: c.rows is not None, 60)
        end = time.monotonic() + 30
        while not app.tabs and time.monotonic() < end:
            await asyncio.sleep(0.05)

    run_isolated(go())
    cid = next(iter(app.tabs))
    app.stop()
    app._forget(cid)  # a disconnect handled after the stop
    assert app._trim.thread is None or app._trim._cancel.is_set()
