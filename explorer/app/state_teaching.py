"""The teaching part of a tab's state (a mixin of TabState, kept apart to keep each file small): the lesson
being stepped through, the caption on screen, and whether the muscle values are hidden (predict, then reveal).

It also gives the tab's view to a classroom (`shared_view`) and takes the presenter's (`mirror`).

It also holds the lesson being written in the explorer (`draft`: its steps, each taken from what the tab
shows), previewed as a lesson in this tab and written out by explorer.teaching.lesson_writer.

Events: "lesson" (the cursor or None), "caption" (text or None), "hidden" (bool), "draft" (the steps being
written), "camera" ((position, look_at, up) of a lesson step that sets one). Changes only through these
methods; a step is applied through the state's own setters, so it is drawn like any other change.
"""

from __future__ import annotations

from pathlib import Path

from explorer.analyses.quantities import QUANTITIES
from explorer.teaching import lesson_values, lesson_writer, lessons
from explorer.teaching.classroom import SharedView


class TeachingMixin:
    lesson: lessons.Cursor | None = None
    captions: list = []
    caption: str | None = None
    hidden: bool = False
    draft: tuple = ()  # the steps of the lesson being written (lessons.Step)

    def load_lesson(self, lesson: lessons.Lesson):
        """Check the lesson against this tab's model, fill its captions with the model's numbers, go to step 1."""
        lessons.check(lesson, self.muscles, QUANTITIES)
        captions = lesson_values.captions(self.model, lesson)  # the core's recipe: one evaluation per options set
        self.lesson, self.captions = lessons.Cursor(lesson), captions
        self._notify("lesson", self.lesson)
        self._apply_step()

    def close_lesson(self):
        self.lesson, self.captions = None, []
        self._notify("lesson", None)
        self.set_caption(None)

    def lesson_step(self, delta: int = 0, index: int | None = None):
        """Next (+1), Back (-1) or step `index` (0-based) of the loaded lesson."""
        if self.lesson is None:
            raise ValueError("no lesson loaded")
        self.lesson.go(self.lesson.index + delta if index is None else index)
        self._notify("lesson", self.lesson)
        self._apply_step()

    def _apply_step(self):
        step = self.lesson.step
        o = step.options
        self.set_options(o.pivot, o.bilateral, o.welded_foot)
        self.set_quantity(step.quantity)
        self.select(step.muscle)
        self.set_posture(step.posture[1:], theta0=step.posture[0], echo=True)
        if step.camera is not None:
            self._notify("camera", step.camera)
        self.set_caption(f"**{self.lesson.heading()}**\n\n{self.captions[self.lesson.index]}")

    def set_caption(self, text: str | None):
        """The caption on screen: this tab's lesson step, or the presenter's (mirrored)."""
        if text != self.caption:
            self.caption = text
            self._notify("caption", text)

    def set_hidden(self, hidden: bool):
        """Hide the muscle colours and values (a poll is open) or show them (revealed)."""
        hidden = bool(hidden)
        if hidden != self.hidden:
            self.hidden = hidden
            self._notify("hidden", hidden)
            self._request()

    # ------------------------------------------------------------ a lesson written in the explorer
    def add_step(self, caption: str, title: str = "", camera=None, predict=None):
        """This view (posture, options, quantity, muscle; `camera` (position, look_at, up), else the previous
        step's) as the draft's next step, with its caption (placeholders checked against this model)."""
        if camera is None and self.draft:
            camera = self.draft[-1].camera
        step = lesson_writer.new_step(title, (self.theta0, *self.posture), self.options, self.quantity, self.selected,
                                      caption, predict, camera, self.muscles, QUANTITIES)
        self._set_draft(self.draft + (step,))

    def move_step(self, index: int, delta: int):
        """Step `index` (0-based) of the draft moved `delta` places (clipped to the ends)."""
        d = list(self.draft)
        self._check_index(index)
        j = min(max(index + int(delta), 0), len(d) - 1)
        d.insert(j, d.pop(index))
        self._set_draft(tuple(d))

    def delete_step(self, index: int):
        self._check_index(index)
        self._set_draft(self.draft[:index] + self.draft[index + 1:])

    def draft_lesson(self, title: str) -> lessons.Lesson:
        """The draft as a lesson (checked like a file: placeholders, muscles, quantities)."""
        lesson = lesson_writer.build(title, self.draft, model=Path(self.model.source).stem)
        lessons.check(lesson, self.muscles, QUANTITIES)
        return lesson

    def preview_draft(self, title: str):
        """Step through the draft in this tab, as `--lesson` would show its file."""
        self.load_lesson(self.draft_lesson(title))

    def _check_index(self, index):
        if not 0 <= index < len(self.draft):
            raise lessons.LessonError(f"step {index + 1}: the lesson has steps 1..{len(self.draft)}"
                                      if self.draft else "no steps yet")

    def _set_draft(self, steps):
        self.draft = steps
        self._notify("draft", steps)

    # ------------------------------------------------------------ the classroom
    def shared_view(self, camera=None) -> SharedView:
        """What followers mirror of this tab (camera: (position, look_at, up) from the browser)."""
        return SharedView((self.theta0, *self.posture), self.options, self.quantity, self.selected,
                    self.frame if self.trial is not None else None, camera, self.caption)

    def mirror(self, v: SharedView):
        """Take the presenter's view: only what differs is set, each through the state's own setter. The one
        resulting computation runs here, on the classroom's delivery thread, not on the server's update pool:
        thirty followers never queue ahead of the presenter's own slider."""
        run, deferred = self._run, []
        self._run = deferred.append
        try:
            self._mirror(v)
        finally:
            self._run = run
        for job in deferred:
            job()

    def _mirror(self, v: SharedView):
        o = v.options
        if o != self.options:
            self.set_options(o.pivot, o.bilateral, o.welded_foot)
        if v.quantity != self.quantity and v.quantity in QUANTITIES:
            self.set_quantity(v.quantity)
        if v.muscle != self.selected and v.muscle in self.muscles:
            self.select(v.muscle)
        t = self.trial
        if v.trial_frame is not None and t is not None and v.trial_frame != self.frame and v.trial_frame < len(t.time):
            self.show_frame(v.trial_frame)
        if (self.theta0, *self.posture) != tuple(v.posture):
            self.set_posture(v.posture[1:], theta0=v.posture[0], echo=True)
        self.set_caption(v.caption)
