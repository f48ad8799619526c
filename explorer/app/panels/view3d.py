"""The 3D view's choices: bone meshes, presentation look, the COM-acceleration arrow, Reset view. It is
the panel that hands each new view of the state to the tab's scene, and a click on a muscle line back to
the state as the selected muscle.

The scene is rebuilt for another model here, on the thread that draws the views and just before the first
view of that model is drawn: a rebuild on the thread that changed the model (an upload worker, viser's
callback pool) raced the drawing of the views (nodes moved while being removed, bones removed twice).
The checkboxes that touch the scene take the same lock (the scene's own).

While the posture keeps moving the scene draws lighter bones; SETTLE_S after the last move drawn, with no
newer one waiting, they are the full display meshes again (a frame's cost follows its triangles:
app/bone_nodes.py)."""

from __future__ import annotations

from explorer.app.jobs import AfterQuiet
from explorer.app.view_geometry import body_parents, meshes_for, sagittal_muscles

SETTLE_S = 0.6  # s without a move before the full bone meshes come back


class ViewPanel:
    def __init__(self, gui, state, report, scene):
        self.state, self.scene = state, scene
        self._lock = scene.lock  # one of: a view drawn, the scene rebuilt, the bones settled, a checkbox applied
        self._settle = AfterQuiet(self._settle_if_resting, SETTLE_S, report, "Bones")
        self._model = state.view.model  # the model the scene's nodes are built for
        self.reset_view = gui.add_button("Reset view")
        self.reset_view.on_click(lambda _: report.guard("Reset view", scene.reset_view))
        with gui.add_folder("3D view", expand_by_default=False):
            self.bones = gui.add_checkbox("Bone meshes", True)
            self.bones.on_update(lambda _: report.guard("Bones", self._locked, scene.set_bones_visible, self.bones.value))
            self.opaque = gui.add_checkbox("Opaque bones (draws faster, hides muscles behind bones)", False)
            self.opaque.on_update(lambda _: report.guard("Opaque bones", self._locked, scene.set_bones_opaque,
                                                         self.opaque.value))
            self.arrow = gui.add_checkbox("COM acceleration arrow (muscle)", True)
            self.arrow.on_update(lambda _: report.guard("Arrow", self._redraw))
            self.presentation = gui.add_checkbox("Presentation look", False)
            self.presentation.on_update(lambda _: report.guard("Presentation", self._on_presentation))
        scene.on_muscle_click(lambda name: report.guard("Muscle click", state.select, name))
        state.subscribe("view", self._draw)
        state.subscribe("camera", lambda cam: report.guard("Lesson camera", self._look, cam))
        self._redraw()

    def _locked(self, fn, *args):
        with self._lock:
            fn(*args)

    def _redraw(self):
        with self._lock:  # the state's newest view, read under the lock: never an older one after a newer
            self._draw(self.state.view)

    def _draw(self, view):
        # the invisible click band moves with the lines, in the same frame: moved later (once a burst
        # settled) it cost the browser a whole extra frame after each move (+100 ms in bench_gui)
        with self._lock:
            if view.model is not self._model:
                self._rebuild(view)
            self.scene.show(view, bool(self.arrow.value))
            if self.scene.moving:
                self._settle.request()

    def _settle_if_resting(self):
        """The full bones once the posture rests: not while a newer posture waits to be drawn (a loaded server
        answers a tab more than SETTLE_S after its last answer while the slider still moves: 100 tabs swapped
        the bone sets before and after nearly every update)."""
        if self.state.pending and not self.state.closed:
            self._settle.request()
        else:
            self.scene.settle()

    def _rebuild(self, view):
        """The scene's bones and muscle buffer for the view's model (before its first view is drawn)."""
        res, s = view.result, self.state
        # the tab's own cache holds the model's meshes (Caches.get of an evicted model would make them again)
        cache = s.cache if s.cache.model is view.model else s.caches.get(view.model)
        self.scene.set_model(meshes_for(cache, res.bodies), len(sagittal_muscles(res)[0]),
                             meshes_for(cache, res.bodies, moving=True), body_parents(res))
        self._model = view.model
        self.scene.set_bones_visible(self.bones.value)
        self.scene.set_bones_opaque(self.opaque.value)

    def _on_presentation(self):
        on = bool(self.presentation.value)
        with self._lock:
            self.scene.set_presentation(on)
        self.state.set_display(presentation=on)

    def _look(self, camera):
        """A lesson step's camera: (position, look_at, up) in the scene frame."""
        pos, look, up = camera
        client = self.scene.client
        with client.atomic():
            cam = client.camera
            cam.up_direction, cam.look_at, cam.position = up, look, pos
