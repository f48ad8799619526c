"""End to end: the classroom (a presenter and a follower), and the three bundled lessons stepping."""

from __future__ import annotations

import re
import time

import pytest
from conftest import open_page
from helpers import click_button, derived_angles, open_folder, set_slider_number, slider_values

CODE = "TEACH1"


def text_input(page, label):
    return page.get_by_text(label, exact=True).first.locator("xpath=ancestor::*[.//input][1]//input").first


def click(page, name):
    click_button(page, name)


def wait_text(page, needle, timeout=20.0):
    page.wait_for_function("(t) => document.body.innerText.includes(t)", arg=needle, timeout=timeout * 1000)


def wait_angles(page, want: dict, timeout=2.0):
    """Until the live angle rows show `want` (name -> deg); returns the seconds it took (or fails)."""
    t0 = time.time()
    while time.time() - t0 < timeout:
        got = derived_angles(page)
        if all(got.get(k) == v for k, v in want.items()):
            return time.time() - t0
        page.wait_for_timeout(50)
    pytest.fail(f"within {timeout} s the angle rows showed {derived_angles(page)}, not {want}")


def teacher_and_student(classroom):
    """Two pages: the first presents (with the code), the second follows it."""
    teacher, student = classroom(), classroom()
    for pg in (teacher, student):
        open_folder(pg, "Classroom")
    open_folder(teacher, "Presenter")
    text_input(teacher, "Presenter code").fill(CODE)
    text_input(teacher, "Presenter code").press("Enter")
    click(teacher, "Present")
    wait_text(teacher, "You are presenting")
    wait_text(student, "Follow the presenter")
    click(student, "Follow the presenter")
    wait_text(teacher, "1 tab follows you")
    return teacher, student


def test_presenter_follower_leave_rejoin(classroom):
    teacher, student = teacher_and_student(classroom)
    # the presenter moves theta1: the follower's live angle rows show the same posture within 2 s
    thumbs = teacher.locator("[role=slider]")
    set_slider_number(thumbs.nth(0), -25)
    wait_angles(teacher, {"ankle": 25})
    took = wait_angles(student, {"ankle": 25, "knee": -90, "hip": 65}, timeout=2.0)
    assert slider_values(student)[0] == -25
    # the follower leaves and moves its own slider: the presenter's posture does not change
    click(student, "Explore alone")
    wait_text(teacher, "0 tabs follow you")
    set_slider_number(student.locator("[role=slider]").nth(1), 80)
    wait_angles(student, {"knee": -80})
    teacher.wait_for_timeout(1000)
    assert derived_angles(teacher)["knee"] == -90 and slider_values(teacher)[:2] == [-25, 90]
    # the presenter moves on; the student, alone, does not follow
    set_slider_number(thumbs.nth(0), -30)
    wait_angles(teacher, {"ankle": 30})
    student.wait_for_timeout(1000)
    assert derived_angles(student)["ankle"] == 25
    # it rejoins and mirrors again at once, then follows the next move
    click(student, "Follow the presenter")
    wait_angles(student, {"ankle": 30, "knee": -90}, timeout=2.0)
    set_slider_number(thumbs.nth(3), -15)
    wait_angles(student, {"pelvic tilt": -15, "ankle": 30}, timeout=2.0)
    print(f"follower mirrored the presenter's theta1 in {took:.2f} s")


def test_wrong_code_does_not_present(classroom):
    pg = classroom()
    open_folder(pg, "Classroom")
    open_folder(pg, "Presenter")
    text_input(pg, "Presenter code").fill("WRONG9")
    click(pg, "Present")
    wait_text(pg, "wrong presenter code")
    assert "You are presenting" not in pg.inner_text("body")


def test_three_lessons_load_and_step(browser_context, server, tmp_path):
    import explorer
    from explorer.analyses import explain
    from explorer.dynamics.posture import opensim_angles
    from explorer.teaching import lesson_values, lessons

    pg = open_page(browser_context, server["url"])
    try:
        open_folder(pg, "Lessons")
        model = explorer.load_model()
        for path in lessons.bundled_lessons():
            lesson = lessons.read_lesson(path)
            caps = lesson_values.captions(model, lesson)
            box = pg.get_by_text("Lesson", exact=True).first.locator("xpath=ancestor::*[.//input][1]//input").first
            box.click()
            pg.get_by_role("option", name=lesson.title, exact=True).click()
            click(pg, "Load lesson")
            for k, step in enumerate(lesson.steps):
                if k:
                    click(pg, "Next")
                wait_text(pg, f"step {k + 1} of {len(lesson.steps)}")
                first_words = re.sub(r"\s+", " ", caps[k])[:60]
                wait_text(pg, first_words)
                ankle, knee, hip, lumbar, tilt = opensim_angles([step.posture])[0]
                wait_angles(pg, {"ankle": round(ankle) + 0.0, "knee": round(knee) + 0.0, "hip": round(hip) + 0.0,
                                 "pelvic tilt": round(tilt) + 0.0}, timeout=5.0)
            click(pg, "Back")
            wait_text(pg, f"step {len(lesson.steps) - 1} of {len(lesson.steps)}")
            if "soleus" in path.name:
                click(pg, "Back")
                click(pg, "Back")
                click(pg, "Back")
                wait_text(pg, "step 1 of 5")
                open_folder(pg, "Joint accelerations")
                wait_text(pg, "Per newton of soleus_r tension")
                knee = explorer.analyses.joint_accelerations.table(explorer.evaluate(model, [lesson.steps[0].posture]),
                                                          "soleus_r").rows[1]
                wait_text(pg, f"+{explain.format_number(knee.value, 4)}")  # the table's knee row, to 4 digits
                pg.wait_for_timeout(1500)
                pg.screenshot(path=str(tmp_path / "lesson.png"))
                open_folder(pg, "How it is computed")
                wait_text(pg, "Mass matrix")
                click(pg, "Copy as LaTeX")
                pg.wait_for_function("() => (window.__stsCopied || '').includes('begin{array}')", timeout=10000)
                copied = pg.evaluate("() => window.__stsCopied")
                assert r"\mathrm{kg\,m^2}" in copied and "soleus" in copied
                open_folder(pg, "Joint accelerations")  # close them again
                open_folder(pg, "How it is computed")
                click(pg, "Next")
        # a teacher's own file, uploaded: a bad one is refused with one line naming the file and the field
        bad = tmp_path / "mine.yaml"
        bad.write_text("title: Mine\nsteps:\n  - posture: {theta1: ten, theta2: 90, theta3: -90, pelvic_tilt: 0}\n"
                       "    quantity: Support potential\n    muscle: vas_int_r\n    caption: c\n")
        with pg.expect_file_chooser() as fc:
            click(pg, "Upload a lesson (.yaml/.json)")
        fc.value.set_files(str(bad))
        wait_text(pg, "mine.yaml: steps[1].posture.theta1: 'ten' is not a finite number of degrees")
        bad.write_text(bad.read_text().replace("theta1: ten", "theta1: -35"))
        with pg.expect_file_chooser() as fc:
            click(pg, "Upload a lesson (.yaml/.json)")
        fc.value.set_files(str(bad))
        wait_text(pg, "Mine: step 1 of 1")
        wait_angles(pg, {"ankle": 35}, timeout=5.0)
    finally:
        pg.close()


def test_predict_then_reveal(classroom):
    teacher, student = teacher_and_student(classroom)
    click(teacher, "Ask the class")
    wait_text(student, "colours hidden until the reveal")
    open_folder(student, "Exact values")
    wait_text(student, "Hidden until the reveal")  # the values table (and bars, heatmap, colours) hidden
    box = student.get_by_text("Your pick", exact=True).first.locator("xpath=ancestor::*[.//input][1]//input").first
    box.click()
    student.get_by_role("option", name="vas_int_r", exact=True).click()
    click(student, "Pick")
    wait_text(student, "Your pick: vas_int_r")
    wait_text(teacher, "Picks: 1")
    assert re.search(r"vas_int_r\s+1\s+█", teacher.inner_text("body"))  # the presenter's histogram
    click(teacher, "Reveal")
    wait_text(student, "Revealed:")
    wait_text(student, "sorted by support")  # the values are back (the exact-values table)
    assert "colours hidden" not in student.inner_text("body")
