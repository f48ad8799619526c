"""End to end at 1440 x 900, the size a class projector or laptop shows: what the first screen holds, that
the muscle colours never vanish (8 fresh loads, bones shown), keys and camera.

The server runs in this process so the test can read each tab's state and camera."""

from __future__ import annotations

import os
import time

import numpy as np
import pytest
from conftest import free_port
from helpers import canvas_png, press_slider, slider_values, wait_change

FRESH_LOADS = int(os.environ.get("STS_FRESH_LOADS", "8"))
HEATMAP_JS = ("() => Array.from(document.querySelectorAll('img')).filter(i => i.naturalWidth === 500 && "
              "i.naturalHeight === 320).map(i => { const r = i.getBoundingClientRect(); "
              "return {src: i.src, top: r.top, bottom: r.bottom, height: r.height}; })")


@pytest.fixture(scope="module")
def app(tmp_path_factory):
    import explorer
    from explorer.app.server import App

    a = App(explorer.load_model(), port=free_port(), exports_dir=str(tmp_path_factory.mktemp("exports")))
    a.cache.grid(explorer.Options())
    yield a
    a.stop()


def load(ctx, app):
    pg = ctx.new_page()
    pg.goto(app.url)
    pg.wait_for_function("() => document.body.innerText.includes('foot position')", timeout=60000)
    return pg


def coloured_pixels(img):
    """(strongly red, strongly blue) pixel counts of a canvas screenshot: the diverging map's ends, not the
    bones (beige), COMs (green/orange), arrow (purple), links (black) or the white background."""
    img = img.copy()
    img[-110:, :110] = 255  # viser's axes gizmo, bottom left
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    red = (r > 140) & (g < 90) & (b < 110) & (r - b > 60)
    blue = (b > 130) & (r < 90) & (b - r > 70) & (g < 190)
    return int(red.sum()), int(blue.sum())


def wait_for_colours(pg, timeout=15.0, least=40):
    """(red, blue) pixel counts once both reach `least`, or the last counts after `timeout` s."""
    deadline, counts = time.time() + timeout, (0, 0)
    while time.time() < deadline:
        counts = coloured_pixels(canvas_png(pg))
        if min(counts) >= least:
            break
        pg.wait_for_timeout(250)
    return counts


def this_tab(app, before):
    deadline = time.time() + 20
    while time.time() < deadline:
        new = set(app.tabs) - before
        if new:
            return app.tabs[max(new)]
        time.sleep(0.05)
    raise AssertionError("no new tab on the server")


def test_muscle_colours_on_every_fresh_load_with_bones(browser_context, app):
    results = []
    for k in range(FRESH_LOADS):
        before = set(app.tabs)
        pg = load(browser_context, app)
        tab = this_tab(app, before)
        assert tab.scene.bones and all(h.visible for h in tab.scene.bones.values()), "bones are not shown"
        counts = wait_for_colours(pg)
        results.append(counts)
        if min(counts) < 40:
            pg.screenshot(path=str(app.exports_dir / f"white_muscles_load{k}.png"))
        pg.close()
    bad = [k for k, c in enumerate(results) if min(c) < 40]
    assert not bad, f"loads {bad} of {FRESH_LOADS} without red and blue muscles (red, blue pixels: {results})"


def test_colours_survive_a_frame_drawn_before_the_first_colours(browser_context, app, monkeypatch):
    """The trigger of the white muscles, forced: the browser draws the muscle lines for seconds before their
    first colours arrive (each tab's first scene update held back 5 s, as a loaded server may). On the code
    of 01c5890 this left every muscle white on the first tab of a server (2 of 2 tries, issue #8 notes);
    the lines are now created with per-vertex colours in a buffer of fixed length."""
    from explorer.app.scene import Scene

    real = Scene.show

    def late_first_show(self, view, arrow_on=True):
        if not getattr(self, "_held_once", False):  # marked on the object: id() values are reused
            self._held_once = True
            time.sleep(5.0)
        return real(self, view, arrow_on)

    monkeypatch.setattr(Scene, "show", late_first_show)
    for k in range(3):
        pg = load(browser_context, app)
        counts = wait_for_colours(pg, timeout=25.0)
        pg.close()
        assert min(counts) >= 40, f"load {k}: muscles without colours after a late first update {counts}"


def test_first_screen_holds_sliders_legend_and_a_live_heatmap(browser_context, app):
    before = set(app.tabs)
    pg = load(browser_context, app)
    tab = this_tab(app, before)
    try:
        pg.wait_for_function(f"() => ({HEATMAP_JS})().length === 1", timeout=30000)
        # measured as a person sees it: once the panel stops moving (images and text still landing shift it)
        heat, deadline = pg.evaluate(HEATMAP_JS)[0], time.time() + 20
        while time.time() < deadline:
            pg.wait_for_timeout(1000)
            now = pg.evaluate(HEATMAP_JS)[0]
            settled = (now["top"], now["height"]) == (heat["top"], heat["height"])
            heat = now  # the latest image: the key press below must change it
            if settled:
                break
        assert heat["top"] >= 0 and heat["bottom"] <= 900 and heat["height"] > 200, heat
        assert pg.evaluate("() => document.scrollingElement.scrollTop") == 0
        for label in ("\u03b81", "\u03b82", "\u03b83", "Pelvic tilt"):
            box = pg.get_by_text(label, exact=False).first.bounding_box()
            assert box and box["y"] + box["height"] <= 900, label
        for row in ("ankle", "pelvic tilt", "foot position", "Quantity"):
            box = pg.get_by_text(row, exact=True).first.bounding_box()
            assert box and box["y"] + box["height"] <= 900, row
        legend = pg.evaluate("() => Array.from(document.querySelectorAll('img')).filter(i => i.naturalWidth === 400)"
                             ".map(i => i.getBoundingClientRect().bottom)")
        assert legend and legend[0] <= 900, "no colour legend on the first screen"
        assert not tab.scene.poly.visible, "the COM polygon is on by default"
        # the heatmap's marker follows theta1
        vals = slider_values(pg)
        press_slider(pg, 0, "ArrowLeft", times=10)
        assert wait_change(pg, slider_values, vals)[0] == vals[0] - 10
        src = wait_change(pg, lambda p: p.evaluate(HEATMAP_JS)[0]["src"], heat["src"])
        assert src != heat["src"], "the heatmap did not change when theta1 moved"
    finally:
        pg.close()


def line_of_sight(cam):
    """The unit vector from the camera's position towards its look-at point."""
    d = np.asarray(cam.look_at, float) - np.asarray(cam.position, float)
    return d / np.linalg.norm(d)


def test_arrow_keys_on_a_slider_leave_the_camera_and_reset_view_returns(browser_context, app):
    before = set(app.tabs)
    pg = load(browser_context, app)
    tab = this_tab(app, before)
    try:
        cam = tab.client.camera
        def framed():  # the tab frames its camera once it is built: wait for that, not a fixed time
            try:
                return tab.scene._camera is not None and np.allclose(cam.position, tab.scene._camera[1], atol=1e-6)
            except AssertionError:  # no camera message from the browser yet
                return False

        # framed, and still framed 1.5 s later: viser's client may put its own initial camera back after showing
        # the framing (the tab then frames it again), so one matching report is not yet the camera
        deadline, since, held = time.time() + 30, None, False
        while time.time() < deadline and not held:
            since = (since or time.time()) if framed() else None
            held = since is not None and time.time() - since >= 1.5
            time.sleep(0.1)
        assert held, f"the tab's framing was not shown and held for 1.5 s (camera at {cam.position})"
        pos0, view0 = np.array(cam.position), line_of_sight(cam)
        press_slider(pg, 2, "ArrowRight", times=8)  # theta3: only the HAT moves
        thumb = pg.locator("[role=slider]").nth(2)
        thumb.press("ArrowUp")
        thumb.press("ArrowDown")
        pg.wait_for_timeout(1500)
        # what the view shows: where the camera is and where it looks. (The orbit point itself may slide along
        # the line of sight with nothing on screen changed: once, under load, viser's client put it at its own
        # initial orbit distance, 2.72 m, from the framed position.) An arrow key reaching the camera rotates it.
        assert np.allclose(cam.position, pos0, atol=1e-6) and np.allclose(line_of_sight(cam), view0, atol=1e-6), \
            "the arrow keys moved the camera"
        assert slider_values(pg)[2] == -90 + 8
        cam.position = tuple(pos0 + np.array([0.8, 0.3, -0.5]))  # as if the user had orbited
        pg.wait_for_timeout(800)
        pg.get_by_role("button", name="Reset view").click()
        deadline = time.time() + 10
        while time.time() < deadline and not np.allclose(cam.position, pos0, atol=1e-3):
            time.sleep(0.1)
        assert np.allclose(cam.position, pos0, atol=1e-3), "Reset view did not return to the sagittal camera"
    finally:
        pg.close()


def test_a_click_on_a_coloured_muscle_selects_it(browser_context, app):
    """Clicking a strongly red muscle pixel in the 3D view selects a muscle (viser's click on the band mesh
    over the lines), and the Muscle list shows it."""
    before = set(app.tabs)
    pg = load(browser_context, app)
    tab = this_tab(app, before)
    try:
        wait_for_colours(pg)
        img = canvas_png(pg)
        r, g, b = img[..., 0], img[..., 1], img[..., 2]
        red = (r > 140) & (g < 90) & (b < 110) & (r - b > 60)
        red[:, int(0.6 * img.shape[1]):] = False  # the panel's colour bar and heatmap
        ys, xs = np.nonzero(red)
        assert len(ys) > 40, "no red muscle to click"
        k = len(ys) // 2
        box = pg.locator("canvas").first.bounding_box()
        first = tab.state.selected
        pg.mouse.click(box["x"] + int(xs[k]), box["y"] + int(ys[k]))
        deadline = time.time() + 20
        while time.time() < deadline and tab.state.selected == first:
            time.sleep(0.1)
        chosen = tab.state.selected
        assert chosen != first, f"the click left {first} selected"
        tab.state.wait_idle()
        pg.wait_for_function("(m) => Array.from(document.querySelectorAll('select, input')).some(e => e.value === m) "
                             "|| document.body.innerText.includes(m)", arg=chosen, timeout=20000)
    finally:
        pg.close()
