"""End to end: slide-ready exports from a 1440x900 window (the panel covers part of the view)."""

from __future__ import annotations

import io

import numpy as np
from helpers import canvas_png, open_folder
from PIL import Image


def download(page, button, timeout=90000):
    with page.expect_download(timeout=timeout) as d:
        page.get_by_role("button", name=button, exact=True).first.click()
    dl = d.value
    return dl.suggested_filename, open(dl.path(), "rb").read()


def set_checkbox(page, label, on):
    box = page.get_by_text(label, exact=True).locator("xpath=ancestor::*[.//input[@type='checkbox']][1]") \
        .locator("input[type=checkbox]").first
    box.check() if on else box.uncheck()
    page.wait_for_timeout(300)


def body_box(img):
    """(x0, x1, y0, y1) of the drawn body: pixels away from white, without the floor line (a long grey
    line at the bottom that is the ground, not the body) and outside the legend and caption areas."""
    h, w = img.shape[:2]
    ink = np.abs(img[..., :3].astype(int) - 255).sum(axis=2) > 60
    grey = (np.abs(img[..., :3].astype(int) - 90).max(axis=2) < 40)
    floor_rows = (grey.sum(axis=1) > 0.15 * w)
    ink[np.convolve(floor_rows, np.ones(9), "same") > 0] = False
    ink[:, int(0.86 * w):] = False  # the legend's column
    ink[int(0.95 * h):, :] = False  # the caption's line
    ys, xs = np.nonzero(ink)
    return xs.min(), xs.max(), ys.min(), ys.max()


def _png(arr):
    buf = io.BytesIO()
    Image.fromarray(arr.astype(np.uint8)).save(buf, format="PNG")
    return buf.getvalue()


def keep(name, data):
    import os

    d = os.environ.get("EXPORTS_KEEP")
    if d:
        open(os.path.join(d, name), "wb").write(data)


def test_png_is_framed_for_itself_with_optional_legend_and_caption(page):
    before = canvas_png(page)
    open_folder(page, "Export")
    set_checkbox(page, "Legend and caption", False)
    name, plain = download(page, "Screenshot (PNG)")
    keep("plain_" + name, plain)
    a = np.asarray(Image.open(io.BytesIO(plain)).convert("RGB"))
    assert a.shape == (1080, 1920, 3)
    x0, x1, y0, y1 = body_box(a)
    assert abs((x0 + x1) / 2 - 960) < 0.10 * 1920, (x0, x1)
    assert y1 - y0 >= 0.5 * 1080, (y0, y1)
    # the muscles are coloured in the export (strong reds or blues present)
    rgb = a.astype(int)
    strong = ((rgb[..., 0] - rgb[..., 2] > 80) | (rgb[..., 2] - rgb[..., 0] > 80)).sum()
    assert strong > 300, strong
    # the user's own view was not moved (compared where neither the panel nor a notification covers it)
    after = canvas_png(page)
    keep("before.png", _png(before))
    keep("after.png", _png(after))
    view = np.s_[200:880, 340:1000]
    assert np.abs(after[view] - before[view]).mean() < 2.0

    set_checkbox(page, "Legend and caption", True)
    name, annotated = download(page, "Screenshot (PNG)")
    keep("annotated_" + name, annotated)
    b = np.asarray(Image.open(io.BytesIO(annotated)).convert("RGB")).astype(int)
    diff = np.abs(b - a.astype(int)).sum(axis=2) > 30
    assert diff[:, int(0.86 * 1920):].mean() > 0.01  # the colour bar, right
    assert diff[int(0.95 * 1080):, :800].mean() > 0.005  # the caption, bottom left
    assert np.allclose(body_box(b.astype(np.uint8)), (x0, x1, y0, y1), atol=6)  # the body framed as before


def test_4k_png_on_request(page):
    open_folder(page, "Export")
    page.locator("input[role=combobox][value='1920\u00d71080']").click()
    page.get_by_role("option", name="3840\u00d72160", exact=True).click()
    page.wait_for_timeout(300)
    name, data = download(page, "Screenshot (PNG)", timeout=180000)
    keep(name, data)
    img = np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))
    assert img.shape == (2160, 3840, 3)
    x0, x1, y0, y1 = body_box(img)
    assert abs((x0 + x1) / 2 - 1920) < 0.10 * 3840 and y1 - y0 >= 0.5 * 2160


def test_trial_animation_gif_with_progress(page):
    open_folder(page, "Trial")  # the default trial is the 13 s real one: animate the short synthetic trial
    page.get_by_role("button", name="Bundled synthetic trial").click()
    page.wait_for_function("() => document.body.innerText.includes('synthetic_sit_to_stand')", timeout=30000)
    open_folder(page, "Export")
    with page.expect_download(timeout=300000) as d:
        page.get_by_role("button", name="GIF", exact=True).first.click()
        page.wait_for_function("() => document.body.innerText.includes('Rendering GIF animation')", timeout=20000)
    data = open(d.value.path(), "rb").read()
    keep(d.value.suggested_filename, data)
    assert d.value.suggested_filename.endswith(".gif")
    im = Image.open(io.BytesIO(data))
    # the bundled synthetic trial: 79 frames at 59.9 Hz -> every 3rd frame, 50 ms each, real time
    assert im.n_frames == 27
    delays = []
    for k in range(im.n_frames):
        im.seek(k)
        delays.append(im.info["duration"])
    assert sum(delays) == 1350
    page.wait_for_function("() => !document.body.innerText.includes('Rendering GIF animation')", timeout=20000)
