#!/usr/bin/env python
"""The README's first-screen screenshot: a fresh load at 1440x900 in headless Chromium, bones shown.

    python scripts/screenshot_explorer.py [--out docs/explorer.png] [--model LaiUhlrich2022]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "e2e"))
sys.path.insert(0, str(ROOT))  # conftest imports tests.support

from conftest import screenshot_page  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "docs" / "explorer.png"))
    ap.add_argument("--model", help="a bundled model other than the default (launch.py --model)")
    a = ap.parse_args(argv)
    with screenshot_page(*(["--model", a.model] if a.model else [])) as pg:
        pg.wait_for_function("() => document.body.innerText.includes('pelvic tilt')", timeout=60000)
        pg.wait_for_timeout(4000)  # the heatmap and the framing land after the first scene
        for close in pg.locator(".mantine-Notification-closeButton").all():  # "software WebGL" notices
            close.click()
        pg.wait_for_timeout(1500)
        pg.screenshot(path=a.out)
    print(a.out)


if __name__ == "__main__":
    main()
