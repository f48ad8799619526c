"""Joint accelerations: what M^-1 R of the selected muscle does at the ankle, knee and hip, as a table titled
"Joint accelerations" and as arcs at the joints in the 3D view (the dynamic-coupling lesson)."""

from __future__ import annotations

from explorer.analyses import joint_accelerations as ja
from explorer.analyses.explain import format_number
from explorer.app.jobs import Latest
from explorer.app.joint_arcs import arcs
from explorer.app.view_geometry import PLANE_Z

HIDDEN = "*Hidden until the reveal.*"


def table_markdown(t) -> str:
    """The table for one muscle (a joint_accelerations.JointAccelerationTable)."""
    lines = [f"Per newton of **{t.muscle}** tension (Eq. 4, M\u207b\u00b9R), {ja.UNIT}:", "",
             "| joint | acceleration | direction | crosses it |", "|---|---:|---|---|"]
    for r in t.rows:
        v = format_number(r.value, 4)
        v = v if v.startswith("\u2212") or r.value == 0 else "+" + v
        lines.append(f"| {r.joint} | {v} | {r.direction} | {'yes' if r.crosses else '**no**'} |")
    lines += ["", "Positive: ankle dorsiflexion, knee extension, hip flexion (OpenSim's signs; Eqs. 17\u201320 "
                  "differentiated with the HAT rigid)."]
    if any(not r.crosses and r.value != 0 for r in t.rows):
        lines.append("A joint it does not cross is accelerated all the same: the links are coupled through M.")
    return "\n".join(lines)


class JointAccelerationsPanel:
    """The table sits in a collapsed folder: redrawn once a burst of slider moves settles (paced with the
    other side-panel redraws); the arcs are part of the 3D view and follow every posture at once."""

    def __init__(self, gui, state, report, scene):
        self.state, self.scene = state, scene
        with gui.add_folder("Joint accelerations", expand_by_default=False):
            self.table = gui.add_markdown("")
            self.arcs = gui.add_checkbox("Arcs at the joints (3D view)", False,
                                         hint="Also shown whenever the muscles are coloured by an induced acceleration")
            self.arcs.on_update(lambda _: report.guard("Joint accelerations", self._draw_arcs, state.view))
        self._job = Latest(lambda: self._show_table(state.view), 0.15, report, "Joint accelerations",
                           alive=lambda: not state.closed)
        state.subscribe("view", self._draw)
        self._show_table(state.view)
        self._draw_arcs(state.view)

    def _draw(self, view):
        self._draw_arcs(view)
        self._job.request()

    def _show_table(self, view):
        res, muscle = view.result, view.selected
        if view.hidden or muscle not in res.muscles:
            text = HIDDEN if view.hidden else ""
        else:
            text = table_markdown(ja.table(res, muscle))
        if self.table.content != text:
            self.table.content = text

    def _draw_arcs(self, view):
        res, muscle = view.result, view.selected
        shown = not view.hidden and muscle in res.muscles and (
            self.arcs.value or view.quantity.key.startswith("induced_acceleration_"))
        if shown:
            self.scene.show_joint_arcs(*arcs(res, muscle, z=PLANE_Z + 0.03))
        else:
            self.scene.show_joint_arcs(None, None, None)
