"""The 3D view of one tab: bones, the 4-link model over them, COMs, floor, muscles, the selected muscle's
COM-acceleration arrow and the capacity polygon. It owns its scene nodes, computes nothing, and sends
only what changed since the last frame (software WebGL and a loaded server pay for every message).

Line widths: on screen in pixels (`WIDTHS` x `PX_PER_M`): a world-unit viser line is two passes (a core
and a blended antialiasing fringe), and software WebGL spent a quarter of a frame on the lines. Exports
render them in metres (`for_export`), so a figure of any size and aspect has the widths of `WIDTHS`.

Muscle colours: the muscle lines are created with per-vertex colours and keep them. viser's line
material is created once per node; created with one uniform colour, later per-vertex colours are
multiplied with white by a shader compiled without vertex colours whenever the browser drew a frame
in between (three.js does not recompile on a `vertexColors` change): all muscles white, on some loads.
"""

from __future__ import annotations

import contextlib
import threading

import numpy as np
import viser

from explorer.app.bone_nodes import BoneNodes
from explorer.app.camera import CameraFraming
from explorer.app.joint_arcs import SEGMENTS as _ARC_SEGMENTS
from explorer.app.view_geometry import PLANE_Z, arrow_strokes, chain_points, muscle_segments, nearest_segment, sagittal_muscles, unit_sphere
from explorer.app.viser_door import send, send_arrays
from explorer.figures.colors import srgb_to_linear, to_rgb

PICK_TOLERANCE = 0.03  # m: a click farther than this from every muscle line selects nothing

LINK_COLOR = (40, 40, 40)
JOINT_COLOR = (250, 250, 250)
COM_COLOR = (20, 160, 60)
BODY_COM_COLOR = (230, 150, 0)
ARROW_COLOR = (120, 0, 160)
POLY_COLOR = (0, 110, 110)
HIDDEN_COLOR = (150, 150, 150)
ARC_COLOR = (200, 90, 0)
ARC_SEGMENTS = _ARC_SEGMENTS + 2  # the arc and its arrowhead
MARKER_RADII = np.array([0.022] * 4 + [0.018] * 4 + [0.032], np.float32)  # m: joints, segment COMs, body COM
# viser's per-instance colours reach the shader as linear values (a node's own colour is converted from sRGB
# first): given linearised, the markers look exactly as the spheres of one colour each did
MARKER_COLORS = srgb_to_linear([JOINT_COLOR] * 4 + [COM_COLOR] * 4 + [BODY_COM_COLOR])
WIDTHS = {"links": 0.015, "muscles": 0.012, "muscle_edges": 0.017, "highlight_edge": 0.032, "highlight": 0.02}
POLY_WIDTH = 0.01  # m: the capacity polygon, its gravity arrow and the joint-acceleration arcs
PX_PER_M = 420.0  # screen pixels per metre at the default framing (a 900-pixel-high canvas, the body framed)
FLOOR = np.array([[[-1.2, 0, PLANE_Z], [0.6, 0, PLANE_Z]]], np.float32)
EDGE_BEHIND = np.array([0, 0, -0.004], np.float32)  # each muscle's dark edge, just behind it
HIGHLIGHT_BEHIND = np.array([0, 0, -0.005], np.float32)
# The 4-link chain, the COM-acceleration arrow and the floor are one line node (four links, three arrow
# strokes, the floor): every viser line costs software WebGL two draw calls a frame (core and antialiasing
# fringe). Per-vertex colours reach the shader as linear values (as the markers' do): linearised here.
LINK_COLORS = np.repeat(srgb_to_linear([LINK_COLOR] * 4 + [ARROW_COLOR] * 3 + [(90, 90, 90)])[:, None], 2, axis=1)


class Scene:
    def __init__(self, client: viser.ClientHandle, meshes: dict, muscle_segments: int, moving_meshes: dict | None = None,
                 parents: dict | None = None):
        self.client = client
        # one of: a view shown, the scene rebuilt for another model, the bones settled, a checkbox applied, an
        # export's line widths (every caller that touches the nodes holds it: they come from several threads)
        self.lock = threading.RLock()
        s = client.scene
        s.set_up_direction("+y")
        self._sent: dict = {}
        self._widths: dict = {}  # line node name -> (handle, WIDTHS kind or None)
        self.thick = 1.0
        self._bones = BoneNodes(client, self._set)
        self.set_meshes(meshes, moving_meshes, parents)
        z = np.zeros((1, 2, 3), np.float32)
        self.links = self._lines("/model/links", np.concatenate([np.zeros((7, 2, 3), np.float32), FLOOR]),
                                 LINK_COLORS, "links")
        # pivot, A, K, H; the four segment COMs; the whole-body COM: one node, one message per posture
        v, f = unit_sphere()
        self.markers = s.add_batched_meshes_simple(
            "/model/markers", v, f, batched_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (9, 1)),
            batched_positions=np.zeros((9, 3)), batched_scales=MARKER_RADII, batched_colors=MARKER_COLORS, lod="off")
        # Each muscle over a slightly thicker dark edge set just behind it (away from the +Z camera), so
        # near-zero (white) muscles stay visible on the white background.
        self.muscles = self.muscle_edges = None
        self._make_muscles(muscle_segments)
        self.highlight_edge = self._lines("/muscles/selected_edge", z, (0, 0, 0), "highlight_edge")
        self.highlight = self._lines("/muscles/selected", z, (0, 0, 0), "highlight")
        self.label = s.add_label("/muscles/label", "", position=(0, 0, 0))
        self.poly = self._lines("/capacity/polygon", z, POLY_COLOR, None, visible=False)
        self.gravity = self._lines("/capacity/gravity", np.zeros((3, 2, 3)), (0, 0, 0), None, visible=False)
        self.poly_label = s.add_label("/capacity/polygon_label", "", position=(0, 0, 0), visible=False)
        self.arcs = [self._lines(f"/model/arc_{j}", np.zeros((ARC_SEGMENTS, 2, 3)), ARC_COLOR, None, visible=False)
                     for j in ("ankle", "knee", "hip")]
        self.arc_labels = [s.add_label(f"/model/arc_{j}_label", "", position=(0, 0, 0), visible=False)
                           for j in ("ankle", "knee", "hip")]
        self.camera = CameraFraming(client)
        self._click_fn = None
        self._drawn = None  # (segments, owner, muscle names) of the last posture shown, for clicks

    def _lines(self, name, pts, color, kind, visible=True):
        h = self.client.scene.add_line_segments(name, pts, color, thickness=self._width(kind) * PX_PER_M,
                                                thickness_units="screen", visible=visible)
        self._widths[name] = (h, kind)
        return h

    def _width(self, kind) -> float:
        """Metres: the line kind's width, thicker in presentation mode."""
        return (WIDTHS[kind] if kind else POLY_WIDTH) * self.thick

    def _set_widths(self, world: bool):
        for h, kind in self._widths.values():
            w = self._width(kind)
            self._set(h, "thickness_units", "world" if world else "screen")
            self._set(h, "thickness", w if world else w * PX_PER_M)

    @contextlib.contextmanager
    def for_export(self):
        """Inside: the view as an export renders it: the full bone meshes (`settle`) and every line in world
        units (metres); screen pixels after."""
        with self.lock:
            self.settle()
            self._set_widths(True)
        try:
            yield
        finally:
            with self.lock:
                self._set_widths(False)

    # ------------------------------------------------------------ change-only property updates
    def _set(self, handle, prop, value):
        """Send `handle.prop = value` only when it differs from what was sent last."""
        key = (id(handle), prop)
        old = self._sent.get(key)
        if old is not None and _same(old, value):
            return
        self._sent[key] = value.copy() if isinstance(value, np.ndarray) else value
        send(handle, prop, value)

    def _set_arrays(self, handle, **values):
        """`_set` of several array properties of one node: those that changed go in one message."""
        changed = {p: v for p, v in values.items() if (old := self._sent.get((id(handle), p))) is None or not _same(old, v)}
        if len(changed) > 1 and send_arrays(handle, changed):
            self._sent.update({(id(handle), p): np.array(v) for p, v in changed.items()})
        else:
            for p, v in changed.items():
                self._set(handle, p, v)

    def _make_muscles(self, segments: int):
        """The muscle lines, one buffer of `segments` segments for the model (its length never changes),
        created with per-vertex colours (see the module docstring)."""
        for h in (self.muscles, self.muscle_edges):
            if h is not None:
                h.remove()
                self._widths.pop(h.name, None)
        n = max(int(segments), 1)
        z = np.zeros((n, 2, 3), np.float32)
        self.muscle_edges = self._lines("/muscles/edges", z, (70, 70, 70), "muscle_edges")
        self.muscles = self._lines("/muscles/all", z, np.full((n, 2, 3), 128, np.uint8), "muscles")
        live = (id(self.muscles), id(self.muscle_edges))
        self._sent = {k: v for k, v in self._sent.items() if k[0] not in live}

    # ------------------------------------------------------------ clicks on muscles
    def on_muscle_click(self, fn):
        """Call fn(muscle name) when a muscle line is clicked: viser reports clicks anywhere in the scene with
        their ray, and the line nearest to the ray in the muscle plane is picked (viser's lines take no clicks
        of their own, and an invisible band mesh to take them cost software WebGL a pass every frame)."""
        self._click_fn = fn
        self.client.scene.on_click()(self._clicked)

    def _clicked(self, event):
        name = self.muscle_at(event.ray_origin, event.ray_direction)
        if name is not None and self._click_fn is not None:
            self._click_fn(name)

    def muscle_at(self, ray_origin, ray_direction):
        """The muscle drawn nearest to a click ray (within PICK_TOLERANCE), or None."""
        if self._drawn is None:
            return None
        segs, owner, names = self._drawn
        hit = nearest_segment(segs, ray_origin, ray_direction)
        if hit is None or hit[1] > PICK_TOLERANCE:
            return None
        return names[int(owner[hit[0]])]

    def set_model(self, meshes: dict, muscle_segments: int, moving_meshes: dict | None = None,
                  parents: dict | None = None):
        """Another model: its bones and its muscle buffer."""
        with self.lock:
            self.set_meshes(meshes, moving_meshes, parents)
            self._make_muscles(muscle_segments)

    # ------------------------------------------------------------ bones
    def set_meshes(self, meshes: dict, moving_meshes: dict | None = None, parents: dict | None = None):
        """(Re)create the bone meshes, on frames joined as `parents` ({body: parent body}) joins the bodies
        (app/bone_nodes.py)."""
        with self.lock:
            self._sent = {k: v for k, v in self._sent.items() if k[0] not in self._bones.ids()}
            self._bones.build(meshes, moving_meshes, parents)

    @property
    def bones(self) -> dict:
        """{body: mesh node} of the full display set."""
        return self._bones.full

    def set_bones_opaque(self, on: bool):
        """Opaque bones: no blending and no back-to-front sorting (software WebGL draws them a little
        faster), but they hide the muscles behind them."""
        with self.lock:
            self._bones.set_opaque(on)

    def set_bones_visible(self, on: bool):
        with self.lock:
            self._bones.set_visible(on)

    @property
    def moving(self) -> bool:
        """True while the lighter bones are drawn (the posture moved since the last `settle`)."""
        return self._bones.moving

    def settle(self):
        """The posture rests: the full bone meshes again, at the last posture shown."""
        with self.lock, self.client.atomic():
            self._bones.settle()

    def set_presentation(self, on: bool):
        with self.lock:
            self.thick = 1.8 if on else 1.0
            self._set_widths(False)

    # ------------------------------------------------------------ camera (app/camera.py)
    def frame(self, lo, hi):
        """Point the camera so the box (lo, hi) fits the canvas left of the panel; remembered for Reset view."""
        self.camera.frame(lo, hi)

    def reset_view(self):
        self.camera.reset_view()

    @property
    def _camera(self):
        return self.camera.target

    # ------------------------------------------------------------ one posture
    def show(self, view, arrow_on: bool = True, pick: bool = True):
        """Place everything at posture 0 of the view's result; colour muscles by its values (`pick`: kept for
        callers; clicks always find the muscle from the lines last drawn)."""
        res, selected, limit = view.result, view.selected, view.limit
        with self.lock, self.client.atomic():
            self._bones.pose(res.bodies, res.body_transforms[0])
            markers, links, com = chain_points(res)
            self._set(self.markers, "batched_positions", markers)
            segs, owner = sagittal_muscles(res)
            self._drawn = (segs, owner, list(res.muscles))
            rgb = to_rgb(view.values, limit)[owner]
            if getattr(view, "hidden", False):  # predict, then reveal: no colour gives the answer away
                rgb = np.full_like(rgb, HIDDEN_COLOR)
            self._set_arrays(self.muscles, points=segs, colors=np.stack([rgb, rgb], axis=1))
            self._set(self.muscle_edges, "points", segs + EDGE_BEHIND)
            self._show_selected(res, segs, owner, rgb, selected)
            lines = np.empty((8, 2, 3), np.float32)  # the four links, the arrow's three strokes, the floor
            lines[:4], lines[7] = links, FLOOR[0]
            lines[4:7] = self._arrow(res, com, selected, limit, arrow_on and not getattr(view, "hidden", False))
            self._set(self.links, "points", lines)

    def _show_selected(self, res, segs, owner, rgb, selected):
        if selected not in res.muscles:
            self._set(self.highlight, "visible", False)
            self._set(self.highlight_edge, "visible", False)
            self._set(self.label, "text", "")
            return
        a, b = muscle_segments(owner, res.muscles.index(selected))
        sel = segs[a:b]
        self._set_arrays(self.highlight, points=sel, colors=rgb[a])
        self._set(self.highlight_edge, "points", sel + HIGHLIGHT_BEHIND)
        self._set(self.highlight, "visible", True)
        self._set(self.highlight_edge, "visible", True)
        mid = sel[len(sel) // 2, 0]
        self._set(self.label, "position", np.array([mid[0] + 0.03, mid[1], mid[2] + 0.05]))
        self._set(self.label, "text", selected)

    def _arrow(self, res, com, selected, limit, on):
        """The selected muscle's COM-acceleration arrow, three strokes (3, 2, 3) (view_geometry.arrow_strokes)."""
        if not (on and selected in res.muscles):
            return arrow_strokes(com, 0.0, 0.0, limit)
        m = res.muscles.index(selected)
        return arrow_strokes(com, float(res.progression[0, m]), float(res.support[0, m]), limit)

    def show_polygon(self, segments, gravity, label_at, text):
        """The capacity polygon: (V, 2, 3) segments, gravity arrow (3, 2, 3) and label; None hides them."""
        on = segments is not None
        with self.lock, self.client.atomic():
            if on:
                self._set(self.poly, "points", np.asarray(segments, np.float32))
                self._set(self.gravity, "points", np.asarray(gravity, np.float32))
                self._set(self.poly_label, "position", np.asarray(label_at, float))
                self._set(self.poly_label, "text", text)
            for h in (self.poly, self.gravity, self.poly_label):
                self._set(h, "visible", on)


    def show_joint_arcs(self, segments, visible, labels):
        """Joint-acceleration arcs at A, K, H: (3, S, 2, 3) segments, (3,) visible, [(text, position)];
        None hides them."""
        with self.lock, self.client.atomic():
            for k, (arc, lab) in enumerate(zip(self.arcs, self.arc_labels)):
                on = segments is not None and bool(visible[k])
                if on:
                    self._set(arc, "points", np.asarray(segments[k], np.float32))
                if segments is not None:
                    self._set(lab, "text", labels[k][0])
                    self._set(lab, "position", np.asarray(labels[k][1], float))
                self._set(arc, "visible", on)
                self._set(lab, "visible", segments is not None)


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        # rounding noise (1e-16 m) from re-evaluating the same joint is not a change worth a message
        # (max |a - b|: a tenth of np.allclose's cost, and this runs ~30 times per posture update)
        return a.shape == b.shape and (a.size == 0 or float(np.abs(a - b).max()) <= 1e-9)
    return a == b

