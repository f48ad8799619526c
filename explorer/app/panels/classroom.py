"""Classroom: become the presenter (with the server's code), or follow the presenter and leave to explore alone;
predict, then reveal; and the class's results (every question asked, each pick under the anonymous label its
tab chose: the share right per question and a CSV, for the presenter only). The hub is plain Python
(explorer.teaching.classroom); this panel joins it for the tab, publishes the presenter's view and applies the
presenter's view to a follower's state through the state's methods."""

from __future__ import annotations

from explorer.analyses.quantities import any_quantity
from explorer.teaching.class_results import new_label, shares_markdown, to_csv
from explorer.teaching.classroom import SharedView
from explorer.teaching.predict_reveal import ANSWERS, Poll

DEFAULT_QUESTION = "Which muscle will have the largest value here?"


def status_text(st, hub_view_caption=None) -> str:
    if st.you_present:
        n = st.followers
        return f"**You are presenting.** {n} tab{'s' if n != 1 else ''} follow{'s' if n == 1 else ''} you."
    if not st.presenter:
        return "No presenter yet. A teacher enters the code the server printed at start."
    return ("**Following the presenter.** Explore alone to move your own sliders." if st.following
            else "Exploring alone. **Follow the presenter** to mirror the teacher's view again.")


def histogram_text(hist, picks, followers) -> str:
    if not hist:
        return f"No picks yet ({followers} following)."
    top = max(c for _, c in hist)
    rows = [f"| {m} | {c} | {'█' * max(1, round(12 * c / top))} |" for m, c in hist]
    return "\n".join([f"**Picks: {picks}** of {followers} following", "", "| muscle | picks | |", "|---|---:|---|", *rows])


def poll_text(pv) -> str:
    if pv is None:
        return ""
    if pv.reveal is None:
        mine = f" Your pick: **{pv.picked}**." if pv.picked else " Pick a muscle below."
        return f"**Predict:** {pv.question} ({pv.quantity}; colours hidden until the reveal.){mine}"
    r = pv.reveal
    verdict = "" if pv.picked is None else (" You were right!" if pv.picked == r.answer else f" You picked {pv.picked}.")
    return (f"**Revealed:** {r.answer} ({pv.quantity}). {r.right} of {r.picks} picked it.{verdict}")


class ClassroomPanel:
    """Built in two parts: `__init__` puts "Follow the presenter" (shown while a presenter is live) and "Explore
    alone" (while following) at the top of the first screen; `add_folder` builds the Classroom folder further down."""

    def __init__(self, gui, state, report, client, hub, address: str = ""):
        self.state, self.report, self.client, self.hub = state, report, client, hub
        self.id = client.client_id
        self._poll_seen = None
        self._shown = None  # the last status shown to a tab not presenting (the same again changes nothing)
        self._address = address
        self.follow = gui.add_button("Follow the presenter", visible=False, hint="a presenter is live: mirror their view")
        self.alone = gui.add_button("Explore alone", visible=False, hint="leave the presenter and move your own sliders")
        self.follow.on_click(lambda _: report.guard("Follow", hub.follow, self.id))
        self.alone.on_click(lambda _: report.guard("Explore alone", hub.unfollow, self.id))

    def add_folder(self, gui):
        """The Classroom folder: the status, the anonymous label, a question's pick, and the presenter's controls."""
        state, report, hub = self.state, self.report, self.hub
        with gui.add_folder("Classroom", expand_by_default=False):
            self.status = gui.add_markdown("")
            self.label = gui.add_text("Your label (anonymous)", new_label(),
                                      hint="the presenter's results name your picks by this label only")
            self.poll_md = gui.add_markdown("")
            self.pick = gui.add_dropdown("Your pick", tuple(state.muscles), initial_value=state.selected, visible=False)
            self.pick_btn = gui.add_button("Pick", visible=False)
            with gui.add_folder("Presenter", expand_by_default=False):
                self.code = gui.add_text("Presenter code", "", hint="printed by the server at start")
                self.present = gui.add_button("Present")
                self.resign = gui.add_button("Stop presenting", visible=False)
                with gui.add_folder("Predict, then reveal", expand_by_default=True):
                    self.question = gui.add_text("Question", DEFAULT_QUESTION)
                    self.answer = gui.add_dropdown("Answer", ANSWERS, initial_value="largest")
                    self.ask = gui.add_button("Ask the class")
                    self.reveal = gui.add_button("Reveal")
                    self.end = gui.add_button("End the question")
                    self.hist = gui.add_markdown("")
                with gui.add_folder("Class results", expand_by_default=False):
                    self.results = gui.add_markdown("")
                    self.download = gui.add_button("Download results (.csv)")
        self.present.on_click(lambda _: report.guard("Present", self._claim))
        self.resign.on_click(lambda _: report.guard("Stop presenting", hub.resign, self.id))
        self.pick_btn.on_click(lambda _: report.guard("Pick", hub.pick, self.id, self.pick.value))
        self.ask.on_click(lambda _: report.guard("Ask the class", self._ask))
        self.reveal.on_click(lambda _: report.guard("Reveal", self._reveal))
        self.end.on_click(lambda _: report.guard("End the question", hub.set_poll, self.id, None))
        self.label.on_update(lambda _: report.guard("Label", self._on_label))
        self.download.on_click(lambda _: report.guard("Download results", self._download))
        for ev in ("view", "frame", "caption"):
            state.subscribe(ev, lambda *_: self._publish())
        state.subscribe("lesson", self._on_lesson)
        state.subscribe("model", lambda _m: setattr(self.pick, "options", tuple(state.muscles)))
        self.client.camera.on_update(lambda _cam: self._publish())

    def start(self):
        """Join the classroom once the tab is built, its folder too (its status arrives from the hub's thread)."""
        self.hub.join(self.id, self._on_view, self._on_status, self._address, self.label.value)

    # ------------------------------------------------------------ presenter
    def _claim(self):
        ok = self.hub.claim(self.id, self.code.value)
        self.code.value = ""
        if not ok:
            raise ValueError("wrong presenter code (after 5 wrong codes this tab cannot present)")
        self._publish()

    def _camera(self):
        cam = self.client.camera
        try:
            return tuple(tuple(float(x) for x in v) for v in (cam.position, cam.look_at, cam.up_direction))
        except AssertionError:  # no camera message from the browser yet
            return None

    def _publish(self):
        if not self.hub.is_presenter(self.id):
            return
        self.hub.publish(self.id, self.state.shared_view(self._camera()))

    def _on_lesson(self, cursor):
        p = cursor.step.predict if cursor is not None else None
        if p is not None:
            self.question.value, self.answer.value = p.question, p.answer

    def _ask(self):
        """The question, at the presenter's posture: the model's answer there is kept with it (revealed later)."""
        if not self.hub.is_presenter(self.id):
            raise ValueError("only the presenter asks the class")
        view, quantity = self.state.view, self.state.quantity
        res = view.result
        choices = [m for m, t in zip(res.muscles, res.trunk) if not t]
        q = any_quantity(quantity)  # under a trial's colouring: the shown values, what each muscle did at that frame
        values = view.values if view.quantity.label == q.label else q.of(res, view.model)[0]
        poll = Poll(self.question.value, quantity, choices, self.answer.value, posture=res.postures[0],
                    values=values, muscles=res.muscles, exclude=res.trunk)
        if not self.hub.set_poll(self.id, poll):
            raise ValueError("only the presenter asks the class")

    def _reveal(self):
        if not self.hub.reveal(self.id):  # from the values at the posture it was asked at
            raise ValueError("no open question of yours to reveal")

    def _on_label(self):
        got = self.hub.set_label(self.id, self.label.value)
        if got != self.label.value:
            self.label.value = got

    def _download(self):
        polls = self.hub.results(self.id)
        if not polls:
            raise ValueError("no question asked yet in this session (the presenter's results only)")
        self.client.send_file_download("class-results.csv", to_csv(polls).encode("utf-8"), save_immediately=True)

    # ------------------------------------------------------------ follower (the hub's delivery thread)
    def _on_view(self, v: SharedView):
        self.report.guard("Following the presenter", self._apply, v)

    def _apply(self, v: SharedView):
        self.state.mirror(v)
        if v.camera is not None:
            pos, look, up = v.camera
            cam = self.client.camera
            with self.client.atomic():
                cam.up_direction, cam.look_at, cam.position = up, look, pos

    def _on_status(self, st):
        self.report.guard("Classroom", self._show_status, st)

    def _show_status(self, st):
        # a tab joining or leaving sends every member its status: the same as before for most of a class (30
        # tabs joining were 900 redraws of the folder); what a presenter sees also follows the hub's results
        if not st.you_present and st == self._shown:
            return
        self._shown = None if st.you_present else st
        text = status_text(st)
        if self.status.content != text:
            self.status.content = text
        presenting = st.you_present
        self.follow.visible = not st.following and not presenting and st.presenter
        self.alone.visible = st.following
        self.present.visible = self.code.visible = not presenting
        self.resign.visible = presenting
        for h in (self.question, self.answer, self.ask, self.reveal, self.end, self.hist, self.download):
            h.visible = presenting
        pv = st.poll
        student_open = pv is not None and pv.reveal is None and not presenting
        self.pick.visible = self.pick_btn.visible = student_open
        self.state.set_hidden(student_open)  # every student tab, following or alone, until the reveal
        if student_open and self._poll_seen != pv.question:
            self.client.add_notification("The presenter asks", f"{pv.question} Pick a muscle in Classroom.",
                                         auto_close_seconds=8.0)
        self._poll_seen = pv.question if student_open else None
        self.poll_md.content = poll_text(pv) if not presenting else (
            "" if pv is None else f"**{pv.question}** ({'revealed' if pv.reveal else 'open'})")
        poll = self.hub.poll
        self.hist.content = histogram_text(poll.histogram(), pv.picks, st.followers) if presenting and poll else ""
        self.label.visible = not presenting
        text = shares_markdown(self.hub.results(self.id), self.hub.poll) if presenting else ""
        if self.results.content != text:
            self.results.content = text

    def close(self):
        self.hub.leave_classroom(self.id)
