"""Lessons: guided sequences of postures, each with options, a quantity, a selected muscle and a caption.

A lesson is a plain YAML (or JSON) file; docs/lessons.md describes the format. Captions may quote the
explorer's own numbers through placeholders filled in at the step's posture, e.g.
`{support:rect_fem_r}` or, at another step's posture, `{support:rect_fem_r@2}`, so a caption never
states a number the model does not give.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

from explorer.analyses.joint_accelerations import JOINTS
from explorer.analyses.quantities import QUANTITIES
from explorer.dynamics.contact import PIVOTS
from explorer.dynamics.evaluation import Options
from explorer.dynamics.posture import MAX_ANGLE_DEG
from explorer.errors import InputError
from explorer.files import MAX_FLOW_DEPTH, flow_depth, read_capped
from explorer.osim.loading import ASSETS

LESSONS_DIR = ASSETS / "lessons"
POSTURE_KEYS = ("theta0", "theta1", "theta2", "theta3", "pelvic_tilt")
LESSON_KEYS = {"title", "summary", "source", "model", "steps"}
STEP_KEYS = {"title", "posture", "options", "quantity", "muscle", "caption", "predict", "camera"}
CAMERA_KEYS = ("position", "look_at", "up")
OPTION_KEYS = {"pivot", "bilateral", "welded_foot"}
PREDICT_KEYS = {"question", "quantity", "answer"}
ANSWERS = ("largest", "smallest")
MAX_BYTES = 1 << 20
MAX_CAMERA_M = 1e3  # a camera farther than this from the figure (m) shows nothing

# Caption placeholder fields: every quantity of the registry by its key (support, moment_arm_knee,
# support_capacity, ...; in its display unit), `accel_<joint>` for induced_acceleration_<joint>, and the
# posture's foot position (leg lengths).
FIELDS = {**{q.key: q for q in QUANTITIES.values()},
          **{f"accel_{j}": QUANTITIES[f"Induced acceleration at {j}"] for j in JOINTS},
          "foot_position": None}
PLACEHOLDER = re.compile(r"\{([a-z_]+)(?::([A-Za-z0-9_]+))?(?:@(\d+))?\}")


class LessonError(InputError):
    """A lesson file the explorer cannot use: names the file and the field."""


@dataclass(frozen=True)
class Predict:
    question: str
    quantity: str  # the quantity the class predicts (e.g. "Support potential")
    answer: str  # "largest" or "smallest": which muscle's value the question asks for


@dataclass(frozen=True)
class Step:
    title: str
    posture: tuple[float, ...]  # theta0..theta3, pelvic tilt (deg)
    options: Options
    quantity: str
    muscle: str
    caption: str  # with placeholders
    predict: Predict | None = None
    camera: tuple | None = None  # (position, look_at, up), each (3,) in the scene frame (m); None: left as it is


@dataclass(frozen=True)
class Lesson:
    title: str
    summary: str
    source: str
    model: str
    steps: tuple[Step, ...]
    path: str


def bundled_lessons() -> list[Path]:
    return sorted(LESSONS_DIR.glob("*.yaml"))


def _text(v, where: str, required: bool = True) -> str:
    if v is None and not required:
        return ""
    if not isinstance(v, str) or (required and not v.strip()):
        raise LessonError(f"{where}: expected text, got {v!r}"[:200])
    return v.strip()


def _unknown(d: dict, allowed: set, where: str, sep: str = "."):
    extra = sorted(set(map(str, d)) - allowed)
    if extra:
        raise LessonError(f"{where}{sep}{extra[0]}: unknown field (use {', '.join(sorted(allowed))})")


def _posture(v, where: str, previous) -> tuple[float, ...]:
    if v is None:
        if previous is None:
            raise LessonError(f"{where}: missing (the first step needs a posture)")
        return previous
    if not isinstance(v, dict):
        raise LessonError(f"{where}: expected a mapping of {', '.join(POSTURE_KEYS)} (degrees)")
    _unknown(v, set(POSTURE_KEYS), where)
    out = []
    for k in POSTURE_KEYS:
        x = v.get(k, 0.0 if k == "theta0" else None)
        if x is None:
            raise LessonError(f"{where}.{k}: missing")
        if not _finite(x):
            raise LessonError(f"{where}.{k}: {x!r} is not a finite number of degrees"[:200])
        if abs(x) > MAX_ANGLE_DEG:
            raise LessonError(f"{where}.{k}: {x:g} deg, beyond +-{MAX_ANGLE_DEG:g} deg")
        out.append(float(x))
    return tuple(out)


def _finite(x) -> bool:
    """A number (not a bool) that a float holds and that is finite (YAML reads 1e400 as inf, 10**400 as an int)."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return False
    try:
        return math.isfinite(float(x))
    except OverflowError:
        return False


def _options(v, where: str, previous: Options) -> Options:
    if v is None:
        return previous
    if not isinstance(v, dict):
        raise LessonError(f"{where}: expected a mapping of {', '.join(sorted(OPTION_KEYS))}")
    _unknown(v, OPTION_KEYS, where)
    pivot = v.get("pivot", previous.pivot)
    if pivot not in PIVOTS:
        raise LessonError(f"{where}.pivot: {pivot!r}: use one of {', '.join(PIVOTS)}"[:200])
    flags = {}
    for k in ("bilateral", "welded_foot"):
        x = v.get(k, getattr(previous, k))
        if not isinstance(x, bool):
            raise LessonError(f"{where}.{k}: {x!r}: use true or false"[:200])
        flags[k] = x
    return Options(pivot, **flags)


def camera_of(v, where: str) -> tuple:
    """A step's camera from {position: [x, y, z], look_at: [...], up: [...] (optional, default +y)}."""
    if not isinstance(v, dict):
        raise LessonError(f"{where}: expected a mapping of {', '.join(CAMERA_KEYS)}")
    _unknown(v, set(CAMERA_KEYS), where)
    out = []
    for k in CAMERA_KEYS:
        x = v.get(k, (0.0, 1.0, 0.0) if k == "up" else None)
        ok = isinstance(x, (list, tuple)) and len(x) == 3 and all(_finite(c) and abs(c) <= MAX_CAMERA_M for c in x)
        if not ok:
            raise LessonError(f"{where}.{k}: {x!r} is not 3 finite numbers (m, within +-{MAX_CAMERA_M:g})"[:200])
        out.append(tuple(float(c) for c in x))
    return tuple(out)


def check_placeholders(caption: str, where: str, n_steps: int | None = None):
    """Every placeholder of `caption` names a field (with a muscle where it needs one) and, with `n_steps`,
    a step that exists."""
    for f, muscle, at in PLACEHOLDER.findall(caption):
        if f not in FIELDS:
            raise LessonError(f"{where}: placeholder {{{f}}}: unknown field (use {', '.join(FIELDS)})")
        if (muscle == "") != (f == "foot_position"):
            why = "takes no muscle" if muscle else "needs a muscle, e.g. {" + f + ":soleus_r}"
            raise LessonError(f"{where}: placeholder {{{f}}}: " + why)
        if at and n_steps is not None and not 1 <= int(at) <= n_steps:
            raise LessonError(f"{where}: placeholder @{at}: there are steps 1..{n_steps}")


def parse_lesson(data, path: str = "<lesson>") -> Lesson:
    """A lesson from parsed YAML/JSON data; every missing option, quantity and muscle is the previous step's."""
    if not isinstance(data, dict):
        raise LessonError(f"{path}: expected a mapping with title and steps")
    _unknown(data, LESSON_KEYS, path, ": ")
    title = _text(data.get("title"), f"{path}: title")
    steps_in = data.get("steps")
    if not isinstance(steps_in, list) or not steps_in:
        raise LessonError(f"{path}: steps: expected a non-empty list of steps")
    steps, posture, options, quantity, muscle, camera = [], None, Options(), None, None, None
    for k, s in enumerate(steps_in, 1):
        where = f"{path}: steps[{k}]"
        if not isinstance(s, dict):
            raise LessonError(f"{where}: expected a mapping")
        _unknown(s, STEP_KEYS, where)
        posture = _posture(s.get("posture"), f"{where}.posture", posture)
        options = _options(s.get("options"), f"{where}.options", options)
        quantity = _text(s.get("quantity"), f"{where}.quantity") if "quantity" in s or quantity is None else quantity
        muscle = _text(s.get("muscle"), f"{where}.muscle") if "muscle" in s or muscle is None else muscle
        if s.get("camera") is not None:
            camera = camera_of(s["camera"], f"{where}.camera")
        caption = _text(s.get("caption"), f"{where}.caption")
        check_placeholders(caption, f"{where}.caption", len(steps_in))
        predict = None
        if s.get("predict") is not None:
            p = s["predict"]
            if not isinstance(p, dict):
                raise LessonError(f"{where}.predict: expected a mapping of {', '.join(sorted(PREDICT_KEYS))}")
            _unknown(p, PREDICT_KEYS, f"{where}.predict")
            answer = p.get("answer", "largest")
            if answer not in ANSWERS:
                raise LessonError(f"{where}.predict.answer: {answer!r}: use one of {', '.join(ANSWERS)}"[:200])
            predict = Predict(_text(p.get("question"), f"{where}.predict.question"),
                              _text(p.get("quantity", quantity), f"{where}.predict.quantity"), answer)
        steps.append(Step(_text(s.get("title"), f"{where}.title", required=False) or f"Step {k}",
                          posture, options, quantity, muscle, caption, predict, camera))
    return Lesson(title, _text(data.get("summary"), f"{path}: summary", False),
                  _text(data.get("source"), f"{path}: source", False), _text(data.get("model"), f"{path}: model", False),
                  tuple(steps), path)


def read_lesson(path, muscles=None, quantities=None) -> Lesson:
    """Load a .yaml/.yml/.json lesson; with `muscles` and `quantities` (names), also check that every step's
    muscle and quantity exist. Errors are one line naming the file and the field."""
    p = Path(path)
    name = str(path)
    try:
        raw = read_capped(p, LessonError, MAX_BYTES, missing="cannot read (no such file)")
    except LessonError as e:  # named as the rest of a lesson's errors: by the path as given
        raise LessonError(f"{name}: {str(e).split(': ', 1)[-1]}") from None
    lesson = loads(raw, name, json_only=p.suffix.lower() == ".json")
    if muscles is not None or quantities is not None:
        check(lesson, muscles, quantities)
    return lesson


def loads(raw: bytes | str, name: str = "<lesson>", json_only: bool = False) -> Lesson:
    """A lesson from the text of a file (an upload, say); YAML unless `json_only`."""
    if len(raw) > MAX_BYTES:
        raise LessonError(f"{name}: {len(raw)} bytes; a lesson is at most {MAX_BYTES} bytes")
    try:
        text = raw.decode("utf-8") if isinstance(raw, bytes) else raw
    except UnicodeDecodeError:
        raise LessonError(f"{name}: not UTF-8 text") from None
    if flow_depth(text) > MAX_FLOW_DEPTH:
        raise LessonError(f"{name}: brackets nested more than {MAX_FLOW_DEPTH} deep; not a lesson")
    try:
        if json_only:
            data = json.loads(text)
        else:
            import yaml

            if any(isinstance(ev, yaml.AliasEvent) for ev in yaml.parse(text, Loader=yaml.SafeLoader)):
                raise LessonError(f"{name}: YAML aliases (*name) are not accepted: write each value out")
            data = yaml.safe_load(text)
    except LessonError:
        raise
    except RecursionError:
        raise LessonError(f"{name}: nested too deeply to be a lesson") from None
    except json.JSONDecodeError as e:
        raise LessonError(f"{name}: line {e.lineno}: not valid JSON ({e.msg})") from None
    except Exception as e:  # yaml.YAMLError: its mark names the line
        mark = getattr(e, "problem_mark", None)
        line = f"line {mark.line + 1}: " if mark is not None else ""
        raise LessonError(f"{name}: {line}not valid YAML ({getattr(e, 'problem', None) or type(e).__name__})") from None
    return parse_lesson(data, name)


def check(lesson: Lesson, muscles=None, quantities=None):
    """Every step's muscle and quantity (and every placeholder's muscle) exists."""
    for k, s in enumerate(lesson.steps, 1):
        where = f"{lesson.path}: steps[{k}]"
        if quantities is not None:
            for q, field in ((s.quantity, "quantity"), (s.predict and s.predict.quantity, "predict.quantity")):
                if q and q not in quantities:
                    raise LessonError(f"{where}.{field}: {q!r}: use one of {', '.join(quantities)}"[:300])
        if muscles is not None:
            for m in [s.muscle] + [m for _, m, _ in PLACEHOLDER.findall(s.caption) if m]:
                if m not in muscles:
                    raise LessonError(f"{where}: muscle {m!r} is not in this model (e.g. {', '.join(list(muscles)[:4])})"[:300])


class Cursor:
    """Where the class is in a lesson: Next and Back within its steps."""

    def __init__(self, lesson: Lesson, index: int = 0):
        self.lesson = lesson
        self.index = min(max(int(index), 0), len(lesson.steps) - 1)

    @property
    def step(self) -> Step:
        return self.lesson.steps[self.index]

    @property
    def at_start(self) -> bool:
        return self.index == 0

    @property
    def at_end(self) -> bool:
        return self.index == len(self.lesson.steps) - 1

    def next(self) -> Step:
        self.index = min(self.index + 1, len(self.lesson.steps) - 1)
        return self.step

    def back(self) -> Step:
        self.index = max(self.index - 1, 0)
        return self.step

    def go(self, index: int) -> Step:
        self.index = min(max(int(index), 0), len(self.lesson.steps) - 1)
        return self.step

    def heading(self) -> str:
        return f"{self.lesson.title}: step {self.index + 1} of {len(self.lesson.steps)}, {self.step.title}"
