"""End to end, OpenCap sessions: `launch.py --session` opens the explorer on the subject's model with its
trials listed in the Trial folder; a session .zip uploaded in the Model folder does the same for that tab
(timed: a session of three trials must open within 5 s)."""

from __future__ import annotations

import io
import os
import subprocess
import time
import zipfile

import pytest
from conftest import open_page, start_server
from helpers import body, open_folder, wait_text

from explorer.trials.session import EXAMPLE_SESSION

OPEN_BUDGET_S = 5.0


@pytest.fixture(scope="module")
def session_server(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("session_server")
    p, url, port = start_server(tmp, "--session", str(EXAMPLE_SESSION))
    yield url
    p.terminate()
    try:
        p.wait(10)
    except subprocess.TimeoutExpired:
        p.kill()


def test_launch_with_a_session_lists_its_model_and_trials(browser_context, session_server):
    page = open_page(browser_context, session_server)
    try:
        open_folder(page, "Trial")
        wait_text(page, "Session OpenCapData_example", timeout=20000)
        text = body(page)
        assert "model LaiUhlrich2022_scaled.osim, 72.0 kg, 1.78 m; 2 trial(s): squats1.mot, STS1.mot" in text
        # the sit-to-stand shown first: its frame text comes with its Figure 4, drawn by the paced redraw
        wait_text(page, "STS1 \u2014 frame 1/1328", timeout=30000)
        wait_text(page, "5 repetitions", timeout=30000)
        page.locator("input[role=combobox][value='STS1.mot']").click()
        page.get_by_role("option", name="squats1.mot", exact=True).click()
        wait_text(page, "squats1 \u2014 frame 1/1346", timeout=30000)
        wait_text(page, "not a sit-to-stand", timeout=30000)
        open_folder(page, "Model & groups")
        assert page.locator("input[role=combobox][value='LaiUhlrich2022_scaled (session)']").count() == 1
    finally:
        page.close()


def _three_trials_zip() -> bytes:
    """The example session with a third trial (the sit-to-stand again, renamed), zipped as OpenCap does."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for p in sorted(EXAMPLE_SESSION.rglob("*")):
            if p.is_file():
                z.write(p, f"OpenCapData_three/{p.relative_to(EXAMPLE_SESSION).as_posix()}")
        z.write(EXAMPLE_SESSION / "OpenSimData" / "Kinematics" / "STS1.mot",
                "OpenCapData_three/OpenSimData/Kinematics/STS2.mot")
    return buf.getvalue()


@pytest.mark.serial  # measures time: run alone (bash scripts/test.sh); the launch test above times nothing
def test_a_session_zip_uploaded_in_the_model_folder_opens_within_five_seconds(page, tmp_path):
    """Timed from the file handed to the page to the trials listed, and to the first sit-to-stand shown with
    its figures. The 5 s budget is asserted on a machine not loaded by others (load average below its core
    count, as CI runs): on a shared one the wall clock measures the others' work too; it is printed always."""
    f = tmp_path / "OpenCapData_three.zip"
    f.write_bytes(_three_trials_zip())
    open_folder(page, "Model & groups")
    open_folder(page, "Trial")
    with page.expect_file_chooser() as fc:
        page.get_by_role("button", name="Open an OpenCap session (.zip)").first.click()
    start = time.perf_counter()
    fc.value.set_files(str(f))
    wait_text(page, "3 trial(s): squats1.mot, STS1.mot, STS2.mot", timeout=60000)
    listed = time.perf_counter() - start
    wait_text(page, "STS1 \u2014 frame 1/1328", timeout=60000)
    shown = time.perf_counter() - start
    load = os.getloadavg()[0] / (os.cpu_count() or 1)
    print(f"session of three trials: listed {listed:.2f} s, first sit-to-stand shown {shown:.2f} s after the upload "
          f"(load average {load:.1f} per core)")
    assert page.locator("input[role=combobox][value='LaiUhlrich2022_scaled (session)']").count() == 1
    if load < 1.0:
        assert shown <= OPEN_BUDGET_S
