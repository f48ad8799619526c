"""What the page shows: slider values, the derived-angle table, images and the canvas."""

from __future__ import annotations

import io
import re

import numpy as np
from PIL import Image

SLIDERS = ("\u03b81", "\u03b82", "\u03b83", "Pelvic tilt")


def slider_values(page):
    return [float(v) for v in page.eval_on_selector_all("[role=slider]", "els => els.map(e => e.getAttribute('aria-valuenow'))")]


def press_slider(page, index, key, times=1):
    thumb = page.locator("[role=slider]").nth(index)
    thumb.focus()
    for _ in range(times):
        thumb.press(key)


def derived_angles(page) -> dict:
    """{'ankle': deg, 'knee': ..., 'hip': ..., 'lumbar': ..., 'pelvic tilt': ...} from the live table."""
    text = page.inner_text("body")
    out = {}
    for name in ("ankle", "knee", "hip", "lumbar", "pelvic tilt"):
        m = re.search(rf"^{name}\s+(-?\d+)\u00b0", text, re.M)
        if m:
            out[name] = float(m.group(1))
    m = re.search(r"^foot position\s+([+-]?\d+\.\d+)", text, re.M)
    if m:
        out["foot position"] = float(m.group(1))
    return out


def canvas_png(page) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(page.locator("canvas").first.screenshot())).convert("RGB")).astype(int)


def image_srcs(page):
    return page.eval_on_selector_all("img", "els => els.filter(i => i.naturalHeight > 100).map(i => i.src)")


def body(page):
    return page.inner_text("body")


def wait_text(page, text, timeout=15000):
    page.wait_for_function("t => document.body.innerText.includes(t)", arg=text, timeout=timeout)


def wait_image(page, width: int, height: int, timeout=30000):
    """Until an image of that natural size is on the page (a figure drawn after its folder opened)."""
    page.wait_for_function(
        "s => [...document.images].some(i => i.naturalWidth === s[0] && i.naturalHeight === s[1])", arg=[width, height],
        timeout=timeout)


def image_of_size(page, width: int, height: int, timeout=30000) -> str:
    """The src of the only image of that natural size (a figure rendered at a known size). Waited for: while a figure
    is replaced (drawn off the thread that changed the tab), its new image has no size until decoded."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    try:
        return page.wait_for_function(
            "s => { const a = [...document.images].filter(i => i.naturalWidth === s[0] && i.naturalHeight === s[1]);"
            " return a.length === 1 ? a[0].src : null; }", arg=[width, height], timeout=timeout).json_value()
    except PlaywrightTimeout:
        n = page.eval_on_selector_all("img", "(els, s) => els.filter(i => i.naturalWidth === s[0] && "
                                      "i.naturalHeight === s[1]).length", [width, height])
        raise AssertionError(f"{n} images of {width} x {height}") from None


def wait_change(page, fn, before, timeout=10.0):
    import time

    t = time.time()
    while time.time() - t < timeout:
        now = fn(page)
        if now != before:
            return now
        page.wait_for_timeout(50)
    return fn(page)


def number_input(thumb):
    """The number box beside a slider thumb (a Locator of [role=slider])."""
    return thumb.locator("xpath=ancestor::div[contains(@class,'mantine-Flex-root')][1]"
                         "//input[contains(@class,'NumberInput-input')]")


def set_slider_number(thumb, value):
    """Type a value into the number box beside a slider (no arrow keys: those also move viser's camera)."""
    box = number_input(thumb)
    box.fill(f"{value:g}")
    box.press("Enter")


# A folder's title is followed by the Collapse of its content (aria-hidden while closed). A click has taken effect
# once that flag flipped and the animation ended: open, Mantine drops the inline height it animates; closed, the
# content is display: none.
FOLDER_STATE = "t => { const c = t.nextElementSibling; return c ? c.getAttribute('aria-hidden') : null; }"
FOLDER_SETTLED = """a => { const c = a[0].nextElementSibling; if (!c || c.getAttribute('aria-hidden') === a[1]) return false;
    return a[1] === 'true' ? c.style.display !== 'none' && c.style.height === '' : c.style.display === 'none'; }"""


def open_folder(page, name, timeout=10000):
    """Expand a collapsed folder of the side panel by its title (once: a second click closes it again), then wait
    until its animation is over (it was a fixed 400 ms)."""
    title = page.get_by_text(name, exact=True).first.element_handle()
    before = title.evaluate(FOLDER_STATE)
    title.click()
    page.wait_for_function(FOLDER_SETTLED, arg=[title, before], timeout=timeout)


def click_button(page, name):
    """Click a button as a person would: scrolled to the middle of the side panel first. Left where Playwright's own
    scrolling puts it, a button deep in open folders (Classroom > Presenter > Predict, then reveal) can sit at the
    panel's edge on a loaded machine, where the panel's frame (its bordered Paper) took every click for 30 s."""
    button = page.get_by_role("button", name=name, exact=True).first
    button.evaluate("e => e.scrollIntoView({block: 'center'})")
    button.click()
