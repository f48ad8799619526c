"""Lessons: the format, one-line errors naming the file and field, and the bundled lessons' claims
checked against the explorer's own numbers."""

import json

import numpy as np
import pytest

import explorer
from explorer.analyses.quantities import QUANTITIES
from explorer.teaching import lesson_values, lessons
from explorer.teaching.lessons import LessonError

MINIMAL = {"title": "T", "steps": [{"posture": {"theta1": 0, "theta2": 90, "theta3": -90, "pelvic_tilt": 0},
                                    "quantity": "Support potential", "muscle": "soleus_r", "caption": "c"}]}


def _bundled(name):
    return next(p for p in lessons.bundled_lessons() if name in p.name)


def test_three_bundled_lessons_load_and_check(gait2354):
    paths = lessons.bundled_lessons()
    assert len(paths) >= 3
    muscles = explorer.right_side_muscles(gait2354)
    for p in paths:
        lesson = lessons.read_lesson(p, muscles=muscles, quantities=QUANTITIES)
        assert len(lesson.steps) >= 3 and lesson.title and lesson.source
        caps = lesson_values.captions(gait2354, lesson)
        assert all("{" not in c for c in caps)


def _values(model, name):
    lesson = lessons.read_lesson(_bundled(name))
    results = lesson_values.evaluate_steps(model, lesson)
    return lesson, lambda field, muscle, step: lesson_values.value(model, results, field, muscle, step - 1)


def test_pelvic_tilt_lesson_claims(gait2354):
    lesson, v = _values(gait2354, "pelvic_tilt")
    assert [s.posture[4] for s in lesson.steps] == [-15, -30, -15, -30, -25]
    assert v("support", "rect_fem_r", 1) < 0 < v("support", "rect_fem_r", 2)  # down, then lifts
    assert v("moment_arm_hip", "rect_fem_r", 2) < v("moment_arm_hip", "rect_fem_r", 1)
    assert v("moment_arm_knee", "rect_fem_r", 2) == pytest.approx(v("moment_arm_knee", "rect_fem_r", 1))
    for m in ("glut_max2_r", "bifemlh_r"):
        assert v("support", m, 4) < v("support", m, 3)  # anterior tilt: less hip-extensor support
        assert v("support", m, 5) > v("support", m, 4)  # 5 degrees back: more
    assert v("support", "bifemlh_r", 4) < 0 < v("support", "bifemlh_r", 5)


def test_soleus_lesson_claims(gait2354):
    lesson, v = _values(gait2354, "soleus")
    assert lesson.steps[0].posture == explorer.INITIAL_POSTURE
    assert v("moment_arm_knee", "soleus_r", 1) == 0 and v("moment_arm_ankle", "soleus_r", 1) < 0
    assert v("accel_knee", "soleus_r", 1) > 0 and v("accel_ankle", "soleus_r", 2) < 0
    assert lesson.steps[2].options.welded_foot
    assert 0 < v("accel_knee", "soleus_r", 3) < v("accel_knee", "soleus_r", 1)
    assert v("moment_arm_knee", "med_gas_r", 4) < 0 < v("accel_knee", "med_gas_r", 4)
    # the predict step: the rectus femoris, then the soleus, ahead of the vasti
    step = lesson.steps[4]
    res = explorer.evaluate(gait2354, [step.posture], options=step.options)
    k = np.where(res.trunk, -np.inf, explorer.analyses.joint_accelerations.induced_acceleration(res, "knee")[0])
    order = [res.muscles[i] for i in np.argsort(-k)]
    assert step.predict.answer == "largest" and order[:2] == ["rect_fem_r", "soleus_r"]
    assert order.index("vas_int_r") == 2


def test_foot_placement_lesson_claims(gait2354):
    lesson, v = _values(gait2354, "foot_placement")
    feet = [v("foot_position", "", k) for k in (1, 2, 3)]
    assert feet[0] > feet[1] > 0 > feet[2]  # forward, back, behind the COM
    vasti = [v("support", "vas_int_r", k) for k in (1, 2, 3)]
    assert vasti[0] < vasti[1] < vasti[2]  # Table 2: posterior foot, more vasti support
    assert v("support", "med_gas_r", 1) < 0 < v("support", "med_gas_r", 4)
    step = lesson.steps[4]
    res = explorer.evaluate(gait2354, [step.posture], options=step.options)
    order = [res.muscles[i] for i in np.argsort(-res.support[0])]
    assert order[:3] == ["vas_int_r", "add_mag2_r", "glut_max3_r"]
    first = explorer.evaluate(gait2354, [lesson.steps[0].posture])
    assert first.muscles[int(np.argmax(first.support[0]))] == "tib_ant_r"


def test_inheritance_and_defaults():
    data = json.loads(json.dumps(MINIMAL))
    data["steps"].append({"caption": "next", "options": {"welded_foot": True}})
    data["steps"].append({"caption": "third", "muscle": "vas_int_r", "posture": {"theta0": 5, "theta1": -10,
                                                                                 "theta2": 80, "theta3": -100, "pelvic_tilt": 5}})
    lesson = lessons.parse_lesson(data, "x.yaml")
    a, b, c = lesson.steps
    assert a.options == explorer.Options() and a.title == "Step 1" and a.posture == (0, 0, 90, -90, 0)
    assert b.posture == a.posture and b.options.welded_foot and b.muscle == "soleus_r" and b.quantity == a.quantity
    assert c.options.welded_foot and c.muscle == "vas_int_r" and c.posture == (5, -10, 80, -100, 5)


def _bad(mutate):
    data = json.loads(json.dumps(MINIMAL))
    mutate(data)
    return data


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.pop("title"), "bad.yaml: title: expected text"),
    (lambda d: d.update(steps=[]), "bad.yaml: steps: expected a non-empty list"),
    (lambda d: d.update(colour="red"), "bad.yaml: colour: unknown field"),
    (lambda d: d["steps"][0].update(zoom=1), "bad.yaml: steps[1].zoom: unknown field"),
    (lambda d: d["steps"][0].update(camera=1), "bad.yaml: steps[1].camera: expected a mapping of position, look_at, up"),
    (lambda d: d["steps"][0].update(camera={"position": [0, 1], "look_at": [0, 0, 0]}),
     "bad.yaml: steps[1].camera.position: [0, 1] is not 3 finite numbers"),
    (lambda d: d["steps"][0]["posture"].update(theta1="ten"), "steps[1].posture.theta1: 'ten' is not a finite number"),
    (lambda d: d["steps"][0]["posture"].update(theta2=float("nan")), "steps[1].posture.theta2: nan is not a finite"),
    (lambda d: d["steps"][0]["posture"].pop("pelvic_tilt"), "steps[1].posture.pelvic_tilt: missing"),
    (lambda d: d["steps"][0]["posture"].update(knee=1), "steps[1].posture.knee: unknown field"),
    (lambda d: d["steps"][0].pop("posture"), "steps[1].posture: missing"),
    (lambda d: d["steps"][0].update(options={"pivot": "Q"}), "steps[1].options.pivot: 'Q'"),
    (lambda d: d["steps"][0].update(options={"bilateral": "yes"}), "steps[1].options.bilateral: 'yes': use true or false"),
    (lambda d: d["steps"][0].pop("caption"), "steps[1].caption: expected text"),
    (lambda d: d["steps"][0].pop("muscle"), "steps[1].muscle: expected text"),
    (lambda d: d["steps"][0].update(caption="{strength:soleus_r}"), "steps[1].caption: placeholder {strength}: unknown field"),
    (lambda d: d["steps"][0].update(caption="{support}"), "placeholder {support}: needs a muscle"),
    (lambda d: d["steps"][0].update(caption="{support:soleus_r@2}"), "placeholder @2: there are steps 1..1"),
    (lambda d: d["steps"][0].update(predict={"question": "q", "answer": "most"}), "steps[1].predict.answer: 'most'"),
    (lambda d: d["steps"].append("step two"), "steps[2]: expected a mapping"),
])
def test_bad_field_one_line_error(mutate, message):
    with pytest.raises(LessonError) as e:
        lessons.parse_lesson(_bad(mutate), "bad.yaml")
    assert message in str(e.value) and "\n" not in str(e.value)


def test_bad_files(tmp_path, gait2354):
    p = tmp_path / "broken.yaml"
    p.write_text("title: x\nsteps: [\n  - {a: 1\n")
    with pytest.raises(LessonError, match=r"broken.yaml: line \d+: not valid YAML"):
        lessons.read_lesson(p)
    j = tmp_path / "broken.json"
    j.write_text('{"title": "x",\n "steps": [}')
    with pytest.raises(LessonError, match=r"broken.json: line 2: not valid JSON"):
        lessons.read_lesson(j)
    with pytest.raises(LessonError, match="missing.yaml: cannot read"):
        lessons.read_lesson(tmp_path / "missing.yaml")
    (tmp_path / "bin.yaml").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(LessonError, match="bin.yaml: not UTF-8"):
        lessons.read_lesson(tmp_path / "bin.yaml")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(LessonError, match="list.yaml: expected a mapping"):
        lessons.read_lesson(tmp_path / "list.yaml")
    ok = tmp_path / "ok.json"
    ok.write_text(json.dumps(MINIMAL))
    assert lessons.read_lesson(ok).steps[0].muscle == "soleus_r"
    muscles = explorer.right_side_muscles(gait2354)
    bad_m = _bad(lambda d: d["steps"][0].update(muscle="biceps_r"))
    with pytest.raises(LessonError, match=r"steps\[1\]: muscle 'biceps_r' is not in this model"):
        lessons.check(lessons.parse_lesson(bad_m, "m.yaml"), muscles=muscles)
    bad_q = _bad(lambda d: d["steps"][0].update(quantity="Beauty"))
    with pytest.raises(LessonError, match=r"m.yaml: steps\[1\].quantity: 'Beauty': use one of Support potential"):
        lessons.check(lessons.parse_lesson(bad_q, "m.yaml"), quantities=QUANTITIES)
    bad_p = _bad(lambda d: d["steps"][0].update(caption="{support:nope_r}"))
    with pytest.raises(LessonError, match="muscle 'nope_r'"):
        lessons.check(lessons.parse_lesson(bad_p, "m.yaml"), muscles=muscles)


def test_yaml_is_not_executable(tmp_path):
    p = tmp_path / "evil.yaml"
    p.write_text("!!python/object/apply:os.system ['echo pwned']\n")
    with pytest.raises(LessonError, match="evil.yaml: line 1: not valid YAML"):
        lessons.read_lesson(p)


def test_launch_rejects_a_bad_lesson_with_one_line_and_status_2(tmp_path):
    from tests.support import ROOT, run_launch  # launch.py's main() in this process (a refusal before serving)

    bad = tmp_path / "bad.yaml"
    bad.write_text(json.dumps(_bad(lambda d: d["steps"][0].update(muscle="biceps_r"))))
    for path, message in ((bad, "bad.yaml: steps[1]: muscle 'biceps_r' is not in this model"),
                          (tmp_path / "none.yaml", "none.yaml: cannot read")):
        p = run_launch("--lesson", path, "--port", "1", cwd=ROOT)
        assert p.returncode == 2, p.stderr
        assert p.stderr.count("\n") == 1 and message in p.stderr and p.stderr.startswith("error: --lesson: ")


def test_cursor_steps_within_the_lesson():
    lesson = lessons.read_lesson(_bundled("soleus"))
    c = lessons.Cursor(lesson)
    assert c.at_start and c.step is lesson.steps[0] and c.back() is lesson.steps[0]
    assert c.next() is lesson.steps[1] and c.heading().endswith("step 2 of 5, Why the knee extends")
    for _ in range(10):
        c.next()
    assert c.at_end and c.index == 4 and c.go(-3).title == lesson.steps[0].title
