"""The bone meshes of one tab's 3D view (owned by its Scene; they compute nothing): the full display set,
and a lighter one drawn instead while the posture keeps moving (a slider dragged, a trial played), which
`settle` swaps back once it rests. Software WebGL pays per triangle drawn, and the bones are most of a
frame's triangles (app/view_geometry: MOVING_KEEP)."""

from __future__ import annotations

import numpy as np
import viser.transforms as tf

BONE_COLOR = (226, 214, 190)
# One see-through layer: front faces only (a double-sided transparent mesh is drawn in two passes, back
# faces then front, and software WebGL pays per triangle drawn), as opaque as the two layers of 0.55 were.
BONE_OPACITY = 0.7


def wxyz_of(r) -> np.ndarray:
    """(B, 3, 3) rotation matrices as (B, 4) unit quaternions (w, x, y, z): from the trace where it is well
    away from -1 (every body of a sit-to-stand: ~10 us against ~40 us for viser's four-case conversion,
    on every posture update of every tab), viser's conversion otherwise."""
    t = 1.0 + r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2]
    if not (t > 0.1).all():
        return tf.SO3.from_matrix(r).wxyz
    w = 0.5 * np.sqrt(t)
    q = np.empty((len(r), 4))
    q[:, 0] = w
    k = 0.25 / w
    q[:, 1] = (r[:, 2, 1] - r[:, 1, 2]) * k
    q[:, 2] = (r[:, 0, 2] - r[:, 2, 0]) * k
    q[:, 3] = (r[:, 1, 0] - r[:, 0, 1]) * k
    return q


class BoneNodes:
    def __init__(self, client, set_prop):
        """set_prop(handle, prop, value): the scene's change-only property update."""
        self.client, self._set = client, set_prop
        self.full: dict = {}  # body -> mesh node, the display meshes
        self.light: dict = {}  # body -> mesh node, the lighter meshes drawn while moving
        self.on = True  # bones shown at all ("Bone meshes")
        self.moving = False
        self._pose = None  # (bodies, (B, 4, 4) transforms) last shown

    def ids(self) -> set:
        return {id(h) for h in (*self.full.values(), *self.light.values())}

    def build(self, meshes: dict, moving_meshes: dict | None):
        """(Re)create both sets: {body: (vertices, faces) or None}; no lighter set without `moving_meshes`."""
        for h in (*self.full.values(), *self.light.values()):
            h.remove()
        self.full = self._nodes("/bones", meshes, self.on)
        self.light = self._nodes("/bones_moving", moving_meshes or {}, False)
        self.moving, self._pose = False, None

    def _nodes(self, root, meshes, visible):
        return {b: self.client.scene.add_mesh_simple(
            f"{root}/{b}", m[0], m[1], color=BONE_COLOR, opacity=BONE_OPACITY, flat_shading=False, side="front",
            cast_shadow=False, receive_shadow=False, visible=visible) for b, m in meshes.items() if m is not None}

    def set_opaque(self, on: bool):
        for h in (*self.full.values(), *self.light.values()):
            self._set(h, "opacity", None if on else BONE_OPACITY)

    def set_visible(self, on: bool):
        self.on = bool(on)
        self._show_set()

    def _show_set(self):
        """The set in use shown (if bones are on), the other hidden."""
        light = self.moving and bool(self.light)
        for h in self.full.values():
            self._set(h, "visible", self.on and not light)
        for h in self.light.values():
            self._set(h, "visible", self.on and light)

    def pose(self, bodies, transforms):
        """Place the set in use at (B, 4, 4) body transforms; a changed posture switches to the lighter set."""
        pose = (tuple(bodies), np.array(transforms, float))
        if self.light and not self.moving and self._pose is not None and (
                pose[0] != self._pose[0] or pose[1].shape != self._pose[1].shape
                or float(np.abs(pose[1] - self._pose[1]).max()) > 1e-9):
            self.moving = True
            self._show_set()
        self._pose = pose
        self._place(self.light if self.moving else self.full, pose)

    def settle(self):
        """The full set again, at the last posture shown."""
        if not self.moving:
            return
        self.moving = False
        if self._pose is not None:
            self._place(self.full, self._pose)
        self._show_set()

    def _place(self, nodes, pose):
        bodies, x = pose
        wxyz = wxyz_of(x[:, :3, :3])  # every body at once
        for bi, b in enumerate(bodies):
            h = nodes.get(b)
            if h is not None:
                self._set(h, "wxyz", wxyz[bi])
                self._set(h, "position", x[bi, :3, 3])
