"""End to end, beyond the paper: trials, capacity, what-if A/B and search, the user's model, 3D check."""

from __future__ import annotations

import re
import subprocess
import time

import numpy as np
import pytest
from conftest import open_page, start_server
from helpers import body, derived_angles, image_of_size, open_folder, slider_values, wait_change, wait_image, wait_text

from explorer.osim.loading import bundled_osim
from explorer.trials.trial import TRIALS_DIR

WALK_IK = str(TRIALS_DIR / "subject01_walk1_ik.mot")
GAIT2392_OSIM = str(bundled_osim("gait2392"))


def fig4_src(page):
    """The Figure-4 timeline image (4.6 x 4.8 in at 100 dpi: the only 460 x 480 image)."""
    return image_of_size(page, 460, 480)


def frame_no(page):
    m = re.search(r"frame (\d+)/(\d+)", body(page))
    return int(m.group(1)), int(m.group(2))


def upload(page, button, path):
    with page.expect_file_chooser() as fc:
        page.get_by_role("button", name=button).first.click()
    fc.value.set_files(str(path))


def test_trial_timeline_moves_body_and_figure4_marker(page):
    open_folder(page, "Trial")
    wait_text(page, "opencap_sts_mocap")  # the default: the real motion-capture sit-to-stand
    wait_text(page, "\u2014 frame ", timeout=30000)  # its frame text comes with its Figure 4 (the paced redraw)
    assert frame_no(page) == (1, 1328)
    wait_text(page, "momentum transfer")
    angles0, fig0 = derived_angles(page), fig4_src(page)
    frame = page.locator("[role=slider][aria-valuemax='1327']")
    frame.focus()
    for _ in range(12):
        frame.press("ArrowRight")
    page.wait_for_function("() => document.body.innerText.includes('frame 13/1328')", timeout=20000)
    angles = wait_change(page, derived_angles, angles0)
    assert angles != angles0, "the body did not follow the timeline"
    fig1 = wait_change(page, fig4_src, fig0)
    assert fig1 != fig0, "the Figure-4 current-frame marker did not move"
    # the sliders show the trial's posture at that frame
    assert slider_values(page)[:4] != [0.0, 90.0, -90.0, 0.0]


def test_play_and_pause(page):
    open_folder(page, "Trial")
    start = frame_no(page)[0]
    page.get_by_role("button", name="Play", exact=True).click()
    page.get_by_role("button", name="Pause", exact=True).wait_for(timeout=5000)
    page.wait_for_timeout(800)
    f1 = frame_no(page)[0]
    assert f1 != start, "playback did not advance"
    page.get_by_role("button", name="Pause", exact=True).click()
    page.get_by_role("button", name="Play", exact=True).wait_for(timeout=5000)
    page.wait_for_timeout(300)
    f2 = wait_change(page, lambda p: frame_no(p)[0], -1)
    for _ in range(10):  # a frame already being drawn when Pause was pressed may still land (loaded machine)
        page.wait_for_timeout(200)
        if frame_no(page)[0] == f2:
            break
        f2 = frame_no(page)[0]
    page.wait_for_timeout(700)
    assert frame_no(page)[0] == f2, "playback did not pause"
    wait_text(page, "frames/s")
    fps = float(re.search(r"last playback (\d+) frames/s", body(page)).group(1))
    assert fps >= 5, f"playback at {fps} frames/s"


def test_trial_upload_with_theta0(page, tmp_path):
    open_folder(page, "Trial")
    upload(page, "Load trial (.mot/.sto/.csv)", WALK_IK)
    wait_text(page, "subject01_walk1_ik", timeout=20000)
    wait_text(page, "No phase marked")  # an uploaded IK file alone has no stance
    upload(page, "Stance from GRF (.mot)", WALK_IK.replace("_ik", "_grf"))
    wait_text(page, "Shaded red: stance", timeout=20000)
    frame = page.locator("[role=slider][aria-valuemax='72']")
    frame.focus()
    frame.press("ArrowRight")
    wait_text(page, "frame 2/73")
    m = re.search(r"\u03b80 = ([+-]\d+\.\d)\u00b0", body(page))
    assert m and abs(float(m.group(1))) > 5, "theta0 of the walking trial should be far from 0"
    # the line under the sliders shows the same foot angle, not "0 fixed"
    page.wait_for_function("() => document.body.innerText.includes('(from the trial)')", timeout=10000)

    def foot_line(p):
        m0 = re.search(r"\u03b80 \(foot\) = ([\u2212-]?\d+\.\d)\u00b0 \(from the trial\)", body(p))
        return float(m0.group(1).replace("\u2212", "-")) if m0 else None

    # the line follows the frame once its posture is evaluated (a loaded machine: not at once)
    shown = foot_line(page) if foot_line(page) == float(m.group(1)) else wait_change(page, foot_line, foot_line(page))
    for _ in range(20):
        if shown == float(m.group(1)):
            break
        page.wait_for_timeout(250)
        shown = foot_line(page)
    assert shown == float(m.group(1)), shown
    assert "0\u00b0 fixed (foot flat)" not in body(page)
    # the derived OpenSim angles are the file's own (frame 2), theta0 included
    rows = [ln.split() for ln in open(WALK_IK).read().split("endheader")[1].strip().splitlines()]
    cols, row = rows[0], [float(x) for x in rows[2]]
    for _ in range(40):  # the table follows once frame 2 is evaluated (a loaded machine: not at once)
        angles = derived_angles(page)
        if abs(angles["knee"] - row[cols.index("knee_angle_r")]) <= 1.0:
            break
        page.wait_for_timeout(250)
    for name, col in (("ankle", "ankle_angle_r"), ("knee", "knee_angle_r"), ("hip", "hip_flexion_r")):
        assert abs(angles[name] - row[cols.index(col)]) <= 1.0, (name, angles[name], row[cols.index(col)])


def test_launch_trial_flag_marks_stance(tmp_path, browser_context):
    p, url, _ = start_server(tmp_path, "--trial", WALK_IK)
    try:
        pg = open_page(browser_context, url)
        open_folder(pg, "Trial")
        wait_text(pg, "subject01_walk1_ik")
        wait_text(pg, "Shaded red: stance")
        pg.close()
    finally:
        p.terminate()
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()


def _cap_top(page):
    return float(re.search(r"Highest upward acceleration ([\d.]+) m/s", body(page)).group(1))


def test_strength_changes_capacity(page):
    open_folder(page, "Capacity & strength")
    wait_text(page, "Highest upward acceleration")
    top0 = _cap_top(page)
    imgs0 = page.eval_on_selector_all("img", "els => els.map(i => i.src)")
    s = page.locator("[role=slider][aria-valuemin='-100']")
    s.focus()
    for _ in range(8):
        s.press("ArrowLeft")
    wait_text(page, "quadriceps -40%")
    page.wait_for_function("t => !document.body.innerText.includes(t)",
                           arg=f"Highest upward acceleration {top0:.1f} m/s", timeout=10000)
    assert _cap_top(page) < top0, "weaker quadriceps should lower the highest upward acceleration"
    imgs = wait_change(page, lambda p: p.eval_on_selector_all("img", "els => els.map(i => i.src)"), imgs0)
    assert imgs != imgs0, "capacity bars did not change"


def _compare_numbers(page):
    text = body(page)
    i = text.find("\u0394 capacity")
    assert i >= 0, "no compare table"
    return [float(x) for x in re.findall(r"[+-]\d+\.\d+", text[i:text.find("Support potential in", i)])]


def test_pin_a_and_compare(page):
    open_folder(page, "What-if: A/B and search")
    page.get_by_role("button", name="Pin as A").click()
    wait_text(page, "\u0394 capacity")
    from helpers import press_slider

    before = slider_values(page)
    press_slider(page, 3, "ArrowLeft", times=10)  # pelvic tilt -10
    wait_change(page, slider_values, before)
    deadline = time.time() + 10
    while time.time() < deadline:
        nums = _compare_numbers(page)
        if nums and np.abs(nums).max() > 0:
            break
        page.wait_for_timeout(200)
    assert nums and np.abs(nums).max() > 0, "the compare table shows no change"


def test_search_and_jump(page):
    open_folder(page, "What-if: A/B and search")
    page.get_by_role("button", name="Search postures").click()
    wait_text(page, "Top 10:", timeout=30000)
    m = re.search(r"^1\s+(-?\d+)\s+(-?\d+)\s+(-?\d+)\s+(-?\d+)\s+[\d.]+$", body(page), re.M)
    assert m, "no first result in the table"
    best = [float(x) for x in m.groups()]
    before = slider_values(page)
    page.get_by_role("button", name="Jump to result").click()
    after = wait_change(page, slider_values, before)
    assert after[:4] == best, (after[:4], best)


def test_broken_model_upload_keeps_model(page, tmp_path):
    bad = tmp_path / "broken.osim"
    bad.write_text("<OpenSimDocument Version='40000'><Model name='broken'><BodySet><objects>")
    open_folder(page, "Model & groups")
    wait_text(page, "Model gait2354 (")
    upload(page, "Upload .osim", bad)
    # The upload crosses the websocket in chunks: on a loaded 2-core machine it can take a while.
    wait_text(page, "Model not loaded", timeout=45000)
    wait_text(page, "broken.osim was not loaded")
    text = body(page)
    assert "Still using gait2354" in text
    note = text[text.find("Model not loaded"):].splitlines()
    assert len([ln for ln in note[1:2] if ln.strip()]) == 1  # one line of error under the title
    # the page still works
    before = derived_angles(page)
    from helpers import press_slider

    press_slider(page, 1, "ArrowRight", times=3)
    assert wait_change(page, derived_angles, before) != before


def test_gait2392_model_choice(page):
    open_folder(page, "Model & groups")
    wait_text(page, "Model gait2354 (")
    # viser dropdowns are Mantine selects: click the one showing the current model, then the option
    page.locator("input[role=combobox][value='gait2354 (default)']").click()
    page.get_by_role("option", name="gait2392", exact=True).click()
    wait_text(page, "Model gait2392 (", timeout=30000)
    wait_text(page, "foot position")


def test_laiuhlrich_model_choice(page):
    open_folder(page, "Model & groups")
    wait_text(page, "Model gait2354 (")
    page.locator("input[role=combobox][value='gait2354 (default)']").click()
    page.get_by_role("option", name="LaiUhlrich2022 (OpenCap)", exact=True).click()
    wait_text(page, "Model LaiUhlrich2022 (", timeout=60000)
    wait_text(page, "foot position")


def test_3d_check(page):
    pytest.importorskip("opensim")
    open_folder(page, "3D check")
    page.get_by_role("button", name="Check against 3D OpenSim").click()
    wait_text(page, "OpenSim took", timeout=60000)
    text = body(page)
    assert "2D welded" in text and "bilateral" in text
    secs = float(re.search(r"OpenSim took ([\d.]+) s", text).group(1))
    assert secs < 30


def test_3d_check_on_an_uploaded_model(page):
    """An upload's file is gone once read (issue #9): the 3D check still runs, from the bytes kept with it."""
    pytest.importorskip("opensim")
    open_folder(page, "Model & groups")
    upload(page, "Upload .osim", GAIT2392_OSIM)
    wait_text(page, "Model gait2392_thelen2003muscle (", timeout=30000)
    open_folder(page, "3D check")
    page.get_by_role("button", name="Check against 3D OpenSim").click()
    wait_text(page, "OpenSim took", timeout=90000)
    text = body(page)
    assert "no .osim" not in text and "not available for OpenSim" not in text and " failed" not in text
    r = float(re.search(r"correlation r = (-?\d+\.\d+)", text).group(1))
    assert r > 0.8, r  # 3D numbers of this model, not noise (0.88 at the default posture; the unit test: exact)


def test_sum_groups_and_valid_model_upload(page):
    open_folder(page, "Model & groups")
    open_folder(page, "Trial")
    wait_text(page, "Model gait2354 (")
    wait_image(page, 460, 480)  # the Trial folder's timeline, drawn once the folder is open (a loaded machine: later)
    fig0 = fig4_src(page)
    page.get_by_text("Sum muscle groups", exact=True).locator("xpath=ancestor::*[.//input[@type='checkbox']][1]") \
        .locator("input[type=checkbox]").first.check()
    wait_text(page, "mean potential of the members")
    assert wait_change(page, fig4_src, fig0) != fig0, "Figure 4 did not regroup"
    upload(page, "Upload .osim", GAIT2392_OSIM)
    wait_text(page, "Model gait2392_thelen2003muscle (", timeout=30000)
    before = derived_angles(page)
    from helpers import press_slider

    press_slider(page, 0, "ArrowLeft", times=3)
    assert wait_change(page, derived_angles, before) != before


def _sagittal_svg(page):
    if not page.get_by_role("button", name="SVG", exact=True).first.is_visible():
        open_folder(page, "Export")
    with page.expect_download(timeout=60000) as d:
        page.get_by_role("button", name="SVG", exact=True).first.click()  # the sagittal figure's SVG
    return open(d.value.path(), "rb").read()


def test_capacity_colouring_follows_strength_on_a_fixed_scale(page):
    from helpers import set_slider_number

    page.locator("input[role=combobox][value='Support potential']").click()
    page.get_by_role("option", name="Support capacity", exact=True).click()
    open_folder(page, "Legend")
    wait_text(page, "Muscle colour: Support capacity")
    text = body(page)
    m = re.search(r"fixed symmetric scale \u00b1([\d.]+) m s\u207b\u00b2", text)
    assert m and 1.0 < float(m.group(1)) < 100.0, "no capacity scale in m s^-2 in the legend"
    assert "strength: nominal strength" in text
    open_folder(page, "Capacity & strength")
    # tibialis anterior: the largest support capacity at the initial posture (saturated red on this scale)
    page.locator("input[role=combobox][value='quadriceps']").click()
    page.get_by_role("option", name="dorsiflexors", exact=True).click()
    page.wait_for_timeout(500)
    svg0 = _sagittal_svg(page)
    assert b"m s" in svg0  # the figure's colour bar is in m s^-2 too
    set_slider_number(page.locator("[role=slider][aria-valuemin='-100']"), -100)
    wait_text(page, "strength: dorsiflexors \u2212100%")
    # the scale is fixed per model: a weaker group shows paler (here white), on the same scale
    assert f"\u00b1{m.group(1)} m s\u207b\u00b2" in body(page)
    svg1 = _sagittal_svg(page)
    colours = lambda svg: set(re.findall(rb"stroke: ?(#[0-9a-f]{6})", svg))
    assert colours(svg1) != colours(svg0), "the muscle colours did not follow the strength change"


def test_an_opensim_3x_model_with_a_path_actuator_uploads_and_moves(page, tmp_path):
    """Another lab's OpenSim 3.x file (the tutorial's 3.x subject01) with an exoskeleton's cable added:
    read as OpenSim converts it, the cable named as not a muscle, the body drawn and moving."""
    import gzip

    from tests.support import REFERENCE

    text = gzip.decompress((REFERENCE / "subject01_format30000.osim.gz").read_bytes()).decode()
    cable = ('<PathActuator name="assist"><GeometryPath><PathPointSet><objects>'
             '<PathPoint name="a1"><location>0 0 0</location><body>pelvis</body></PathPoint>'
             '<PathPoint name="a2"><location>0 0 0</location><body>tibia_r</body></PathPoint>'
             '</objects></PathPointSet></GeometryPath><optimal_force>300</optimal_force></PathActuator>')
    at = text.index("<objects>", text.index("<ForceSet")) + len("<objects>")
    f = tmp_path / "lab_subject_3x.osim"
    f.write_text(text[:at] + cable + text[at:])
    open_folder(page, "Model & groups")
    upload(page, "Upload .osim", f)
    wait_text(page, "Model lab_subject_3x (subject01, 46 right-side muscles)", timeout=30000)
    wait_text(page, "Not muscles, so not shown: PathActuator 'assist'.")
    assert "was not loaded" not in body(page)
    before = derived_angles(page)
    from helpers import press_slider

    press_slider(page, 0, "ArrowLeft", times=3)
    assert wait_change(page, derived_angles, before) != before
