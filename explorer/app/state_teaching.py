"""The teaching part of a tab's state (a mixin of TabState, kept apart to keep each file small): the lesson
being stepped through, the caption on screen, and whether the muscle values are hidden (predict, then reveal).

It also gives the tab's view to a classroom (`shared_view`) and takes the presenter's (`mirror`).

Events: "lesson" (the cursor or None), "caption" (text or None), "hidden" (bool). Changes only through these
methods; a step is applied through the state's own setters, so it is drawn like any other change.
"""

from __future__ import annotations

from explorer.teaching import lessons
from explorer.teaching.classroom import View
from explorer.analyses.quantities import QUANTITIES


class TeachingMixin:
    lesson: lessons.Cursor | None = None
    captions: list = []
    caption: str | None = None
    hidden: bool = False

    def load_lesson(self, lesson: lessons.Lesson):
        """Check the lesson against this tab's model, fill its captions with the model's numbers, go to step 1."""
        lessons.check(lesson, self.muscles, QUANTITIES)
        captions = lessons.captions(self.model, lesson)  # the core's recipe: one evaluation per options set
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

    # ------------------------------------------------------------ the classroom
    def shared_view(self, camera=None) -> View:
        """What followers mirror of this tab (camera: (position, look_at, up) from the browser)."""
        return View((self.theta0, *self.posture), self.options, self.quantity, self.selected,
                    self.frame if self.trial is not None else None, camera, self.caption)

    def mirror(self, v: View):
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

    def _mirror(self, v: View):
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
