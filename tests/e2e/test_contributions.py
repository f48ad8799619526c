"""End to end, what each muscle did: computed from the Trial folder, the muscles coloured by their contribution
along the timeline, the chart over the rises, the frame's numbers, an export, and an OpenSim force file."""

from __future__ import annotations

import re

import numpy as np
from helpers import body, canvas_png, open_folder, wait_text

from explorer.osim.loading import ASSETS

FOLDER = "What each muscle did"


def compute(page):
    open_folder(page, "Trial")
    wait_text(page, "opencap_sts_mocap", timeout=20000)
    open_folder(page, FOLDER)
    page.get_by_role("button", name="Compute forces and contributions").click()
    wait_text(page, "Closure residual", timeout=60000)


def frame_slider(page):
    return page.locator("[role=slider][aria-valuemax='1327']")


def go_to_frame(page, n):
    s = frame_slider(page)
    s.focus()
    for _ in range(n):
        s.press("ArrowRight")
    page.wait_for_function("n => document.body.innerText.includes(`frame ${n}/1328`)", arg=n + 1, timeout=30000)


def reddish(img) -> int:
    """Pixels of the canvas on the colour map's red side (RdBu_r: blue at least 0.4 of green, unlike the orange
    COM sphere and notice; the axes gizmo's red x axis in the corner and the side panel's charts left out)."""
    img = img[:, :1000].copy()  # the 3D view: the side panel lies over the canvas from x ~ 1040 at 1440 wide
    img[-120:, :120] = 255
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(((r - g > 50) & (r - b > 50) & (b > 0.4 * g)).sum())


def pick(page, current, option):
    page.locator(f"input[role=combobox][value='{current}']").click()
    page.get_by_role("option", name=option, exact=True).click()


def test_contributions_are_computed_charted_and_colour_the_muscles_along_the_timeline(page):
    compute(page)
    text = body(page)
    assert "434 of 1328 frames computed (5 rises" in text
    assert re.search(r"Closure residual \u2264 \d\.\de-1\d m/s\u00b2", text)
    assert "forces from static optimization" in text
    # the chart: 5.2 x 4.8 in at 80 dpi
    srcs = page.eval_on_selector_all("img", "els => els.filter(i => i.naturalWidth === 416 && i.naturalHeight === 384)"
                                     ".map(i => i.src)")
    assert len(srcs) == 1
    go_to_frame(page, 70)  # momentum transfer of the first rise
    wait_text(page, "Frame 71: support", timeout=20000)
    page.wait_for_timeout(1500)
    before = canvas_png(page)
    pick(page, "potentials (as before)", "Support contribution (trial)")
    # the tab's colouring (the Quantity dropdown) and this folder's both show it
    page.wait_for_function("() => document.querySelectorAll(\"input[role=combobox][value='Support contribution (trial)']\")"
                           ".length === 2", timeout=20000)
    page.wait_for_timeout(2000)
    after = canvas_png(page)
    changed = np.abs(after - before).sum(axis=2) > 60
    assert changed.mean() > 0.001, f"the muscles' colours did not change ({changed.mean():.5f} of the pixels)"
    # the vasti push the body up hard here: red muscle pixels (the diverging map's positive end)
    assert reddish(after) > 200, f"{reddish(after)} red pixels"
    # the colouring follows the timeline: back on the chair nothing is computed, the muscles go white
    frame_slider(page).press("Home")
    wait_text(page, "Frame 1: not computed", timeout=20000)
    page.wait_for_timeout(2000)
    seated = canvas_png(page)
    assert reddish(seated) < 50, f"{reddish(seated)} red pixels on an uncomputed frame"


def test_contributions_export_and_a_force_file_of_another_model_is_refused(page, tmp_path):
    compute(page)
    with page.expect_download(timeout=60000) as dl:
        page.get_by_role("button", name="PNG", exact=True).last.click()
    assert dl.value.suggested_filename == "opencap_sts_mocap_contributions.png"
    path = tmp_path / "c.png"
    dl.value.save_as(path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with page.expect_file_chooser() as fc:
        page.get_by_role("button", name="Forces from a file (.sto)").click()
    fc.value.set_files(str(ASSETS / "forces" / "arm26_StaticOptimization_force.sto"))
    wait_text(page, "arm26_StaticOptimization_force.sto", timeout=30000)
    wait_text(page, "a force file for another model", timeout=30000)
    assert "forces from static optimization" in body(page)  # what was shown stays
