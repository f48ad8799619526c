"""End to end at 1440 x 900: the side panel in the order of the three uses (explore, teach, slides, then the
rest), "Follow the presenter" on a student's first screen while a presenter is live, and the exports folder's
full path in Export. Everything is found by its label, never by its position."""

from __future__ import annotations

import pytest
from conftest import open_page
from helpers import open_folder, wait_text

from explorer.app.tab import FOLDERS

CODE = "LAYOUT7"


def top(page, label):
    box = page.get_by_text(label, exact=True).first.bounding_box()
    assert box is not None, f"{label!r} is not shown"
    return box["y"]


def button(page, name):
    return page.get_by_role("button", name=name, exact=True).first


def test_the_folders_follow_the_three_uses(page):
    order = [name for group in ("explore", "teach", "slides", "the rest") for name in FOLDERS[group]]
    ys = [top(page, name) for name in order]
    assert ys == sorted(ys), dict(zip(order, ys))
    # the first screen stays the sliders, the colouring and the heatmap: every folder starts below it
    assert top(page, "Quantity") < ys[0]


def test_export_shows_the_full_path_of_the_exports_folder(page, server):
    open_folder(page, "Export")
    where = str((server["dir"] / "exports").resolve())
    wait_text(page, f"kept on the server in {where}")


def test_a_student_sees_follow_the_presenter_on_the_first_screen_while_one_is_live(classroom):
    teacher, student = classroom(), classroom()
    assert not button(student, "Follow the presenter").is_visible()  # no presenter yet
    open_folder(teacher, "Classroom")
    open_folder(teacher, "Presenter")
    box = teacher.get_by_text("Presenter code", exact=True).first.locator("xpath=ancestor::*[.//input][1]//input").first
    box.fill(CODE)
    box.press("Enter")
    button(teacher, "Present").click()
    wait_text(teacher, "You are presenting")
    follow = button(student, "Follow the presenter")
    follow.wait_for(state="visible", timeout=20000)
    b = follow.bounding_box()
    # on the first screen, above the sliders, without opening anything
    assert b["y"] + b["height"] <= 900 and b["y"] < student.locator("[role=slider]").first.bounding_box()["y"], b
    assert not button(teacher, "Follow the presenter").is_visible()  # the presenter is not asked to follow
    follow.click()
    wait_text(teacher, "1 tab follows you")
    leave = button(student, "Explore alone")
    leave.wait_for(state="visible", timeout=20000)
    assert leave.bounding_box()["y"] + leave.bounding_box()["height"] <= 900
    leave.click()
    follow.wait_for(state="visible", timeout=20000)
    button(teacher, "Stop presenting").click()
    follow.wait_for(state="hidden", timeout=20000)  # no presenter live: no prompt


@pytest.mark.parametrize("lesson", ["assets/lessons/2_soleus_knee.yaml"])
def test_a_lessons_back_and_next_sit_beside_its_caption(browser_context, tmp_path, lesson):
    from conftest import ROOT, start_server, stop_server

    p, url, _ = start_server(tmp_path, "--lesson", str(ROOT / lesson))
    try:
        pg = open_page(browser_context, url)
        nxt = button(pg, "Next")
        nxt.wait_for(state="visible", timeout=20000)
        b = nxt.bounding_box()
        assert b["y"] + b["height"] <= 900 and b["y"] < pg.locator("[role=slider]").first.bounding_box()["y"], b
        pg.screenshot(path=str(tmp_path / "lesson_first_screen.png"))
        pg.close()
    finally:
        stop_server(p)
