#!/usr/bin/env python
"""The README's first-screen screenshot: a fresh load at 1440x900 in headless Chromium, bones shown; and
docs/follow.png, a student's first screen while a presenter is live ("Follow the presenter" above the sliders).

    python scripts/screenshot_explorer.py [--out docs/explorer.png] [--model LaiUhlrich2022] [--follow-out docs/follow.png]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "e2e"))
sys.path.insert(0, str(ROOT))  # conftest imports tests.support

from conftest import CHROMIUM, CHROMIUM_ARGS, PAGE_OPTIONS, open_page, screenshot_page, start_server, stop_server  # noqa: E402
from helpers import open_folder, wait_text  # noqa: E402

CODE = "SHOW42"


def close_notifications(pg):
    for close in pg.locator(".mantine-Notification-closeButton").all():  # "software WebGL" notices
        close.click()


def follow_screenshot(out: str):
    """A presenter's tab presents; another tab, in a window of its own, is photographed."""
    import tempfile

    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as tmp:
        p, url, _ = start_server(Path(tmp), "--presenter-code", CODE)
        try:
            with sync_playwright() as pw:
                b = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
                teacher = open_page(b.new_context(**PAGE_OPTIONS), url)
                student = open_page(b.new_context(**PAGE_OPTIONS), url)
                open_folder(teacher, "Classroom")
                open_folder(teacher, "Presenter")
                box = teacher.get_by_text("Presenter code", exact=True).first.locator("xpath=ancestor::*[.//input][1]//input")
                box.first.fill(CODE)
                box.first.press("Enter")
                teacher.get_by_role("button", name="Present", exact=True).first.click()
                wait_text(teacher, "You are presenting")
                student.get_by_role("button", name="Follow the presenter", exact=True).first.wait_for(state="visible")
                student.wait_for_timeout(2500)
                close_notifications(student)
                student.wait_for_timeout(1500)
                student.screenshot(path=out)
                b.close()
        finally:
            stop_server(p)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "docs" / "explorer.png"))
    ap.add_argument("--model", help="a bundled model other than the default (launch.py --model)")
    ap.add_argument("--follow-out", default=str(ROOT / "docs" / "follow.png"), help="the student's screen ('' for none)")
    a = ap.parse_args(argv)
    with screenshot_page(*(["--model", a.model] if a.model else [])) as pg:
        pg.wait_for_function("() => document.body.innerText.includes('pelvic tilt')", timeout=60000)
        pg.wait_for_timeout(4000)  # the heatmap and the framing land after the first scene
        for close in pg.locator(".mantine-Notification-closeButton").all():  # "software WebGL" notices
            close.click()
        pg.wait_for_timeout(1500)
        pg.screenshot(path=a.out)
    print(a.out)
    if a.follow_out:
        follow_screenshot(a.follow_out)
        print(a.follow_out)


if __name__ == "__main__":
    main()
