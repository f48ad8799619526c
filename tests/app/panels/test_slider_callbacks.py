"""Slider moves that arrive faster than they are shown (over websockets, the server in this process): viser runs
each update's callback in its thread pool, so two can run at once and finish out of order. The tab must end
on the newest value, and never send an older one back to the slider the user is moving."""

from __future__ import annotations

import asyncio
import threading
import time

import pytest

from explorer.app.state import TabState
from tests.support.viser_ws import client_for, run_isolated, running_app

THETA1 = "\u03b81"


@pytest.fixture()
def app(tmp_path):
    with running_app(tmp_path / "exports") as a:
        yield a


def only_tab(app):
    (tab,) = app.tabs.values()
    return tab


def trial_panel(tab):
    from explorer.app.panels.trial import TrialPanel

    return next(p for p in tab.panels if isinstance(p, TrialPanel))


def posture_panel(tab):
    from explorer.app.panels.posture import PosturePanel

    return next(p for p in tab.panels if isinstance(p, PosturePanel))


def sliders_show(panel):
    return tuple(float(h.value) for h in panel.sliders.values())


async def connected(app):
    """A client whose tab is built and showing its posture text, and that tab's posture panel."""
    c = client_for(app)
    await c.connect()
    assert await c.wait(lambda: c.rows is not None and len(app.tabs) == 1, 60)
    return c, only_tab(app), posture_panel(only_tab(app))


async def moves(c, uuid, values, gap_s=0.03):
    for v in values:
        await c.set_value(uuid, v)
        await asyncio.sleep(gap_s)  # each move's callback starts (and reads the slider) before the next arrives


def test_frame_moves_finishing_out_of_order_leave_the_newest_frame(app, monkeypatch):
    real = TabState.show_frame

    def slow_odd_frames(self, f):  # an odd frame takes long to show: the next, even one overtakes it
        if f % 2:
            time.sleep(0.25)
        return real(self, f)

    monkeypatch.setattr(TabState, "show_frame", slow_odd_frames)

    async def run():
        c = client_for(app)
        await c.connect()
        assert await c.wait(lambda: "Frame" in c.sliders and c.rows is not None and len(app.tabs) == 1, 60)
        uuid = c.sliders["Frame"]
        c.gui_values.pop(uuid, None)  # from here on: only what the server sends back during the moves
        await moves(c, uuid, [float(f) for f in range(1, 13)])  # the last (even) overtakes the one before
        tab = only_tab(app)
        settled = await c.wait(lambda: tab.state.frame == 12 and "frame 13/" in trial_panel(tab).info.content, 10)
        await asyncio.sleep(1.0)  # anything late would land now
        await c.close()
        return settled, tab.state.frame, c.gui_values.get(uuid), trial_panel(tab).info.content

    settled, frame, slider, info = run_isolated(run())
    assert settled and frame == 12 and "frame 13/" in info, f"the tab ended on frame {frame} ({info!r}), not 12"
    assert slider in (None, 12.0), f"the server sent the Frame slider back to {slider}"


def test_posture_moves_finishing_out_of_order_leave_the_newest_posture(app, monkeypatch):
    real = TabState.set_posture

    def slow_odd_angles(self, values, theta0=None, echo=False):
        if int(values[0]) % 2:
            time.sleep(0.25)
        return real(self, values, theta0, echo)

    monkeypatch.setattr(TabState, "set_posture", slow_odd_angles)

    async def run():
        c = client_for(app)
        await c.connect()
        assert await c.wait(lambda: c.rows is not None and len(app.tabs) == 1, 60)
        await moves(c, c.slider(THETA1), [float(-v) for v in range(1, 13)])
        tab = only_tab(app)
        settled = await c.wait(lambda: tab.state.posture[0] == -12.0 and c.rows["ankle"] == 12, 10)
        await asyncio.sleep(1.0)
        await c.close()
        return settled, tab.state.posture[0], c.rows["ankle"]

    settled, theta1, ankle = run_isolated(run())
    assert settled and theta1 == -12.0 and ankle == 12, f"the tab ended at theta1 {theta1}, ankle {ankle}, not -12"


def test_a_move_while_the_tab_shows_a_posture_is_kept(app):
    """A preset (or a trial frame) being shown in one thread while the user moves a slider in another: the move
    counts (before, the shown posture's echo guard dropped it), and the sliders end showing the tab's posture."""
    shown_posture = (-10.0, 80.0, -70.0, -5.0)

    async def run():
        c, tab, panel = await connected(app)
        # showing the pelvic tilt takes long: the user's move arrives while theta1..3 are already shown
        panel.sliders["pelvic_tilt"].on_update(lambda e: e.client is None and time.sleep(0.6))
        shown = threading.Thread(target=tab.state.set_posture, args=(shown_posture,), kwargs={"echo": True})
        shown.start()
        assert await c.wait(lambda: panel.sliders["theta3"].value == -70.0, 5)
        await c.set_value(c.slider(THETA1), -30.0)
        await asyncio.to_thread(shown.join, 10)
        settled = await c.wait(lambda: c.rows["ankle"] == 30 and tab.state.posture[0] == -30.0, 10)
        await c.close()
        return settled, tab.state.posture, sliders_show(panel)

    settled, posture, sliders = run_isolated(run())
    assert settled and posture == (-30.0, *shown_posture[1:]), f"the tab holds {posture}: the move was lost"
    assert sliders == posture, f"the sliders show {sliders}, the tab holds {posture}"


def test_a_posture_beyond_table_1_widens_the_sliders_and_is_shown_whole(app):
    """A trial frame or search result outside Table 1's ranges: the wider ranges are switched on, and the tab
    keeps that posture and its foot angle (the range change does not put the sliders' old values back)."""
    from explorer.app.panels.posture import WIDE

    beyond = (-50.0, 120.0, -160.0, 25.0)

    async def run():
        c, tab, panel = await connected(app)
        await asyncio.to_thread(tab.state.set_posture, beyond, 4.0, True)
        settled = await c.wait(lambda: tuple(tab.state.view.result.postures[0]) == (4.0, *beyond), 10)
        await asyncio.sleep(0.5)  # anything late would land now
        await c.close()
        ranges = {k: (h.min, h.max) for k, h in panel.sliders.items()}
        return settled, tab.state.posture, tab.state.theta0, sliders_show(panel), panel.wide.value, ranges

    settled, posture, theta0, sliders, wide, ranges = run_isolated(run())
    assert settled and posture == beyond and theta0 == 4.0, f"the tab holds {posture}, theta0 {theta0}"
    assert sliders == beyond and wide, f"the sliders show {sliders}, wider ranges {wide}"
    assert ranges == {k: tuple(map(float, v)) for k, v in WIDE.items()}
