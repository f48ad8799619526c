"""One browser tab built: its state, its scene and its panels, in the order the panel shows them.

The first screen (1440 x 900) holds "Follow the presenter" while a presenter is live, a lesson's caption with
Back/Next, the posture sliders and live angles, the colouring with its legend, and the selected muscle's
heatmap; the other features sit in collapsed folders below, in the order of the three uses (explore, teach,
slides), then the rest (FOLDERS)."""

from __future__ import annotations

import logging

import numpy as np

from explorer.app import browser
from explorer.app.budget import BUDGET
from explorer.app.jobs import Reporter
from explorer.app.panels.capacity import CapacityPanel
from explorer.app.panels.check3d import Check3DPanel
from explorer.app.panels.classroom import ClassroomPanel
from explorer.app.panels.colouring import ColouringPanel
from explorer.app.panels.contributions import ContributionsPanel
from explorer.app.panels.export import ExportPanel
from explorer.app.panels.grid_views import GridViewsPanel
from explorer.app.panels.how_computed import HowComputedPanel
from explorer.app.panels.joint_accelerations import JointAccelerationsPanel
from explorer.app.panels.lesson_writer import LessonWriterPanel
from explorer.app.panels.lessons import LessonsPanel
from explorer.app.panels.model import ModelPanel
from explorer.app.panels.posture import PosturePanel
from explorer.app.panels.trial import TrialPanel
from explorer.app.panels.view3d import ViewPanel
from explorer.app.panels.whatif import WhatIfPanel
from explorer.app.scene import Scene
from explorer.app.state import TabState
from explorer.app.view_geometry import FRAME_POSTURES, body_box, body_parents, meshes_for, sagittal_muscles

log = logging.getLogger("explorer.app")
TITLE = "**Sit-to-stand IAA explorer** \u2014 4-link model (Schloemer & Siston)"
# The side panel's folders top to bottom (the GUI tests and the docs' tour follow these labels).
FOLDERS = {"explore": ("Presets & ranges", "What-if: A/B and search", "Trial", "Capacity & strength"),
           "teach": ("Classroom", "Lessons", "Joint accelerations"),
           "slides": ("Export",),
           "the rest": ("Heatmap axes", "Legend", "3D view", "Model & groups", "3D check", "How it is computed")}


class Tab:
    def __init__(self, client, caches, model, exports_dir, run, timing=None, trial=None, grf=None, hub=None,
                 lesson=None, address="", session=None):
        self.client = client
        self.report = Reporter(client)
        client.scene.configure_default_lights(True, cast_shadow=False)  # shadows: most of a software-GL frame
        client.scene.configure_environment_map(None)
        browser.install(client)
        self.state = s = TabState(caches, model, run=run, timing=timing, report=self.report, batch=client.atomic)
        if session is not None:  # --session: the panels list its trials and name its model
            s.load_session(session)
        res = s.view.result
        self.scene = Scene(client, meshes_for(s.cache, res.bodies), len(sagittal_muscles(res)[0]),
                           meshes_for(s.cache, res.bodies, moving=True), body_parents(res))
        s.subscribe("model", self._on_model)  # the camera framing (the 3D view panel rebuilds the scene)
        s.subscribe("view", lambda _: BUDGET.moving(id(s)))  # the redraw budget paces while many tabs move
        gui = client.gui
        gui.configure_theme(control_width="large", show_share_button=False)
        gui.add_markdown(TITLE)
        r = self.report
        # The first screen: a live presenter's "Follow the presenter", a lesson's caption with its Back/Next, the
        # sliders and angles, the colouring, the heatmap with its bars. Then the folders by use: explore, teach,
        # slides, then the settings and checks.
        classroom = ClassroomPanel(gui, s, r, client, hub, address) if hub is not None else None
        lessons = LessonsPanel(gui, s, r, client)
        posture, colouring, grid = PosturePanel(gui, s, r), ColouringPanel(gui, s, r), GridViewsPanel(gui, s, r)
        # explore: posture presets, what-if, real trials, capacity and strength
        posture.add_secondary(gui)
        whatif, trial_panel = WhatIfPanel(gui, s, r, client), TrialPanel(gui, s, r, client, trial, grf)
        with trial_panel.folder:  # what each muscle did along the trial, inside the Trial folder
            contributions = ContributionsPanel(gui, s, r, client, exports_dir)
        self.panels = [posture, colouring, grid, whatif, trial_panel, contributions, CapacityPanel(gui, s, r, self.scene)]
        # teach: the classroom (presenter, predict then reveal, class results), lessons and writing one, joints
        if classroom is not None:
            classroom.add_folder(gui)
        with lessons.add_folder(gui):
            writer = LessonWriterPanel(gui, s, r, client)
        self.panels += [lessons, writer, JointAccelerationsPanel(gui, s, r, self.scene)]
        # slides
        self.panels.append(ExportPanel(gui, s, r, client, exports_dir, self.scene))
        # the rest: the views' settings, the model, the checks
        grid.add_secondary(gui, r)
        colouring.add_secondary(gui)
        self.panels += [ViewPanel(gui, s, r, self.scene), ModelPanel(gui, s, r, client), Check3DPanel(gui, s, r, client)]
        how = HowComputedPanel(gui, s, r, client)
        self.panels.append(how)
        self.classroom = classroom
        if lesson is not None:
            r.guard("Lesson", s.load_lesson, lesson)
        s.subscribe("trial", lambda t: r.guard("Camera framing", self.frame))
        self.frame()
        # panels with background work start once the tab is built: the page shows it whole
        how.start()
        if classroom is not None:
            classroom.start()

    def frame(self):
        """Camera over the seated and standing postures and the trial's frames (walking trials lean far);
        on connect, trial load and model change only, never on a slider move."""
        s, t, cache = self.state, self.state.trial, self.state.cache  # one read of the model another thread may switch

        def box():
            pts = np.asarray(FRAME_POSTURES, float)
            if t is not None and len(t.postures):
                p = np.asarray(t.postures, float)
                pts = np.concatenate([pts, p[np.linspace(0, len(p) - 1, min(len(p), 60)).round().astype(int)]])
            return body_box(s.evaluate_many(pts, cache=cache), cache.meshes)

        # the same model, options and trial frame the same box in every tab: computed once for all
        lo, hi = cache.shared(("frame box", id(t), s.options), box, owner=t)
        self.scene.frame(lo, hi)

    def _on_model(self, _model):
        # the scene's nodes are rebuilt by the 3D view panel, on the thread that draws the views (a rebuild
        # here, on the thread that changed the model, raced them)
        self.report.guard("Camera framing", self.frame)

    def close(self):
        if self.classroom is not None:
            self.classroom.close()
        self.state.close()
        BUDGET.forget(id(self.state))
