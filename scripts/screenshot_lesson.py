#!/usr/bin/env python
"""The README's lesson screenshot: the soleus lesson's first step (knee acceleration colouring, the joint arcs,
the "Joint accelerations" table) in headless Chromium. Writes docs/lesson.png and, with the
"Joint accelerations" folder open, docs/joint_accelerations.png.

    python scripts/screenshot_lesson.py [--out docs/lesson.png]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "e2e"))
sys.path.insert(0, str(ROOT))  # conftest imports tests.support

from conftest import screenshot_page  # noqa: E402
from helpers import open_folder  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "docs" / "lesson.png"))
    a = ap.parse_args(argv)
    with screenshot_page("--lesson", str(ROOT / "assets" / "lessons" / "2_soleus_knee.yaml")) as pg:
        pg.wait_for_function("() => document.body.innerText.includes('step 1 of 5')", timeout=30000)
        for close in pg.locator(".mantine-Notification-closeButton").all():  # "software WebGL" notices
            close.click()
        pg.wait_for_timeout(2500)
        pg.screenshot(path=a.out)
        open_folder(pg, "Joint accelerations")
        pg.wait_for_timeout(1000)
        pg.get_by_text("differentiated with the HAT rigid", exact=False).first.scroll_into_view_if_needed()
        pg.wait_for_timeout(500)
        pg.screenshot(path=str(Path(a.out).with_name("joint_accelerations.png")))
    print(a.out)


if __name__ == "__main__":
    main()
