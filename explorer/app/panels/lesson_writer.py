"""Write a lesson in the explorer: "Add this view as a step" (the tab's posture, options, quantity, muscle and
camera, with a caption typed here, the placeholders of docs/lessons.md offered), reorder and delete steps,
preview them as a lesson in this tab, and download the lesson file (the YAML `--lesson` reads). The steps
being written are the tab state's (`state.draft`); the file is written by explorer.teaching.lesson_writer."""

from __future__ import annotations

import re

from explorer.app.jobs import one_at_a_time
from explorer.teaching import lesson_writer
from explorer.teaching.lessons import ANSWERS, Predict

PICK_PLACEHOLDER = "(insert a number)"


def steps_text(draft) -> str:
    if not draft:
        return "No steps yet: set up a view, type its caption, **Add this view as a step**."
    rows = []
    for k, s in enumerate(draft, 1):
        q = " \u00b7 asks the class" if s.predict is not None else ""
        rows.append(f"**{k}** \u00b7 {s.title or f'Step {k}'}: {s.quantity}, {s.muscle}{q}")
    return "\n\n".join(rows)


def file_name(title: str) -> str:
    stem = re.sub(r"[^\w\-]+", "_", title.strip().lower()).strip("_")[:60] or "lesson"
    return f"{stem}.yaml"


class LessonWriterPanel:
    def __init__(self, gui, state, report, client):
        self.state, self.report, self.client = state, report, client
        guard = one_at_a_time(report.guard)  # the writer's callbacks one at a time (viser runs them in a pool)
        with gui.add_folder("Write a lesson", expand_by_default=False):
            self.title = gui.add_text("Lesson title", "My lesson")
            self.step_title = gui.add_text("Step title", "", hint="optional (default: Step N)")
            self.caption = gui.add_text("Caption", "", multiline=True,
                                        hint="what the class reads; numbers as {support:MUSCLE} (docs/lessons.md)")
            self.number = gui.add_dropdown("Insert a number", self._numbers(), initial_value=PICK_PLACEHOLDER)
            self.number.on_update(lambda _: guard("Insert a number", self._insert))
            self.ask = gui.add_checkbox("Ask the class here (predict, then reveal)", False)
            self.question = gui.add_text("Question", "Which muscle will have the largest value here?")
            self.answer = gui.add_dropdown("Right answer", ANSWERS, initial_value="largest")
            self.add = gui.add_button("Add this view as a step")
            self.add.on_click(lambda _: guard("Add step", self._add))
            self.steps = gui.add_markdown(steps_text(()))
            self.which = gui.add_number("Step number", 1, min=1, step=1)
            self.edit = gui.add_button_group("Selected step", ("Up", "Down", "Delete"))
            self.edit.on_click(lambda e: guard("Edit steps", self._edit, e.target.value))
            self.preview = gui.add_button("Preview the lesson")
            self.preview.on_click(lambda _: guard("Preview", state.preview_draft, self.title.value))
            self.download = gui.add_button("Download the lesson (.yaml)")
            self.download.on_click(lambda _: guard("Download lesson", self._download))
        state.subscribe("draft", self._on_draft)
        state.subscribe("selected", lambda _m: self._offer())
        state.subscribe("model", lambda _m: self._offer())  # a new model may select another muscle

    def _numbers(self):
        return (PICK_PLACEHOLDER, *lesson_writer.placeholders(self.state.selected))

    def _offer(self):
        self.number.options = self._numbers()
        self.number.value = PICK_PLACEHOLDER

    def _insert(self):
        pick = self.number.value
        if pick == PICK_PLACEHOLDER:
            return
        text = self.caption.value
        self.caption.value = (text + ("" if not text or text.endswith(" ") else " ") + pick)
        self.number.value = PICK_PLACEHOLDER

    def _camera(self):
        cam = self.client.camera
        try:
            return tuple(tuple(float(x) for x in v) for v in (cam.position, cam.look_at, cam.up_direction))
        except AssertionError:  # no camera message from the browser yet: the step keeps the previous one's
            return None

    def _add(self):
        predict = Predict(self.question.value.strip(), self.state.quantity, self.answer.value) \
            if self.ask.value else None
        caption, title = self.caption.value, self.step_title.value
        self.state.add_step(caption, title, self._camera(), predict)
        # emptied for the next step, unless the user has typed the next one meanwhile
        if self.caption.value == caption:
            self.caption.value = ""
        if self.step_title.value == title:
            self.step_title.value = ""
        self.ask.value = False

    def _edit(self, what):
        k = int(self.which.value) - 1
        if what == "Delete":
            self.state.delete_step(k)
        else:
            self.state.move_step(k, -1 if what == "Up" else 1)
            self.which.value = min(max(k + (-1 if what == "Up" else 1), 0), len(self.state.draft) - 1) + 1

    def _download(self):
        lesson = self.state.draft_lesson(self.title.value)
        self.client.send_file_download(file_name(lesson.title), lesson_writer.dumps(lesson).encode("utf-8"),
                                       save_immediately=True)

    def _on_draft(self, draft):
        self.steps.content = steps_text(draft)
        self.which.max = max(len(draft), 1)
