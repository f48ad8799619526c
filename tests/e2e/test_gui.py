"""End to end: the page a user sees, driven in headless Chromium."""

from __future__ import annotations

import io
import subprocess
import sys
import time

import numpy as np
from conftest import ROOT, free_port, open_page
from helpers import canvas_png, derived_angles, image_srcs, open_folder, press_slider, set_slider_number, slider_values, wait_change
from PIL import Image


def test_bad_model_is_one_line_exit_2():
    p = subprocess.run([sys.executable, str(ROOT / "launch.py"), "--model", "/nonexistent/model.osim",
                        "--port", str(free_port())], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "error" in p.stderr


def test_port_taken_exits_nonzero(server, tmp_path):
    p = subprocess.run([sys.executable, str(ROOT / "launch.py"), "--port", str(server["port"])],
                       capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert p.returncode != 0
    assert "in use" in p.stderr and "Traceback" not in p.stderr


def test_each_slider_updates_angles_scene_and_heatmap(page):
    angles0 = derived_angles(page)
    assert angles0["knee"] == -90 and angles0["hip"] == 90 and angles0["lumbar"] == 0
    for i, key in enumerate(("ArrowLeft", "ArrowRight", "ArrowLeft", "ArrowLeft")):
        before_vals = slider_values(page)
        before_angles = derived_angles(page)
        before_canvas = canvas_png(page)
        before_imgs = image_srcs(page)
        press_slider(page, i, key, times=5)
        vals = wait_change(page, slider_values, before_vals)
        assert vals[i] != before_vals[i], f"slider {i} did not move"
        assert [v for j, v in enumerate(vals) if j != i] == [v for j, v in enumerate(before_vals) if j != i]
        angles = wait_change(page, derived_angles, before_angles)
        assert angles != before_angles, f"slider {i}: derived angles did not change"
        imgs = wait_change(page, image_srcs, before_imgs)
        assert imgs != before_imgs, f"slider {i}: side-panel images (heatmap marker / bars) did not change"
        page.wait_for_timeout(300)
        diff = np.abs(canvas_png(page) - before_canvas).sum(axis=2)
        assert (diff > 30).sum() > 200, f"slider {i}: the 3D view did not change"
    # theta2 changed by +5: knee flexion follows Eq. 18 (knee = -theta2)
    assert derived_angles(page)["knee"] == -slider_values(page)[1]


def test_constraint_violation_is_shown(page):
    assert "Constraint violated" not in page.inner_text("body")
    # hip = theta2 + theta1 - tilt = 75 - 40 - 10 = 25 deg; lumbar = hip + theta3 = -125: flexion > 90
    # Typed into the number boxes, one at a time (key presses in a burst raced the updates).
    for i, value in ((0, -40), (1, 75), (2, -150), (3, 10)):
        set_slider_number(page.locator("[role=slider]").nth(i), value)
        page.wait_for_timeout(150)
    page.wait_for_function("() => document.body.innerText.includes('Constraint violated')", timeout=20000)


def _download(page, button, timeout=60000):
    with page.expect_download(timeout=timeout) as d:
        page.get_by_role("button", name=button, exact=True).first.click()
    dl = d.value
    return dl.suggested_filename, open(dl.path(), "rb").read()


def test_screenshot_png_of_requested_size(page, server):
    open_folder(page, "Export")
    name, data = _download(page, "Screenshot (PNG)")
    img = np.asarray(Image.open(io.BytesIO(data)).convert("RGB")).astype(int)
    assert name.endswith(".png") and img.shape == (1080, 1920, 3)
    # real content: many non-white pixels, several colours, not the GUI (no panel on the right edge)
    nonwhite = (img.sum(axis=2) < 720).mean()
    assert 0.01 < nonwhite < 0.9, nonwhite
    assert len(np.unique(img.reshape(-1, 3) // 16, axis=0)) > 20
    assert (server["dir"] / "exports" / name).exists()


def test_vector_and_table_exports(page):
    open_folder(page, "Export")
    name, data = _download(page, "SVG")  # first 'SVG' button: the sagittal figure
    assert name.startswith("sagittal") and data.lstrip().startswith(b"<?xml") and b"<svg" in data[:2000]
    name, data = _download(page, "Posture table (CSV)")
    text = data.decode()
    assert name.endswith(".csv") and "rect_fem_r" in text and "support_m_s-2_N-1" in text


def test_two_clients_no_cross_talk(windows, server):
    a = open_page(windows, server["url"])
    b = open_page(windows, server["url"])
    try:
        b_vals, b_angles = slider_values(b), derived_angles(b)
        press_slider(a, 3, "ArrowLeft", times=10)  # pelvic tilt in tab A
        a_vals = wait_change(a, slider_values, b_vals)
        assert a_vals[3] == b_vals[3] - 10
        wait_change(a, derived_angles, b_angles)
        time.sleep(1.0)
        assert slider_values(b) == b_vals and derived_angles(b) == b_angles
        press_slider(b, 0, "ArrowLeft", times=3)
        wait_change(b, slider_values, b_vals)
        assert slider_values(a) == a_vals and slider_values(b)[0] == b_vals[0] - 3
    finally:
        a.close()
        b.close()


def test_bad_choice_shows_notification_and_server_keeps_serving(page):
    open_folder(page, "Heatmap axes")
    page.locator("input[value='\u03b83']").first.click()  # the heatmap's y-axis dropdown
    page.get_by_role("option", name="\u03b81", exact=True).click()  # same axis as x: not a heatmap
    page.wait_for_function("() => document.body.innerText.includes('choose two different axes')", timeout=15000)
    before = derived_angles(page)
    press_slider(page, 0, "ArrowLeft", times=2)
    assert wait_change(page, derived_angles, before) != before  # still serving this tab
