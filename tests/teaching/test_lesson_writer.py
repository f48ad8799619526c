"""explorer/teaching/lesson_writer.py: steps from a view, the lesson file, and its round trip through the
reader `--lesson` uses."""

from dataclasses import replace

import pytest

import explorer
from explorer.analyses.quantities import QUANTITIES
from explorer.teaching import lesson_values, lesson_writer, lessons
from explorer.teaching.lessons import LessonError, Predict


def _same(a, b):
    assert replace(a, path="") == replace(b, path="")


@pytest.mark.parametrize("path", lessons.bundled_lessons(), ids=lambda p: p.name)
def test_bundled_lessons_round_trip(path):
    lesson = lessons.read_lesson(path)
    _same(lessons.loads(lesson_writer.dumps(lesson), "again.yaml"), lesson)


def test_written_steps_round_trip_with_camera_and_question(gait2354, tmp_path):
    muscles = explorer.right_side_muscles(gait2354)
    cam = ((0.1, 0.8, 2.5), (0.05, 0.7, 0.1), (0.0, 1.0, 0.0))
    a = lesson_writer.new_step("Seated", (0, -15, 95, -115, -15), explorer.Options(), "Support potential", "vas_int_r",
                               "  The vasti give {support:vas_int_r}; the foot sits at {foot_position}.  ", None, cam,
                               muscles, QUANTITIES)
    b = lesson_writer.new_step("", (0, 0, 90, -90, 0), explorer.Options("C", True, True), "Induced acceleration at knee",
                               "soleus_r", "Now {accel_knee:soleus_r} (was {accel_knee:soleus_r@1}).",
                               Predict("Which extends the knee most?", "Induced acceleration at knee", "smallest"),
                               None, muscles, QUANTITIES)
    lesson = lesson_writer.build("Mine", [a, b], model="gait2354")
    assert lesson.steps[1].title == "Step 2" and lesson.steps[0].caption.startswith("The vasti")
    path = tmp_path / "mine.yaml"
    path.write_text(lesson_writer.dumps(lesson))
    back = lessons.read_lesson(path, muscles, QUANTITIES)  # what --lesson does
    _same(back, lesson)
    assert back.steps[0].camera == cam and back.steps[1].camera == cam  # a step without its own keeps the last
    assert back.steps[1].predict.answer == "smallest" and back.steps[1].options.welded_foot
    caps = lesson_values.captions(gait2354, back)
    assert "{" not in caps[0] + caps[1]


@pytest.mark.parametrize("caption, match", [
    ("", "caption: type the text"),
    ("{support}", "needs a muscle"),
    ("{strength:vas_int_r}", "unknown field"),
    ("{support:biceps_r}", "muscle 'biceps_r' is not in this model"),
])
def test_bad_caption_refused_naming_it(gait2354, caption, match):
    with pytest.raises(LessonError, match=match):
        lesson_writer.new_step("", (0, 0, 90, -90, 0), explorer.Options(), "Support potential", "vas_int_r", caption,
                               muscles=explorer.right_side_muscles(gait2354), quantities=QUANTITIES)


def test_build_checks_step_references_and_title():
    s = lesson_writer.new_step("", (0, 0, 90, -90, 0), explorer.Options(), "Support potential", "vas_int_r",
                               "{support:vas_int_r@3}")
    with pytest.raises(LessonError, match=r"steps\[1\].caption: placeholder @3: there are steps 1..2"):
        lesson_writer.build("T", [s, s])
    with pytest.raises(LessonError, match="title"):
        lesson_writer.build(" ", [s])
    with pytest.raises(LessonError, match="at least one step"):
        lesson_writer.build("T", [])


def test_placeholders_offered_are_all_accepted(gait2354):
    offered = lesson_writer.placeholders("glut_max2_r")
    assert "{support:glut_max2_r}" in offered and "{foot_position}" in offered and "{accel_knee:glut_max2_r}" in offered
    s = lesson_writer.new_step("", (0, 0, 90, -90, 0), explorer.Options(), "Support potential", "glut_max2_r",
                               " ".join(offered), muscles=explorer.right_side_muscles(gait2354), quantities=QUANTITIES)
    assert "{" not in lesson_values.captions(gait2354, lesson_writer.build("T", [s]))[0]
