"""Model: the bundled models or the user's own .osim, the contact options, and muscle grouping."""

from __future__ import annotations

import logging
import threading
from pathlib import Path

import explorer
from explorer.analyses.subject import compare_to_generic, generic_model_of
from explorer.app import sessions, uploads
from explorer.app.jobs import Latest, Quiet
from explorer.app.upload_answers import answer_uploads
from explorer.dynamics.contact import PIVOT_NAMES

log = logging.getLogger("explorer.app")
MODELS = {"gait2354 (default)": "gait2354", "gait2392": "gait2392", "LaiUhlrich2022 (OpenCap)": "LaiUhlrich2022"}
PIVOT_LABELS = {k: f"{k} ({v})" for k, v in PIVOT_NAMES.items()}
GENERIC_LABEL = "Show the generic model beside it"


def generic_table(cmp) -> str:
    """Markdown: each muscle's support for the subject and the generic model at this posture, the
    difference and its share, largest difference first."""
    d, share = cmp.support_difference[0], cmp.support_share[0]
    lines = [f"Support at this posture, **{cmp.subject}** ({cmp.subject_mass:.1f} kg) beside the generic "
             f"**{cmp.generic}** ({cmp.generic_mass:.1f} kg):", "",
             "| muscle | subject | generic | difference | share |", "|---|---:|---:|---:|---:|"]
    for j in sorted(range(len(cmp.muscles)), key=lambda j: -abs(d[j])):
        pct = "\u2013" if share[j] != share[j] else f"{share[j]:+.1f} %"
        lines.append(f"| {cmp.muscles[j].removesuffix('_r')} | {cmp.subject_support[0, j] * 1e3:+.4f} | "
                     f"{cmp.generic_support[0, j] * 1e3:+.4f} | {d[j] * 1e3:+.4f} | {pct} |")
    lines.append("\nUnits: 10\u207b\u00b3 m s\u207b\u00b2 N\u207b\u00b9; share = difference / |generic|.")
    return "\n".join(lines)


def model_info(model, missing=(), file_name=None) -> str:
    """The model's line; `file_name`: the name it was uploaded under (identical uploads share one Model)."""
    n = len(explorer.right_side_muscles(model))
    name = file_name or Path(model.source).name
    txt = f"Model **{Path(name).stem}** ({model.name}, {n} right-side muscles), from `{name}`."
    if missing:
        txt += f" No bone meshes for {', '.join(missing)}: drawn without them."
    if model.ignored_forces:
        txt += f" Not muscles, so not shown: {', '.join(model.ignored_forces)}."
    return txt + " Sum muscle groups: capacities are summed over a group, potentials averaged (per newton)."


class ModelPanel:
    def __init__(self, gui, state, report, client):
        self.state, self.report, self.client = state, report, client
        self.models = {}  # label -> Model (uploaded, or given with --model)
        self.names = {}  # label -> the file name it was uploaded under
        self._silent = Quiet()  # the widgets' echoes of what the state set, per thread
        self._named = (None, None)  # (model, the file name it was uploaded under), for the info line
        # Model switches in the order they began: a pick still loading when a later pick or an upload began is
        # dropped, not applied over it (viser's callback threads and the upload workers run side by side).
        self._began, self._switching = 0, threading.RLock()
        with gui.add_folder("Model & groups", expand_by_default=False):
            first = self._initial_label()  # a --model/--session model is listed too (viser needs it among the options)
            self.pick = gui.add_dropdown("Model", tuple(MODELS) + tuple(self.models), initial_value=first)
            self.pick.on_update(lambda _: self._silent or report.guard("Model", self._on_pick))
            self.upload = gui.add_upload_button("Upload .osim", mime_type=".osim")
            answer_uploads(self.upload, state, client, "Model", self._on_upload)
            sessions.add_upload(gui, state, report, client)
            self.sum_groups = gui.add_checkbox("Sum muscle groups", False)
            self.sum_groups.on_update(lambda _: report.guard("Groups", state.set_display, self.sum_groups.value))
            self.info = gui.add_markdown(model_info(state.model))
            self.generic = gui.add_checkbox(GENERIC_LABEL, False,
                                            hint="The generic model of this model's family at the same posture")
            self.generic_md = gui.add_markdown("")
            self.pivot = gui.add_dropdown("Pivot", tuple(PIVOT_LABELS.values()), initial_value=PIVOT_LABELS["B"])
            self.bilateral = gui.add_checkbox("Bilateral (both legs)", False)
            self.welded = gui.add_checkbox("Welded foot", False)
            for h in (self.pivot, self.bilateral, self.welded):
                h.on_update(lambda _: report.guard("Model options", self._on_options))
        state.subscribe("model", lambda m: self._show_info(m))
        state.subscribe("session", lambda ses: report.guard("Session", self._add_model, sessions.model_label(ses),
                                                            ses.model))
        self._matches = {}  # id(model) -> (model, GenericMatch)
        self._generic_job = Latest(self._show_generic, 0.15, report, "Generic model", alive=lambda: not state.closed)
        self.generic.on_update(lambda _: self._generic_job.request())
        state.subscribe("view", lambda *_: self.generic.value and self._generic_job.request())

    def _initial_label(self):
        m, ses = self.state.model, self.state.session
        if ses is not None and ses.model is m:
            label = sessions.model_label(ses)
            self.models[label] = m
            return label
        for label, key in MODELS.items():
            if Path(m.source).stem == key:
                return label
        label = f"{m.name} (--model)"
        self.models[label] = m
        return label

    def _on_options(self):
        pivot = next(k for k, v in PIVOT_LABELS.items() if v == self.pivot.value)
        self.state.set_options(pivot, self.bilateral.value, self.welded.value)

    def _begin(self) -> int:
        with self._switching:
            self._began += 1
            return self._began

    def _on_pick(self):
        began, label = self._begin(), self.pick.value
        model = self.models[label] if label in self.models else explorer.load_model(MODELS[label])
        name = self.names.get(label)
        with self._switching:
            if began != self._began:
                return  # a later pick or upload began meanwhile: it is the one the tab takes
            if model is not self.state.model:
                self._named = (model, name)
                self.state.set_model(model)
            elif name != self._named[1]:  # the same content uploaded under another name
                self._named = (model, name)
                self._show_info(model)

    def _on_upload(self, f):
        """Read by explorer.app.uploads (size and time limits, a child process, no file left behind; one Model per
        content), on the upload workers, never on the event loop; answered by app/upload_answers: the line
        returned here, or the refusal raised (also shown in the panel)."""
        if self.state.closed:
            return None
        name = uploads.safe_name(f.name) if str(f.name).lower().endswith(".osim") else f.name
        before = self._named
        try:
            self._begin()  # a pick still loading is dropped
            up = uploads.read_model_upload(f.name, f.content)
            model = up.model
            with self._switching:
                self._named = (model, up.name)
                self.state.set_model(model)  # evaluates once first: a model that cannot be evaluated is refused
        except (explorer.ModelError, explorer.InputError) as err:
            msg = str(err).splitlines()[0] if str(err) else type(err).__name__
            log.info("model upload %s rejected: %s", name, msg)
            self._named = before
            still = before[1] if before[0] is self.state.model and before[1] else self.state.model.source
            self.info.content = f"**{name} was not loaded:** {msg}\n\nStill using **{Path(still).stem}**."
            raise
        label = f"{Path(up.name).stem} (uploaded)"
        self.names[label] = up.name
        self._add_model(label, model)
        skipped = f"; {len(up.notes)} mesh(es) skipped: {up.notes[0]}" if up.notes else ""
        return f"{len(model.muscles)} muscles{skipped}"

    def _add_model(self, label, model):
        """`model` (already the tab's: an OpenCap session's) listed and picked in the Model dropdown."""
        self.models[label] = model
        with self._silent:
            if label not in self.pick.options:
                self.pick.options = tuple(self.pick.options) + (label,)
            self.pick.value = label

    def _show_info(self, model):
        from explorer.app.view_geometry import meshes_for

        s, cache = self.state, self.state.cache  # one read: another thread may switch the model meanwhile
        if model is not cache.model:
            return  # changed again meanwhile: that change shows its own
        # the bodies drawn for this model (the tab's view may still be the previous model's)
        bodies = s.evaluate_many([[s.theta0, *s.posture]], cache=cache).bodies
        meshes = meshes_for(cache, bodies)
        named, name = self._named
        self.info.content = model_info(model, [b for b, m in meshes.items() if m is None],
                                       name if named is model else None)

    def _match(self, model):
        hit = self._matches.get(id(model))
        if hit is None or hit[0] is not model:
            hit = (model, generic_model_of(model))
            self._matches = {id(model): hit}  # only the current model's
        return hit[1]

    def _show_generic(self):
        """The generic model's potentials beside this model's, at the view's posture (analyses.subject)."""
        if not self.generic.value:
            self.generic_md.content = ""
            return
        view = self.state.view
        if view.hidden:
            self.generic_md.content = "*Hidden until the reveal.*"
            return
        match = self._match(view.model)
        if match.model is None:
            self.generic_md.content = f"No generic model to show: {match.reason}."
        elif match.same:
            self.generic_md.content = f"This is the generic model {match.family} itself: nothing to compare."
        else:
            res = view.result
            cmp = compare_to_generic(view.model, match.model, res.postures, res.options, subject_result=res)
            self.generic_md.content = generic_table(cmp)
