"""End to end: a lesson written in the explorer (three steps, reordered, previewed, downloaded and replayed with
`--lesson`), and a class's results (a question to two students, the CSV with both picks)."""

from __future__ import annotations

import csv
import io

import pytest
from conftest import open_page, start_server, stop_server
from helpers import click_button, derived_angles, open_folder, set_slider_number

CODE = "TEACH2"


def field(page, label, tag="input"):
    return page.get_by_text(label, exact=True).first.locator(f"xpath=ancestor::*[.//{tag}][1]//{tag}").first


def click(page, name):
    click_button(page, name)


def wait_text(page, needle, timeout=20.0):
    page.wait_for_function("(t) => document.body.innerText.includes(t)", arg=needle, timeout=timeout * 1000)


def wait_angles(page, want: dict, timeout=5.0):
    for _ in range(int(timeout * 20)):
        got = derived_angles(page)
        if all(got.get(k) == v for k, v in want.items()):
            return
        page.wait_for_timeout(50)
    pytest.fail(f"the angle rows show {derived_angles(page)}, not {want}")


def type_into(box, text):
    box.click()
    box.fill(text)
    box.press("Tab")  # viser sends a text input's value as it changes; Tab leaves the box


def test_lesson_written_in_the_explorer_downloads_and_replays(browser_context, tmp_path):
    from explorer.teaching import lessons

    p, url, _ = start_server(tmp_path)
    try:
        pg = open_page(browser_context, url)
        open_folder(pg, "Lessons")
        open_folder(pg, "Write a lesson")
        type_into(field(pg, "Lesson title"), "Feet and tilt")
        thumbs = pg.locator("[role=slider]")
        # step A: feet back
        set_slider_number(thumbs.nth(0), -25)
        wait_angles(pg, {"ankle": 25})
        type_into(field(pg, "Caption", "textarea"), "Feet back: the rectus femoris gives")
        box = field(pg, "Insert a number")  # a placeholder offered for the selected muscle
        box.click()
        pg.get_by_role("option", name="{support:rect_fem_r}", exact=True).click()
        pg.wait_for_function("() => [...document.querySelectorAll('textarea')].some(t => t.value.includes("
                             "'{support:rect_fem_r}'))", timeout=10000)
        click(pg, "Add this view as a step")
        wait_text(pg, "1 \u00b7 Step 1: Support potential, rect_fem_r")
        # step B: tilted forward, a question for the class
        set_slider_number(thumbs.nth(3), -20)
        wait_angles(pg, {"pelvic tilt": -20})
        type_into(field(pg, "Step title"), "Tilt forward")
        type_into(field(pg, "Caption", "textarea"), "Tilted: {support:rect_fem_r} (was {support:rect_fem_r@1}).")
        field(pg, "Ask the class here (predict, then reveal)").check()
        click(pg, "Add this view as a step")
        wait_text(pg, "2 \u00b7 Tilt forward: Support potential, rect_fem_r \u00b7 asks the class")
        # step C: feet forward, a stray step D deleted, C moved before B
        set_slider_number(thumbs.nth(0), -5)
        wait_angles(pg, {"ankle": 5})
        type_into(field(pg, "Step title"), "Feet forward")
        type_into(field(pg, "Caption", "textarea"), "Feet forward.")
        click(pg, "Add this view as a step")
        wait_text(pg, "3 \u00b7 Feet forward")  # as a person would: the step is listed before the next is typed
        type_into(field(pg, "Caption", "textarea"), "A stray step.")
        click(pg, "Add this view as a step")
        wait_text(pg, "4 \u00b7 Step 4")
        type_into(field(pg, "Step number"), "4")
        click(pg, "Delete")
        pg.wait_for_function("() => !document.body.innerText.includes('4 \u00b7 Step 4')", timeout=10000)
        type_into(field(pg, "Step number"), "3")
        click(pg, "Up")
        wait_text(pg, "2 \u00b7 Feet forward")
        wait_text(pg, "3 \u00b7 Tilt forward")
        click(pg, "Preview the lesson")
        wait_text(pg, "Feet and tilt: step 1 of 3")
        with pg.expect_download(timeout=30000) as d:
            click(pg, "Download the lesson (.yaml)")
        path = tmp_path / "written.yaml"
        d.value.save_as(path)
        pg.close()
    finally:
        stop_server(p)
    lesson = lessons.read_lesson(path)
    assert d.value.suggested_filename == "feet_and_tilt.yaml"
    assert [s.title for s in lesson.steps] == ["Step 1", "Feet forward", "Tilt forward"]
    assert [s.posture[1] for s in lesson.steps] == [-25.0, -5.0, -25.0] and lesson.steps[2].posture[4] == -20.0
    assert lesson.steps[2].predict is not None and lesson.steps[0].camera is not None
    # --lesson replays it: each step's posture and its caption with the model's numbers
    replay = tmp_path / "replay"
    replay.mkdir()
    p2, url2, _ = start_server(replay, "--lesson", str(path))
    try:
        pg = open_page(browser_context, url2)
        wait_angles(pg, {"ankle": 25, "pelvic tilt": 0})
        wait_text(pg, "Feet and tilt: step 1 of 3, Step 1")
        wait_text(pg, "Feet back: the rectus femoris gives ")
        assert "{support" not in pg.inner_text("body")  # the placeholder filled with the model's number
        open_folder(pg, "Lessons")
        click(pg, "Next")
        wait_angles(pg, {"ankle": 5})
        click(pg, "Next")
        wait_angles(pg, {"ankle": 25, "pelvic tilt": -20})
        wait_text(pg, "step 3 of 3, Tilt forward")
        pg.close()
    finally:
        stop_server(p2)


def test_a_question_to_two_students_and_the_results_csv(classroom, tmp_path):
    teacher, ann, bob = classroom(), classroom(), classroom()
    for pg in (teacher, ann, bob):
        open_folder(pg, "Classroom")
    open_folder(teacher, "Presenter")
    type_into(field(teacher, "Presenter code"), CODE)
    click(teacher, "Present")
    wait_text(teacher, "You are presenting")
    labels = {}
    for pg, label in ((ann, "ann-7"), (bob, "")):
        wait_text(pg, "Follow the presenter")
        click(pg, "Follow the presenter")
        if label:
            type_into(field(pg, "Your label (anonymous)"), label)
        labels[pg] = field(pg, "Your label (anonymous)").input_value()
    assert labels[ann] == "ann-7" and labels[bob].startswith("student-")
    wait_text(teacher, "2 tabs follow you")
    click(teacher, "Ask the class")
    for pg, muscle in ((ann, "vas_int_r"), (bob, "soleus_r")):
        wait_text(pg, "colours hidden until the reveal")
        field(pg, "Your pick").click()
        pg.get_by_role("option", name=muscle, exact=True).click()
        click(pg, "Pick")
        wait_text(pg, f"Your pick: {muscle}")
    wait_text(teacher, "Picks: 2")
    click(teacher, "Reveal")
    wait_text(ann, "Revealed:")
    open_folder(teacher, "Class results")
    wait_text(teacher, "of 2 (")
    with teacher.expect_download(timeout=30000) as d:
        click(teacher, "Download results (.csv)")
    rows = list(csv.DictReader(io.StringIO(open(d.value.path(), encoding="utf-8").read())))
    assert d.value.suggested_filename == "class-results.csv"
    assert sorted((r["student"], r["pick"]) for r in rows) == sorted([(labels[ann], "vas_int_r"), (labels[bob], "soleus_r")])
    answer = rows[0]["model_answer"]
    assert answer and all(r["model_answer"] == answer for r in rows)
    assert all(r["right"] == ("right" if r["pick"] == answer else "wrong") for r in rows)
    assert {r["question"] for r in rows} == {"Which muscle will have the largest value here?"}
    assert all(r["theta1"] == "0" and r["theta2"] == "90" for r in rows)  # the posture asked at
    right = sum(r["right"] == "right" for r in rows)
    wait_text(teacher, f"{right} of 2 ({50 * right} %)")
    for pg in (ann, bob):  # a student's tab shows neither the results nor another student's label
        text = pg.inner_text("body")
        assert "of 2 (" not in text and labels[bob if pg is ann else ann] not in text
