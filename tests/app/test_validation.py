"""explorer/app/validation.py: GUI values are checked before viser applies them (unit and websocket)."""

from __future__ import annotations

import asyncio
from types import SimpleNamespace

import pytest

from explorer.app.validation import problem
from tests.support.viser_ws import run_isolated, running_app

NAN, INF = float("nan"), float("inf")


def slider(v=0.0, lo=-40.0, hi=0.0):
    return SimpleNamespace(value=v, min=lo, max=hi)


def test_problem_numbers():
    assert problem(slider(), -10.0) is None and problem(slider(), 0) is None
    for bad, why in ((NAN, "finite"), (INF, "finite"), (-INF, "finite"), (1000.0, "range"), (-40.5, "range"),
                     ("5", "number"), (None, "number"), (True, "number"), ([1], "number")):
        assert why in (problem(slider(), bad) or ""), (bad, problem(slider(), bad))


def test_problem_choices_flags_texts_tuples():
    dd = SimpleNamespace(value="a", options=("a", "b"))
    assert problem(dd, "b") is None
    assert "choices" in problem(dd, "c") and "choices" in problem(dd, 1)
    cb = SimpleNamespace(value=False)
    assert problem(cb, True) is None and problem(cb, 1) is not None
    tx = SimpleNamespace(value="")
    assert problem(tx, "x") is None and problem(tx, "x" * 10_000) is not None and problem(tx, 3) is not None
    v3 = SimpleNamespace(value=(0.0, 0.0, 0.0))
    assert problem(v3, [1, 2, 3]) is None and problem(v3, [1, NAN, 3]) and problem(v3, [1, 2])


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """The default App in this process (tests/app/test_server.py starts launch.py's); each test opens a tab of its own."""
    with running_app(tmp_path_factory.mktemp("validation") / "ex") as app:
        yield f"ws://127.0.0.1:{app.server.get_port()}"


def test_bad_slider_values_are_refused_and_the_posture_stays(server):
    import viser

    from tests.support.viser_ws import ViserClient

    async def run():
        c = ViserClient(server, viser.__version__)
        await c.connect()
        assert await c.wait(lambda: c.rows is not None and "Quantity" in c.widgets, 60)
        t1 = c.slider("\u03b81")
        await c.set_value(t1, -12.0)
        assert await c.wait(lambda: c.rows["ankle"] == 12, 30)
        refused = 0
        for bad in (NAN, INF, -INF, 1000.0, -41.0, "x", None):
            await c.set_value(t1, bad)
            refused += 1
            assert await c.wait(lambda: len([n for n in c.notifications if n["title"] == "Value refused"]) >= refused,
                                20), f"no refusal for {bad!r}"
            assert c.gui_values[t1] == -12.0  # the widget is set back to the kept value
        # a client setting the slider's range itself is ignored, so 1000 is still out of range
        await c.send({"type": "GuiUpdateMessage", "uuid": t1, "updates": {"max": 5000.0, "value": 1000.0}})
        refused += 1
        assert await c.wait(lambda: len([n for n in c.notifications if n["title"] == "Value refused"]) >= refused, 20)
        await c.set_value(c.widget("Quantity"), "No such quantity")
        refused += 1
        assert await c.wait(lambda: len([n for n in c.notifications if n["title"] == "Value refused"]) >= refused, 20)
        await asyncio.sleep(0.5)
        assert c.rows["ankle"] == 12, c.rows  # the posture never changed
        assert not c.red_notifications, c.red_notifications
        bodies = [n["body"] for n in c.notifications if n["title"] == "Value refused"]
        assert any("nan" in b and "finite" in b for b in bodies) and any("1000" in b and "range" in b for b in bodies)
        await c.set_value(t1, -30.0)  # and a good value still works
        assert await c.wait(lambda: c.rows["ankle"] == 30, 30)
        await c.close()

    run_isolated(run())


def test_oversized_upload_is_refused_before_buffering(server):
    import viser

    from tests.support.viser_ws import ViserClient

    async def run():
        c = ViserClient(server, viser.__version__)
        await c.connect()
        assert await c.wait(lambda: c.uploads, 60), "no upload button"
        label = next(iter(c.uploads))
        await c.send({"type": "FileTransferStartUpload", "source_component_uuid": c.uploads[label],
                      "transfer_uuid": "t1", "filename": "huge.osim", "mime_type": "", "part_count": 1000,
                      "size_bytes": 10**10})
        assert await c.wait(lambda: any(n["title"] == "Upload refused" for n in c.notifications), 20)
        await c.close()

    run_isolated(run())
