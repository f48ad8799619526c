"""End-to-end fixtures: launch.py in a subprocess on a free port, headless Debian Chromium via Playwright."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import pytest

from explorer.app.tab import FOLDERS
from tests.support import free_port  # noqa: F401 (the e2e tests import it from here)

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--headless", "--no-sandbox",
                 "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]


def start_server(tmp: Path, *extra, port=None):
    port = port or free_port()
    log = open(tmp / "server.log", "w")
    p = subprocess.Popen([sys.executable, str(ROOT / "launch.py"), "--port", str(port), "--exports",
                          str(tmp / "exports"), *extra], cwd=tmp, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}/"
    deadline = time.time() + 30
    while time.time() < deadline:
        if p.poll() is not None:
            raise RuntimeError(f"launch.py exited {p.returncode}: {(tmp / 'server.log').read_text()[-2000:]}")
        try:
            urllib.request.urlopen(url, timeout=1).read(100)
            return p, url, port
        except OSError:
            time.sleep(0.2)
    p.kill()
    raise RuntimeError("launch.py did not serve within 30 s")


def stop_server(p):
    p.terminate()
    try:
        p.wait(10)
    except subprocess.TimeoutExpired:
        p.kill()


@pytest.fixture(scope="session")
def server(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("server")
    p, url, port = start_server(tmp)
    yield {"url": url, "port": port, "dir": tmp, "proc": p}
    stop_server(p)


LAST_FOLDER = FOLDERS["the rest"][-1]
PAGE_OPTIONS = dict(viewport={"width": 1440, "height": 900}, accept_downloads=True)


@pytest.fixture(scope="session")
def browser():
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"{CHROMIUM} not installed (Debian chromium is needed for the end-to-end tests)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("playwright (python package) not installed")
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        yield b
        b.close()


@pytest.fixture(scope="session")
def browser_context(browser):
    """One window for the tests that hold one page at a time (each new page is the window's front tab)."""
    ctx = browser.new_context(**PAGE_OPTIONS)
    yield ctx
    ctx.close()


class Windows:
    """Pages each in a window of their own, as a class's tabs are (each student's in front on their own
    screen). Tabs behind another in one window get a frame only now and then in headless Chromium: every
    click or wait on them took about 2 s."""

    def __init__(self, browser):
        self.browser, self.contexts = browser, []

    def new_page(self):
        ctx = self.browser.new_context(**PAGE_OPTIONS)
        self.contexts.append(ctx)
        return ctx.new_page()

    def close(self):
        for ctx in self.contexts:
            ctx.close()


@pytest.fixture()
def windows(browser):
    """`windows.new_page()`: a page in a new window (for tests that hold several pages at once)."""
    w = Windows(browser)
    yield w
    w.close()


@pytest.fixture()
def classroom(windows, tmp_path, request):
    """A server of its own with the test module's presenter CODE; calling it opens one more tab, each in a
    window of its own."""
    p, url, _ = start_server(tmp_path, "--presenter-code", request.module.CODE)
    pages = []
    try:
        yield lambda: pages.append(open_page(windows, url)) or pages[-1]
    finally:
        for pg in pages:
            pg.close()
        stop_server(p)


def open_page(ctx, url):
    page = ctx.new_page()
    page.goto(url)
    page.wait_for_selector("canvas", timeout=30000)
    page.wait_for_selector("[role=slider]", timeout=30000)
    # the side panel is drawn once the posture grid exists
    page.wait_for_function("() => document.body.innerText.includes('foot position')", timeout=30000)
    # the whole panel built: its last folder is there
    page.wait_for_function("t => document.body.innerText.includes(t)", arg=LAST_FOLDER, timeout=30000)
    wait_for_images(page)
    return page


def wait_for_images(page, timeout=30000):
    page.wait_for_function(
        "() => Array.from(document.querySelectorAll('img')).filter(i => i.naturalHeight > 100).length >= 2",
        timeout=timeout)


@pytest.fixture()
def page(browser_context, server):
    pg = open_page(browser_context, server["url"])
    yield pg
    pg.close()


@contextlib.contextmanager
def screenshot_page(*server_args):
    """A fresh server and a fresh 1440x900 Chromium page on it, for the README's screenshot scripts."""
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as tmp:
        p, url, _ = start_server(Path(tmp), *server_args)
        try:
            with sync_playwright() as pw:
                ctx = pw.chromium.launch_persistent_context(str(Path(tmp) / "profile"), executable_path=CHROMIUM,
                                                            args=CHROMIUM_ARGS, headless=True,
                                                            viewport={"width": 1440, "height": 900})
                try:
                    yield open_page(ctx, url)
                finally:
                    ctx.close()
        finally:
            p.terminate()
            p.wait(10)
