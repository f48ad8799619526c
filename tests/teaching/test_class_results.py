"""explorer/teaching/class_results.py and the hub's results: every question asked keeps its picks under the
labels the tabs chose; the CSV and the share right; only the presenter sees them, and they go with its session."""

import csv
import io

import numpy as np
import pytest

import explorer
from explorer.teaching import class_results
from explorer.teaching.classroom import Classroom
from explorer.teaching.predict_reveal import Poll


def _poll(gait2354, posture=(0.0, -40.0, 90.0, -110.0, -15.0), answer="largest"):
    res = explorer.evaluate(gait2354, [posture])
    return Poll("Which supports most?", "Support potential", [m for m, t in zip(res.muscles, res.trunk) if not t],
                answer, posture=posture, values=res.support[0], muscles=res.muscles, exclude=res.trunk), res


def test_the_answer_is_the_models_at_the_posture_asked(gait2354):
    poll, res = _poll(gait2354)
    expected = res.muscles[int(np.argmax(np.where(res.trunk, -np.inf, res.support[0])))]
    assert poll.expected == expected == "vas_int_r"
    assert poll.reveal().answer == expected  # revealed from the values it was asked with


def test_csv_one_row_per_pick_right_and_wrong(gait2354):
    poll, _ = _poll(gait2354)
    poll.pick("tab-1", "vas_int_r", "ann-7")
    poll.pick("tab-2", "soleus_r", "student-K7QX")
    poll.pick("tab-2", "rect_fem_r", "student-K7QX")  # changed before the reveal: the last pick counts
    other, _ = _poll(gait2354, (0.0, 0.0, 90.0, -90.0, 0.0), "smallest")  # asked, nobody picked
    rows = list(csv.DictReader(io.StringIO(class_results.to_csv([poll, other]))))
    assert tuple(rows[0]) == class_results.COLUMNS
    assert [(r["question_no"], r["student"], r["pick"], r["right"]) for r in rows] == [
        ("1", "ann-7", "vas_int_r", "right"), ("1", "student-K7QX", "rect_fem_r", "wrong"), ("2", "", "", "")]
    assert rows[0]["theta1"] == "-40" and rows[0]["pelvic_tilt"] == "-15" and rows[2]["model_answer"] == other.expected
    sh = class_results.shares([poll, other])
    assert (sh[0].right, sh[0].picks, sh[0].fraction, sh[1].fraction) == (1, 2, 0.5, None)
    md = class_results.shares_markdown([poll, other])
    assert "| 1 | Which supports most? | vas_int_r | 1 of 2 (50 %) |" in md and "no picks" in md


def test_a_question_is_text_in_a_spreadsheet_never_a_formula(gait2354):
    poll, _ = _poll(gait2354)
    poll.question = "=HYPERLINK(\"http://x\")"
    poll.pick("t", "vas_int_r", class_results.clean_label("=cmd|' /C calc'!A0"))
    row = next(csv.DictReader(io.StringIO(class_results.to_csv([poll]))))
    assert row["question"].startswith("'=") and not row["student"].startswith(("=", "+", "-", "@"))


def test_labels_cleaned_and_new_ones_anonymous():
    assert class_results.clean_label("  Ann <b>\n7  ") == "Ann b7"
    assert len(class_results.clean_label("x" * 100)) == class_results.MAX_LABEL
    a, b = class_results.new_label(), class_results.new_label()
    assert a.startswith("student-") and len(a) == 12 and a != b


def test_hub_keeps_every_question_for_its_presenter_only_and_drops_them_with_the_session(gait2354):
    hub = Classroom(code="ABC123", workers=0)
    for c in ("teacher", "a", "b"):
        hub.join(c, lambda v: None, lambda s: None, label={"a": "ann", "b": "bob"}.get(c, ""))
    assert hub.claim("teacher", "ABC123")
    first, _ = _poll(gait2354)
    hub.set_poll("teacher", first)
    hub.pick("a", "vas_int_r")
    hub.set_label("b", "bob <2>")
    hub.pick("b", "soleus_r")
    hub.set_poll("teacher", None)  # ended: its picks stay in the results
    second, _ = _poll(gait2354)
    hub.set_poll("teacher", second)
    hub.set_poll("teacher", second)  # the same poll again (a reveal): not asked twice
    assert hub.results("teacher") == (first, second) and hub.results("a") == ()
    assert first.picks() == (("ann", "vas_int_r"), ("bob 2", "soleus_r"))
    hub.resign("teacher")
    assert hub.claim("teacher", "ABC123") and hub.results("teacher") == ()  # a new session starts empty
    hub.set_poll("teacher", first)
    assert hub.claim("a", "ABC123") and hub.results("a") == ()  # taken over: the old session's results are gone
    hub.set_poll("a", second)
    hub.leave_classroom("a")
    assert hub.claim("b", "ABC123") and hub.results("b") == ()
