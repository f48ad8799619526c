"""Lessons written from the explorer: a step from what a tab shows, and the lesson file from the steps.

The file is the YAML that `--lesson` and the Lessons panel read (docs/lessons.md): every step written
whole (posture, options, quantity, muscle, camera, caption with its placeholders, predict), so that
`lessons.loads(dumps(lesson))` gives the same lesson back. Pure: no GUI, no evaluation.
"""

from __future__ import annotations

from dataclasses import replace

from explorer.teaching import lessons
from explorer.teaching.lessons import FIELDS, PLACEHOLDER, POSTURE_KEYS, Lesson, LessonError, Predict, Step


def placeholders(muscle: str) -> tuple[str, ...]:
    """The caption placeholders of docs/lessons.md, for `muscle` (offered while a caption is typed)."""
    return tuple("{foot_position}" if f == "foot_position" else f"{{{f}:{muscle}}}" for f in FIELDS)


def new_step(title: str, posture, options, quantity: str, muscle: str, caption: str, predict: Predict | None = None,
             camera=None, muscles=None, quantities=None) -> Step:
    """A step as the explorer shows it now; LessonError (one line naming the field) if it cannot be one."""
    caption = str(caption or "").strip()
    if not caption:
        raise LessonError("caption: type the text the class reads at this step")
    p = tuple(float(x) for x in posture)
    if len(p) != len(POSTURE_KEYS):
        raise LessonError(f"posture: expected {len(POSTURE_KEYS)} angles ({', '.join(POSTURE_KEYS)})")
    step = Step(str(title or "").strip(), p, options, quantity, muscle, caption, predict,
                None if camera is None else lessons.camera_of(dict(zip(lessons.CAMERA_KEYS, camera)), "camera"))
    lessons.check_placeholders(caption, "caption")
    probe = Lesson("probe", "", "", "", (replace(step, title=step.title or "Step"),), "caption")
    lessons.check(probe, muscles, quantities)
    return step


def build(title: str, steps, summary: str = "", source: str = "", model: str = "", path: str = "<new lesson>") -> Lesson:
    """The lesson of these steps, as its file reads back: untitled steps are "Step N", a step without a camera
    keeps the previous step's; @N references checked against the steps' number."""
    title = str(title or "").strip()
    if not title:
        raise LessonError("title: give the lesson a title")
    out, camera = [], None
    for k, s in enumerate(steps, 1):
        camera = s.camera if s.camera is not None else camera
        out.append(replace(s, title=s.title or f"Step {k}", camera=camera))
    steps = tuple(out)
    if not steps:
        raise LessonError("steps: add at least one step")
    for k, s in enumerate(steps, 1):
        for _, _, at in PLACEHOLDER.findall(s.caption):
            if at and not 1 <= int(at) <= len(steps):
                raise LessonError(f"steps[{k}].caption: placeholder @{at}: there are steps 1..{len(steps)}")
    return Lesson(title, str(summary or "").strip(), str(source or "").strip(), str(model or "").strip(), steps, path)


def lesson_data(lesson: Lesson) -> dict:
    """The lesson as the plain data of its file (every step whole)."""
    out = {"title": lesson.title}
    for k in ("summary", "source", "model"):
        if getattr(lesson, k):
            out[k] = getattr(lesson, k)
    out["steps"] = [_step(s) for s in lesson.steps]
    return out


def _step(s: Step) -> dict:
    o = s.options
    d = {"title": s.title, "posture": {k: float(v) for k, v in zip(POSTURE_KEYS, s.posture)},
         "options": {"pivot": o.pivot, "bilateral": bool(o.bilateral), "welded_foot": bool(o.welded_foot)},
         "quantity": s.quantity, "muscle": s.muscle}
    if s.camera is not None:
        d["camera"] = {k: [float(x) for x in v] for k, v in zip(lessons.CAMERA_KEYS, s.camera)}
    if s.predict is not None:
        d["predict"] = {"question": s.predict.question, "quantity": s.predict.quantity, "answer": s.predict.answer}
    d["caption"] = s.caption
    return d


def dumps(lesson: Lesson) -> str:
    """The lesson file's text (YAML; `lessons.loads` reads it back as the same lesson)."""
    import yaml

    head = f"# {lesson.title}: written in the explorer; the format: docs/lessons.md\n"
    return head + yaml.safe_dump(lesson_data(lesson), sort_keys=False, allow_unicode=True, width=100)
