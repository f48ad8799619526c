"""The 3D view's choices: bone meshes, presentation look, the COM-acceleration arrow, Reset view. It is
the panel that hands each new view of the state to the tab's scene, and a click on a muscle line back to
the state as the selected muscle."""

from __future__ import annotations


class ViewPanel:
    def __init__(self, gui, state, report, scene):
        self.state, self.scene = state, scene
        self.reset_view = gui.add_button("Reset view")
        self.reset_view.on_click(lambda _: report.guard("Reset view", scene.reset_view))
        with gui.add_folder("3D view", expand_by_default=False):
            self.bones = gui.add_checkbox("Bone meshes", True)
            self.bones.on_update(lambda _: report.guard("Bones", scene.set_bones_visible, self.bones.value))
            self.opaque = gui.add_checkbox("Opaque bones (draws faster, hides muscles behind bones)", False)
            self.opaque.on_update(lambda _: report.guard("Opaque bones", scene.set_bones_opaque, self.opaque.value))
            self.arrow = gui.add_checkbox("COM acceleration arrow (muscle)", True)
            self.arrow.on_update(lambda _: report.guard("Arrow", self._draw, state.view))
            self.presentation = gui.add_checkbox("Presentation look", False)
            self.presentation.on_update(lambda _: report.guard("Presentation", self._on_presentation))
        scene.on_muscle_click(lambda name: report.guard("Muscle click", state.select, name))
        state.subscribe("view", self._draw)
        state.subscribe("model", self._on_model)
        self.scene.show(state.view, bool(self.arrow.value))

    def _draw(self, view):
        # the invisible click band moves with the lines, in the same frame: moved later (once a burst
        # settled) it cost the browser a whole extra frame after each move (+100 ms in bench_gui)
        self.scene.show(view, bool(self.arrow.value))

    def _on_presentation(self):
        on = bool(self.presentation.value)
        self.scene.set_presentation(on)
        self.state.set_display(presentation=on)

    def _on_model(self, _model):
        self.scene.set_bones_visible(self.bones.value)
        self.scene.set_bones_opaque(self.opaque.value)
