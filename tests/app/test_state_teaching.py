"""The teaching part of the GUI without a browser: the state's lesson stepping and hiding, the panels' texts."""

import pytest

pytest.importorskip("explorer.app.panels.classroom")  # the teaching panels of the rebuilt GUI

import re

import numpy as np
import pytest

import explorer
from explorer.analyses import joint_accelerations as ja
from explorer.analyses.explain import parse_number
from explorer.app.cache import Caches
from explorer.app.panels.classroom import histogram_text, poll_text, status_text
from explorer.app.panels.joint_accelerations import table_markdown
from explorer.app.state import TabState
from explorer.teaching import lesson_values, lessons
from explorer.teaching.classroom import Status
from explorer.teaching.predict_reveal import Poll


def make(model):
    errors = []
    st = TabState(Caches(model), model, run=lambda fn: fn(), report=lambda w, e: errors.append((w, e)), load_grid=False)
    return st, errors


def test_lesson_steps_through_the_state(gait2354):
    st, errors = make(gait2354)
    seen = {"lesson": [], "caption": [], "posture": []}
    for ev in seen:
        st.subscribe(ev, lambda *a, ev=ev: seen[ev].append(a))
    lesson = lessons.read_lesson(next(p for p in lessons.bundled_lessons() if "soleus" in p.name))
    st.load_lesson(lesson)
    caps = lesson_values.captions(gait2354, lesson)
    for k, step in enumerate(lesson.steps):
        if k:
            st.lesson_step(+1)
        v = st.view
        assert tuple(v.result.postures[0]) == step.posture and v.result.options == step.options
        assert v.quantity.label == step.quantity and v.selected == step.muscle
        assert st.caption.endswith(caps[k]) and f"step {k + 1} of 5" in st.caption
    st.lesson_step(+1)  # past the end: stays on the last step
    assert st.lesson.index == 4
    st.lesson_step(index=0)
    assert not st.view.result.options.welded_foot and st.lesson.index == 0
    assert len(seen["lesson"]) == 7 and seen["posture"] and not errors
    st.close_lesson()
    assert st.lesson is None and st.caption is None


def test_a_lesson_with_an_unknown_muscle_is_refused_by_the_state(gait2354):
    st, _ = make(gait2354)
    bad = lessons.parse_lesson({"title": "x", "steps": [{"posture": {"theta1": 0, "theta2": 90, "theta3": -90,
                                                                    "pelvic_tilt": 0}, "quantity": "Support potential",
                                                        "muscle": "biceps_r", "caption": "c"}]}, "bad.yaml")
    with pytest.raises(explorer.InputError, match="muscle 'biceps_r'"):
        st.load_lesson(bad)
    assert st.lesson is None and st.view.selected == "rect_fem_r"


def test_hidden_view(gait2354):
    st, _ = make(gait2354)
    hidden = []
    st.subscribe("hidden", hidden.append)
    st.set_hidden(True)
    assert st.view.hidden and hidden == [True]
    st.set_hidden(True)
    assert hidden == [True]
    st.set_hidden(False)
    assert not st.view.hidden and hidden == [True, False]


def test_induced_acceleration_quantity_colours_muscles(gait2354):
    st, _ = make(gait2354)
    st.set_quantity("Induced acceleration at knee")
    res = st.view.result
    np.testing.assert_array_equal(st.view.values, ja.induced_acceleration(res, "knee")[0])


def test_joint_acceleration_table_to_the_shown_digits(gait2354):
    res = explorer.evaluate(gait2354, [explorer.INITIAL_POSTURE])
    for muscle in ("soleus_r", "med_gas_r", "vas_int_r", "ercspn_r"):
        md = table_markdown(ja.table(res, muscle))
        rows = re.findall(r"^\| (ankle|knee|hip) \| ([^|]+) \| (\w+) \| ([^|]+) \|$", md, re.M)
        assert [r[0] for r in rows] == ["ankle", "knee", "hip"]
        m = res.muscles.index(muscle)
        jp = res.joint_potentials[0, :, m]
        for (joint, shown, direction, _), want in zip(rows, (-jp[1], -jp[2], -jp[3])):
            v = parse_number(shown.lstrip("+"))
            assert v == pytest.approx(want, rel=5e-4, abs=1e-15)
    assert "| knee | +0.3383 | extension | **no** |" in table_markdown(ja.table(res, "soleus_r"))


def test_classroom_texts():
    assert "3 tabs follow you" in status_text(Status(True, True, False, 3))
    assert "1 tab follows you" in status_text(Status(True, True, False, 1))
    assert "Follow the presenter" in status_text(Status(True, False, False, 1))
    assert "Following the presenter" in status_text(Status(True, False, True, 1))
    poll = Poll("Which supports most?", "Support potential", ["a", "b", "c"])
    for c, m in (("s1", "a"), ("s2", "b"), ("s3", "a")):
        poll.pick(c, m)
    h = histogram_text(poll.histogram(), 3, 5)
    assert "**Picks: 3** of 5" in h and "| a | 2 | ████████████ |" in h and "| b | 1 | ██████ |" in h
    assert "Your pick: **a**" in poll_text(poll.view("s1"))
    poll.reveal([1.0, 2.0, 0.0], ["a", "b", "c"])
    assert "**Revealed:** b" in poll_text(poll.view("s2")) and "You were right" in poll_text(poll.view("s2"))
    assert "You picked a" in poll_text(poll.view("s1"))


def test_mirror_takes_the_presenters_view(gait2354):
    teacher, _ = make(gait2354)
    student, errors = make(gait2354)
    teacher.set_options(welded_foot=True)
    teacher.set_quantity("Induced acceleration at knee")
    teacher.select("soleus_r")
    teacher.set_posture([-20, 95, -100, -10])
    teacher.set_caption("Look at the knee")
    v = teacher.shared_view(camera=((0, 1, 3), (0, 1, 0), (0, 1, 0)))
    posture_events = []
    student.subscribe("posture", lambda p, t0: posture_events.append(p))
    student.mirror(v)
    sv = student.view
    assert sv.result.options.welded_foot and sv.quantity.label == "Induced acceleration at knee"
    assert sv.selected == "soleus_r" and tuple(sv.result.postures[0]) == (0, -20, 95, -100, -10)
    assert student.caption == "Look at the knee" and posture_events == [(-20.0, 95.0, -100.0, -10.0)]
    student.mirror(v)  # the same view again changes nothing
    assert posture_events == [(-20.0, 95.0, -100.0, -10.0)] and not errors
    np.testing.assert_array_equal(sv.values, teacher.view.values)


def test_mirror_follows_the_trial_frame(gait2354):
    from explorer.trials import trial

    t = trial.read_trial(trial.SYNTHETIC_TRIAL)
    teacher, _ = make(gait2354)
    student, errors = make(gait2354)
    for st in (teacher, student):
        st.load_trial(t)
    teacher.show_frame(40)
    frames = []
    student.subscribe("frame", frames.append)
    student.mirror(teacher.shared_view())
    assert student.frame == 40 and frames == [40] and not errors
    assert tuple(student.view.result.postures[0]) == tuple(teacher.view.result.postures[0])


def test_a_lesson_written_from_the_tabs_views(gait2354):
    from explorer.teaching import lesson_writer
    from explorer.teaching.lessons import LessonError, Predict

    st, errors = make(gait2354)
    seen, cams = [], []
    st.subscribe("draft", lambda d: seen.append(len(d)))
    st.subscribe("camera", cams.append)
    cam = ((0.1, 0.8, 2.5), (0.05, 0.7, 0.1), (0.0, 1.0, 0.0))
    st.set_posture((-25, 90, -90, 0))
    st.add_step("Feet back: {support:rect_fem_r}.", camera=cam)
    st.set_options(welded_foot=True)
    st.set_quantity("Progression potential")
    st.select("vas_int_r")
    st.set_posture((-5, 90, -90, -20))
    st.add_step("Forward: {progression:vas_int_r}.", "Forward", predict=Predict("Which?", "Progression potential",
                                                                                "largest"))
    with pytest.raises(LessonError, match="muscle 'biceps_r' is not in this model"):
        st.add_step("{support:biceps_r}")
    st.add_step("A third.")
    st.move_step(2, -2)
    assert [s.caption for s in st.draft] == ["A third.", "Feet back: {support:rect_fem_r}.", "Forward: {progression:vas_int_r}."]
    st.delete_step(0)
    with pytest.raises(LessonError, match="step 3: the lesson has steps 1..2"):
        st.delete_step(2)
    assert seen == [1, 2, 3, 3, 2]
    s1, s2 = st.draft
    assert s1.posture == (0.0, -25.0, 90.0, -90.0, 0.0) and s1.quantity == "Support potential" and s1.camera == cam
    assert s2.options.welded_foot and s2.muscle == "vas_int_r" and s2.camera == cam and s2.predict.question == "Which?"
    lesson = st.draft_lesson("Mine")
    back = lessons.loads(lesson_writer.dumps(lesson), "mine.yaml")
    assert back.steps == lesson.steps and back.model == "gait2354"
    st.preview_draft("Mine")  # the draft stepped through like a lesson file
    assert st.lesson.lesson.title == "Mine" and st.posture == (-25.0, 90.0, -90.0, 0.0) and not st.options.welded_foot
    assert cams == [cam] and "{" not in st.caption
    st.lesson_step(+1)
    assert st.options.welded_foot and st.selected == "vas_int_r" and st.quantity == "Progression potential"
    assert not errors
