"""The 3D view of one client: bones, the 4-link model over them, COMs, floor and muscles."""

from __future__ import annotations

import numpy as np
import viser
import viser.transforms as tf

from explorer.meshes import body_meshes

from .colors import to_rgb

BONE_COLOR = (226, 214, 190)
LINK_COLOR = (40, 40, 40)
JOINT_COLOR = (250, 250, 250)
COM_COLOR = (20, 160, 60)
BODY_COM_COLOR = (230, 150, 0)
PLANE_Z = 0.2  # the 4-link model is drawn in this sagittal plane, in front of the right leg (camera at +Z)
CAMERA_FOV = np.radians(40.0)


def decimate(vertices, faces, cell):
    """Vertex-clustering simplification (display only): vertices snapped to a `cell`-metre grid are merged,
    collapsed triangles dropped. Software WebGL draws the big torso mesh several times faster."""
    key = np.floor(vertices / cell).astype(np.int64)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    inv = inv.reshape(-1)
    sums = np.zeros((len(first), 3))
    np.add.at(sums, inv, vertices)
    verts = sums / np.bincount(inv)[:, None]
    f = inv[faces]
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    f = np.unique(np.sort(f[keep], axis=1), axis=0, return_index=True)[1]
    return verts, inv[faces][keep][np.sort(f)]


DECIMATE_ABOVE = 2500  # vertices
DECIMATE_CELL = 0.012  # m


def merged_body_meshes(model, body):
    """All meshes of one body as one (vertices, faces) pair, body frame; None if it has none. Large meshes
    are simplified for display (the core's meshes are untouched)."""
    ms = body_meshes(model, body)
    if not ms:
        return None
    verts, faces, off = [], [], 0
    for m in ms:
        v, f = m.vertices, m.faces
        if len(v) > DECIMATE_ABOVE:
            v, f = decimate(v, f, DECIMATE_CELL)
        verts.append(v)
        faces.append(f + off)
        off += len(v)
    return np.concatenate(verts).astype(np.float32), np.concatenate(faces).astype(np.uint32)


# Postures the default view must hold: the paper's seated start and upright standing (theta0..3, tilt).
FRAME_POSTURES = ((0.0, 0.0, 90.0, -90.0, 0.0), (0.0, 0.0, 0.0, 0.0, 0.0))
FRAME_MARGIN = 0.08  # m of white around the bodies' bounding box
PANEL_FRACTION = 0.18  # share of the canvas width (right side) the GUI panel covers
DEFAULT_ASPECT = 1.6  # canvas width / height when the client has not reported its size


def body_box(res, mesh_cache, frames=None):
    """(lo, hi) (3,) bounding box of the bone meshes and the 4-link model over the postures `frames` of `res`
    (all by default): display geometry only, from the core's body transforms."""
    n = len(res.postures)
    idx = np.arange(n) if frames is None else np.asarray(frames, int)
    pts = [np.concatenate([res.planar.joints[idx].reshape(-1, 2), res.planar.link_com[idx].reshape(-1, 2)])]
    pts[0] = np.concatenate([pts[0], np.full((len(pts[0]), 1), PLANE_Z)], axis=1)
    for bi, b in enumerate(res.bodies):
        m = mesh_cache.get(b)
        if m is None:
            continue
        v = m[0][:: max(1, len(m[0]) // 400)].astype(float)  # a few hundred vertices are enough for a box
        x = res.body_transforms[idx, bi]
        pts.append((np.einsum("nij,vj->nvi", x[:, :3, :3], v) + x[:, None, :3, 3]).reshape(-1, 3))
    p = np.concatenate(pts)
    return p.min(axis=0), p.max(axis=0)


def framing(lo, hi, aspect=None, fov=CAMERA_FOV):
    """(look_at, position) of a camera on +Z (sagittal view from the right) that fits the box (lo, hi) in the
    part of the canvas the GUI panel does not cover."""
    aspect = aspect if aspect and np.isfinite(aspect) and aspect > 0 else DEFAULT_ASPECT
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    c = (lo + hi) / 2
    half_h = (hi[1] - lo[1]) / 2 + FRAME_MARGIN
    width = hi[0] - lo[0] + 2 * FRAME_MARGIN
    t = np.tan(fov / 2)
    d = max(half_h / t, width / (2 * (1 - PANEL_FRACTION) * t * aspect), 1.0)
    # body centred in the free part: the target moves right by the panel's share of the visible width
    look = np.array([c[0] + PANEL_FRACTION * d * t * aspect, c[1], c[2]])
    return look, look + np.array([0.0, 0.0, d + (hi[2] - c[2])])


class Scene:
    def __init__(self, client: viser.ClientHandle, model, mesh_cache: dict, bodies):
        self.client = client
        s = client.scene
        s.set_up_direction("+y")
        self.thick = 1.0
        self.bones = {}
        for b in bodies:
            if b not in mesh_cache:
                mesh_cache[b] = merged_body_meshes(model, b)
            m = mesh_cache[b]
            if m is None:
                continue
            self.bones[b] = s.add_mesh_simple(f"/bones/{b}", m[0], m[1], color=BONE_COLOR, opacity=0.55,
                                              flat_shading=False, side="double", cast_shadow=False,
                                              receive_shadow=False)
        z = np.zeros((1, 2, 3))
        self.floor = s.add_line_segments("/floor", np.array([[[-1.2, 0, PLANE_Z], [0.6, 0, PLANE_Z]]]),
                                         (90, 90, 90), thickness=0.012)
        self.links = s.add_line_segments("/model/links", np.repeat(z, 4, 0), LINK_COLOR, thickness=0.015)
        self.joints = [s.add_icosphere(f"/model/joint{j}", radius=0.022, color=JOINT_COLOR, subdivisions=2)
                       for j in range(4)]
        self.coms = [s.add_icosphere(f"/model/com{j}", radius=0.018, color=COM_COLOR, subdivisions=2)
                     for j in range(4)]
        self.body_com = s.add_icosphere("/model/body_com", radius=0.032, color=BODY_COM_COLOR, subdivisions=3)
        # Each muscle is drawn over a slightly thicker dark edge, set just behind it (away from the +Z camera),
        # so that near-zero (white) muscles stay visible on the white background.
        self.muscle_edges = s.add_line_segments("/muscles/edges", np.zeros((1, 2, 3)), (70, 70, 70), thickness=0.017)
        self.muscles = s.add_line_segments("/muscles/all", np.zeros((1, 2, 3)), (128, 128, 128), thickness=0.012)
        self.highlight_edge = s.add_line_segments("/muscles/selected_edge", np.zeros((1, 2, 3)), (0, 0, 0),
                                                  thickness=0.032)
        self.highlight = s.add_line_segments("/muscles/selected", np.zeros((1, 2, 3)), (0, 0, 0), thickness=0.02)
        self.arrow = s.add_line_segments("/model/arrow", np.zeros((3, 2, 3)), (120, 0, 160), thickness=0.012)
        self.label = s.add_label("/muscles/label", "", position=(0, 0, 0))

    def set_bones_visible(self, on: bool):
        for h in self.bones.values():
            h.visible = on

    def set_presentation(self, on: bool):
        self.thick = 1.8 if on else 1.0
        self.links.thickness = 0.015 * self.thick
        self.muscles.thickness = 0.012 * self.thick
        self.muscle_edges.thickness = 0.017 * self.thick
        self.highlight_edge.thickness = 0.032 * self.thick
        self.highlight.thickness = 0.02 * self.thick
        self.floor.thickness = 0.012 * self.thick

    def update(self, res, values: np.ndarray, limit: float, selected: str, arrow_on: bool):
        """Place everything at posture 0 of `res`; colour muscles by `values` (M,) on [-limit, limit]."""
        pm = res.planar
        with self.client.atomic():
            for bi, b in enumerate(res.bodies):
                h = self.bones.get(b)
                if h is None:
                    continue
                x = res.body_transforms[0, bi]
                h.wxyz = tf.SO3.from_matrix(x[:3, :3]).wxyz
                h.position = x[:3, 3]
            j = pm.joints[0]
            chain = np.concatenate([j, pm.link_com[0, 3:4]])  # pivot, A, K, H, HAT COM
            p3 = np.concatenate([chain, np.full((5, 1), PLANE_Z)], axis=1)
            self.links.points = np.stack([p3[:-1], p3[1:]], axis=1)
            for k in range(4):
                self.joints[k].position = p3[k]
                self.coms[k].position = (*pm.link_com[0, k], PLANE_Z + 0.01)
            com = np.array([*res.com[0], PLANE_Z + 0.02])
            self.body_com.position = com
            segs, cols, sel = [], [], None
            rgb = to_rgb(values, limit)
            for m, name in enumerate(res.muscles):
                p = res.muscle_path(0, name)
                if len(p) < 2:
                    continue
                sg = np.stack([p[:-1], p[1:]], axis=1)
                segs.append(sg)
                cols.append(np.repeat(rgb[m][None], len(sg), 0))
                if name == selected:
                    sel = (sg, rgb[m], p)
            allseg = np.concatenate(segs).astype(np.float32)
            self.muscles.points = allseg
            self.muscle_edges.points = allseg + np.array([0, 0, -0.004], np.float32)
            c = np.concatenate(cols)
            self.muscles.colors = np.stack([c, c], axis=1)
            if sel is not None:
                self.highlight.points = sel[0].astype(np.float32)
                self.highlight.colors = np.asarray(sel[1])
                self.highlight.visible = True
                self.highlight_edge.points = (sel[0] + np.array([0, 0, -0.005])).astype(np.float32)
                self.highlight_edge.visible = True
                mid = sel[2][len(sel[2]) // 2]
                self.label.position = (mid[0] + 0.03, mid[1], mid[2] + 0.05)
                self.label.text = selected
            else:
                self.highlight.visible = False
                self.highlight_edge.visible = False
                self.label.text = ""
            if arrow_on and selected in res.muscles:
                m = res.muscles.index(selected)
                v = np.array([res.progression[0, m], res.support[0, m]])
                n = np.linalg.norm(v)
                if n > 0:
                    d = v / n * min(0.4, 0.4 * n / max(limit, 1e-12))
                    tip = com[:2] + d
                    u = d / (np.linalg.norm(d) + 1e-12)
                    w = np.array([-u[1], u[0]])
                    hs = 0.04
                    pts = [(com[:2], tip), (tip, tip - hs * u + hs * 0.5 * w), (tip, tip - hs * u - hs * 0.5 * w)]
                    self.arrow.points = np.array([[[*a, com[2]], [*b, com[2]]] for a, b in pts])
                    self.arrow.visible = True
                else:
                    self.arrow.visible = False
            else:
                self.arrow.visible = False
