"""explorer/app/upload_answers.py over websockets (viser's own protocol, tests/support/viser_ws.py; the server in this
process): every upload gets exactly one answer naming its own file, a re-upload is announced under its new
name, and model switches while the sliders move leave the log clean and the scene on the new model."""

from __future__ import annotations

import asyncio
import logging
import re
import threading
import time

import pytest

from explorer.app import upload_answers
from explorer.app.view_geometry import sagittal_muscles
from explorer.osim.loading import bundled_osim
from tests.support.viser_ws import client_for, run_isolated, running_app

UPLOAD = "Upload .osim"
THETA1 = "\u03b81"
ANSWER = re.compile(r"^(\S+\.osim): ")


@pytest.fixture()
def app(tmp_path, caplog):
    caplog.set_level(logging.INFO, logger="explorer")
    with running_app(tmp_path / "exports") as a:
        yield a


client = client_for


def model_answers(c):
    return [n for n in c.notifications if n["title"] in ("Model loaded", "Model not loaded")]


def errors(caplog):
    return [r.getMessage()[:300] for r in caplog.records if r.levelno >= logging.WARNING]


@pytest.mark.slow  # a load of uploads
def test_forty_uploads_back_to_back_forty_answers_each_naming_its_file(app, caplog):
    data = bundled_osim("gait2354").read_bytes()
    names = [f"upload{i:02d}.osim" for i in range(40)]

    async def run():
        c = client(app)
        await c.connect()
        assert await c.wait(lambda: UPLOAD in c.uploads and c.rows is not None, 90)
        for i, name in enumerate(names):  # each a different file: none is a cache hit
            await c.upload(UPLOAD, name, data + f"<!-- {i} -->".encode())
        answered = await c.wait(lambda: len(model_answers(c)) >= 40, 240)
        await c.wait(lambda: False, 1.0)  # nothing answered twice afterwards
        await c.close()
        return answered, model_answers(c)

    answered, answers = run_isolated(run())
    assert answered, f"{len(answers)} answers to 40 uploads"
    named = [ANSWER.match(n["body"]).group(1) for n in answers]
    assert sorted(named) == names, "each upload answered once, under its own name"
    busy = [n for n in answers if "busy:" in n["body"]]
    loaded = [n for n in answers if n["title"] == "Model loaded"]
    assert loaded and busy and len(loaded) + len(busy) == 40, [n["body"] for n in answers]
    assert all(re.search(r"busy: \d uploads of this tab are still being read, try again$", n["body"]) for n in busy)
    assert all(n["body"].endswith("54 muscles") for n in loaded)
    assert not errors(caplog) and "Traceback" not in caplog.text


def test_same_bytes_under_a_new_name_announced_under_the_new_name(app, caplog):
    data = bundled_osim("gait2392").read_bytes()

    async def run():
        c = client(app)
        await c.connect()
        assert await c.wait(lambda: UPLOAD in c.uploads and c.rows is not None, 90)
        await c.upload(UPLOAD, "first.osim", data)
        assert await c.wait(lambda: len(model_answers(c)) >= 1, 120)
        await c.upload(UPLOAD, "second.osim", data)  # a content-cache hit
        assert await c.wait(lambda: len(model_answers(c)) >= 2, 120)
        await c.close()
        return model_answers(c), c.gui_values.get(c.widgets["Model"]["uuid"])

    answers, picked = run_isolated(run())
    assert [n["body"] for n in answers] == ["first.osim: 92 muscles", "second.osim: 92 muscles"]
    assert picked == "second (uploaded)"
    assert not errors(caplog)


@pytest.mark.slow  # load: switches under a stream of moves
def test_model_switches_while_the_sliders_move(app, caplog):
    other = bundled_osim("gait2392").read_bytes()

    async def run():
        c = client(app)
        await c.connect()
        assert await c.wait(lambda: UPLOAD in c.uploads and c.rows is not None, 90)
        moving = True

        async def move():
            k = 0
            while moving:
                await c.set_value(c.slider(THETA1), float(-10 - k % 25))
                k += 1
                await asyncio.sleep(0.01)

        task = asyncio.get_running_loop().create_task(move())
        pick = c.widgets["Model"]["uuid"]
        for label in ("gait2392", "gait2354 (default)", "LaiUhlrich2022 (OpenCap)", "gait2392") * 3:
            await c.set_value(pick, label)
            await asyncio.sleep(0.4)
        await c.upload(UPLOAD, "mine.osim", other)  # and an upload's switch, from the upload worker
        assert await c.wait(lambda: len(model_answers(c)) >= 1, 120)
        await asyncio.sleep(1.0)
        moving = False
        await task
        await c.set_value(c.slider(THETA1), -33.0)
        shown = await c.wait(lambda: c.rows["ankle"] == 33, 30)
        scene = scene_of(next(iter(app.tabs.values())))
        await c.close()
        return shown, c.red_notifications, model_answers(c), scene

    shown, red, answers, scene = run_isolated(run())
    assert shown and not red, red
    assert answers[0]["body"] == "mine.osim: 92 muscles"
    assert not errors(caplog), errors(caplog)
    assert scene["model"].startswith("upload/") and scene["view_model_is_model"]  # the uploaded model, drawn
    assert scene["bones"] and scene["bones"] <= scene["bodies"] and not scene["removed"]
    assert scene["muscle_segments"] == scene["model_segments"]
    assert "Showing view" not in caplog.text and "removed" not in caplog.text


def scene_of(tab) -> dict:
    """What the tab's scene holds, server side, once its state is idle."""
    s = tab.state
    assert s.wait_idle()
    res = s.view.result
    return {"model": s.model.source, "view_model_is_model": s.view.model is s.model, "bodies": set(res.bodies),
            "bones": set(tab.scene.bones), "removed": [b for b, h in tab.scene.bones.items() if h._impl.removed],
            "muscle_segments": len(tab.scene.muscles.points), "model_segments": len(sagittal_muscles(res)[0])}


def test_busy_answer_names_the_file_and_the_queue(monkeypatch):
    monkeypatch.setattr(upload_answers.READ_TIME, "seconds", 0.1)  # reads this quick: only the count makes busy
    notes = []

    class Client:
        def add_notification(self, title, body, **k):
            notes.append((title, body, k.get("color")))

    class File:
        def __init__(self, name):
            self.name, self.content = name, b""

    import threading

    gate = threading.Event()
    u = upload_answers.Uploads(Client())
    for i in range(6):
        u.arrived(File(f"C:\\Users\\me\\f{i}.osim"), lambda f: gate.wait(10) and "fine", ("M loaded", "M not loaded"))
    assert notes == [("M not loaded", f"f{i}.osim: busy: 4 uploads of this tab are still being read, try again",
                      "yellow") for i in (4, 5)]
    gate.set()
    for _ in range(200):
        if len(notes) == 6:
            break
        threading.Event().wait(0.02)
    assert [n[1] for n in notes[2:]] == [f"f{i}.osim: fine" for i in range(4)]  # in arrival order, one at a time


def test_an_upload_that_would_wait_over_two_seconds_is_answered_busy_at_once(monkeypatch):
    """As uploads take 1.5 s lately, a second one behind one being read would be answered after about 3 s:
    it is answered "busy" as it arrives; once the queue is empty, the next is read again."""
    monkeypatch.setattr(upload_answers.READ_TIME, "seconds", 1.5)
    notes, gate = [], threading.Event()

    class Client:
        def add_notification(self, title, body, **k):
            notes.append((title, body, k.get("color"), time.monotonic()))

    class File:
        def __init__(self, name):
            self.name, self.content = name, b""

    u = upload_answers.Uploads(Client())
    t0 = time.monotonic()
    u.arrived(File("slow.osim"), lambda f: gate.wait(10) and "read", ("M loaded", "M not loaded"))
    u.arrived(File("behind.osim"), lambda f: "never read", ("M loaded", "M not loaded"))
    assert [n[:3] for n in notes] == [("M not loaded", "behind.osim: busy: 1 uploads of this tab are still being "
                                                       "read, try again", "yellow")]
    assert notes[0][3] - t0 < 0.5
    gate.set()
    for _ in range(200):
        if len(notes) == 2 and u.pending() == 0:
            break
        time.sleep(0.02)
    assert notes[1][1] == "slow.osim: read" and u.pending() == 0
    u.arrived(File("next.osim"), lambda f: "read too", ("M loaded", "M not loaded"))  # nothing ahead: read
    for _ in range(200):
        if len(notes) == 3:
            break
        time.sleep(0.02)
    assert notes[2][1] == "next.osim: read too"
