"""Lessons: load a bundled or uploaded lesson, step through it with Back and Next, and show its caption (this
tab's step, or the presenter's when following). The state applies each step; this panel only asks."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from explorer.app.upload_answers import answer_uploads
from explorer.teaching import lessons

NONE = "(choose a lesson)"


def bundled_titles() -> dict[str, Path]:
    """{title: path} of the bundled lessons, read once per version of the files (not once per tab)."""
    files = tuple((p, p.stat().st_mtime_ns) for p in lessons.bundled_lessons())
    return dict(_titles(files))


@lru_cache(maxsize=2)
def _titles(files) -> tuple:
    out = {}
    for p, _ in files:
        try:
            out[lessons.read_lesson(p).title] = p
        except lessons.LessonError:  # a broken bundled file is a test failure, not a dead panel
            continue
    return tuple(out.items())


class LessonsPanel:
    """Built in two parts: `__init__` puts the caption and its Back/Next (shown while a lesson is loaded) at the top
    of the panel; `add_folder` builds the Lessons folder (choose, upload) further down."""

    def __init__(self, gui, state, report, client):
        self.state, self.report, self.client = state, report, client
        self.caption = gui.add_markdown("")  # this tab's step, or the presenter's when following
        self.steps = gui.add_button_group("Lesson step", ("Back", "Next"), visible=False)
        self.steps.on_click(lambda e: report.guard("Lesson step", state.lesson_step, -1 if e.target.value == "Back" else 1))
        self.where = None
        state.subscribe("lesson", self._on_lesson)
        state.subscribe("caption", self._on_caption)

    def add_folder(self, gui):
        """The Lessons folder: a bundled or uploaded lesson, and where it stands (the lesson writer goes in it too)."""
        state, report = self.state, self.report
        self.bundled = bundled_titles()
        with gui.add_folder("Lessons", expand_by_default=False) as self.folder:
            self.choice = gui.add_dropdown("Lesson", (NONE, *self.bundled), initial_value=NONE)
            self.load = gui.add_button("Load lesson")
            self.load.on_click(lambda _: report.guard("Lesson", self._load_bundled))
            self.upload = gui.add_upload_button("Upload a lesson (.yaml/.json)", mime_type=".yaml,.yml,.json")
            answer_uploads(self.upload, state, self.client, "Lesson", self._on_upload)
            self.where = gui.add_markdown("No lesson loaded. The format: docs/lessons.md.")
        if state.lesson is not None:
            self._on_lesson(state.lesson)
        return self.folder

    def _load_bundled(self):
        path = self.bundled.get(self.choice.value)
        if path is None:
            raise ValueError("choose a lesson first")
        self.state.load_lesson(lessons.read_lesson(path))

    def _on_upload(self, f):
        name = Path(str(f.name).replace("\\", "/")).name[:80] or "upload.yaml"
        self.state.load_lesson(lessons.loads(f.content, name, json_only=name.lower().endswith(".json")))
        return f"{len(self.state.lesson.lesson.steps)} steps"

    def _on_lesson(self, cursor):
        self.steps.visible = cursor is not None
        text = "No lesson loaded." if cursor is None else (
            f"**{cursor.lesson.title}**: step {cursor.index + 1} of {len(cursor.lesson.steps)}"
            + (f"\n\nSource: {cursor.lesson.source}" if cursor.lesson.source else ""))
        if self.where is not None and self.where.content != text:
            self.where.content = text

    def _on_caption(self, text):
        if self.caption.content != (text or ""):
            self.caption.content = text or ""
