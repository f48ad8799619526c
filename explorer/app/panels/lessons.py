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
    def __init__(self, gui, state, report, caption, client):
        self.state, self.report = state, report
        self.bundled = bundled_titles()
        self.caption = caption  # a markdown handle near the top of the panel
        with gui.add_folder("Lessons", expand_by_default=False) as self.folder:  # the lesson writer goes in it too
            self.choice = gui.add_dropdown("Lesson", (NONE, *self.bundled), initial_value=NONE)
            self.load = gui.add_button("Load lesson")
            self.load.on_click(lambda _: report.guard("Lesson", self._load_bundled))
            self.upload = gui.add_upload_button("Upload a lesson (.yaml/.json)", mime_type=".yaml,.yml,.json")
            answer_uploads(self.upload, state, client, "Lesson", self._on_upload)
            self.steps = gui.add_button_group("Step", ("Back", "Next"))
            self.steps.on_click(lambda e: report.guard("Lesson step", state.lesson_step, -1 if e.target.value == "Back" else 1))
            self.where = gui.add_markdown("No lesson loaded. The format: docs/lessons.md.")
        state.subscribe("lesson", self._on_lesson)
        state.subscribe("caption", self._on_caption)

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
        text = "No lesson loaded." if cursor is None else (
            f"**{cursor.lesson.title}**: step {cursor.index + 1} of {len(cursor.lesson.steps)}"
            + (f"\n\nSource: {cursor.lesson.source}" if cursor.lesson.source else ""))
        if self.where.content != text:
            self.where.content = text

    def _on_caption(self, text):
        if self.caption.content != (text or ""):
            self.caption.content = text or ""
