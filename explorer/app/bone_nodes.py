"""The bone meshes of one tab's 3D view (owned by its Scene; they compute nothing): the full display set,
and a lighter one drawn instead while the posture keeps moving (a slider dragged, a trial played), which
`settle` swaps back once it rests. Software WebGL pays per triangle drawn, and the bones are most of a
frame's triangles (app/view_geometry: MOVING_KEEP).

The bodies are a tree of frames as the model's joints join them (`/bones/pelvis/femur_r/tibia_r/...`), each
frame holding its body's two meshes: a frame is placed relative to its parent, so a posture change sends
only the joints that moved (a slider moves one or two joints: 2-6 messages, not two per body), and both
sets share one placement (`settle` only swaps which set is shown). Without a tree every body is a root."""

from __future__ import annotations

import numpy as np

from explorer.app.viser_door import send
from explorer.jit import jit

BONE_COLOR = (226, 214, 190)
# One see-through layer: front faces only (a double-sided transparent mesh is drawn in two passes, back
# faces then front, and software WebGL pays per triangle drawn), as opaque as the two layers of 0.55 were.
BONE_OPACITY = 0.7
ROOT = "/bones"


def frame_placements(world: np.ndarray, parent: np.ndarray, last: np.ndarray, tol: float = 1e-9):
    """Each frame's placement under its parent, compared with the last one sent: (B, 4, 4) body-to-world
    transforms, (B,) parent index (-1: a root) and (B, 7) the last wxyz and position sent (NaN: none) ->
    (B, 7) the placements (a unit quaternion w, x, y, z, then x, y, z), (B,) turned and (B,) moved (which
    differ from `last` by more than `tol`). One compiled loop: the same in numpy took ~25 calls, ~50 us
    (more with cold caches), on every posture update of every tab."""
    b = len(world)
    local, turned, moved = np.empty((b, 7)), np.empty(b, np.bool_), np.empty(b, np.bool_)
    _placements(np.ascontiguousarray(world, np.float64), np.ascontiguousarray(parent, np.int64),
                np.ascontiguousarray(last, np.float64), float(tol), local, turned, moved)
    return local, turned, moved


def load_compiled() -> None:
    """Compile (or load from numba's cache) the placement loop now, not in the first tab."""
    frame_placements(np.eye(4)[None], np.array([-1]), np.full((1, 7), np.nan))


@jit
def _placements(world, parent, last, tol, local, turned, moved):
    r = np.empty((3, 3))
    for b in range(world.shape[0]):
        p = parent[b]
        for i in range(3):
            if p < 0:
                local[b, 4 + i] = world[b, i, 3]
                for j in range(3):
                    r[i, j] = world[b, i, j]
            else:  # Rp^T R and Rp^T (t - tp)
                local[b, 4 + i] = (world[p, 0, i] * (world[b, 0, 3] - world[p, 0, 3])
                                   + world[p, 1, i] * (world[b, 1, 3] - world[p, 1, 3])
                                   + world[p, 2, i] * (world[b, 2, 3] - world[p, 2, 3]))
                for j in range(3):
                    r[i, j] = world[p, 0, i] * world[b, 0, j] + world[p, 1, i] * world[b, 1, j] + world[p, 2, i] * world[b, 2, j]
        t = r[0, 0] + r[1, 1] + r[2, 2]
        if t > 0.0:  # Shepperd's four cases: the largest of w, x, y, z first (w >= 0 where the trace allows)
            s = 2.0 * np.sqrt(1.0 + t)
            w, x, y, z = 0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s
        elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
            s = 2.0 * np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
            w, x, y, z = (r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s
        elif r[1, 1] > r[2, 2]:
            s = 2.0 * np.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
            w, x, y, z = (r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s
        else:
            s = 2.0 * np.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
            w, x, y, z = (r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s
        local[b, 0], local[b, 1], local[b, 2], local[b, 3] = w, x, y, z
        turned[b] = False
        moved[b] = False
        for k in range(7):
            if not abs(local[b, k] - last[b, k]) <= tol:  # NaN (nothing sent yet) differs too
                if k < 4:
                    turned[b] = True
                else:
                    moved[b] = True


MAX_DEPTH = 16  # frames nested at most this deep (a body deeper in a long chain is placed as a root)


def frame_tree(bodies, parents: dict | None) -> tuple[dict, dict]:
    """({body: its frame's scene name}, {body: the parent body its frame hangs from, or None}): each body's
    frame under its parent's (`parents`: {body: parent body}); a parent outside `bodies`, none, or a chain
    deeper than MAX_DEPTH makes a root."""
    parents, names, up = parents or {}, {}, {}
    for b in bodies:
        chain = [b]
        while chain[-1] not in names:  # walk up to a named frame or a root
            p = parents.get(chain[-1])
            if p not in bodies or p in chain or len(chain) > len(bodies):
                break
            chain.append(p)
        for c in reversed(chain):
            if c in names:
                continue
            p = parents.get(c)
            if p in names and names[p].count("/") <= MAX_DEPTH:
                names[c], up[c] = f"{names[p]}/{c}", p
            else:
                names[c], up[c] = f"{ROOT}/{c}", None
    return names, up


class BoneNodes:
    def __init__(self, client, set_prop):
        """set_prop(handle, prop, value): the scene's change-only property update (the frames' placements are
        compared all at once here)."""
        self.client, self._set = client, set_prop
        self.frames: dict = {}  # body -> frame node, placed relative to its parent's frame
        self.full: dict = {}  # body -> mesh node, the display meshes
        self.light: dict = {}  # body -> mesh node, the lighter meshes drawn while moving
        self.on = True  # bones shown at all ("Bone meshes")
        self.moving = False
        self._posed = False  # the frames were placed since they were built
        self._up: dict = {}  # body -> the parent body its frame hangs from (None: a root)
        self._posed_as: tuple = ()  # the bodies of the transforms `pose` is given (the model's order) ...
        self._rows = None  # ... the rows of those transforms placed (None: all) ...
        self._placed_bodies: tuple = ()  # ... their bodies, (B,) the index of each one's parent frame (-1: a root)
        self._parent = np.empty(0, np.int64)
        self._placed = np.empty((0, 7))  # (B, 7) wxyz and position last sent for each of them

    def ids(self) -> set:
        return {id(h) for h in (*self.frames.values(), *self.full.values(), *self.light.values())}

    def build(self, meshes: dict, moving_meshes: dict | None, parents: dict | None = None):
        """(Re)create the frames and both sets: {body: (vertices, faces) or None}; no lighter set without
        `moving_meshes`; `parents`: {body: parent body} (None: every body a root)."""
        for h in (*self.full.values(), *self.light.values(), *reversed(self.frames.values())):
            h.remove()
        bodies = tuple(meshes)
        names, self._up = frame_tree(bodies, parents)
        self.frames = {b: self.client.scene.add_frame(names[b], show_axes=False)
                       for b in sorted(bodies, key=lambda b: names[b].count("/"))}  # parents first
        self.full = self._meshes(names, "mesh", meshes, self.on)
        self.light = self._meshes(names, "mesh_moving", moving_meshes or {}, False)
        self._arrange(bodies, None, bodies)
        self.moving, self._posed = False, False

    def _meshes(self, names, leaf, meshes, visible):
        return {b: self.client.scene.add_mesh_simple(
            f"{names[b]}/{leaf}", m[0], m[1], color=BONE_COLOR, opacity=BONE_OPACITY, flat_shading=False,
            side="front", cast_shadow=False, receive_shadow=False, visible=visible)
            for b, m in meshes.items() if m is not None and b in names}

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
        """Place the frames at (B, 4, 4) body transforms; a changed posture switches to the lighter set."""
        bodies = tuple(bodies)
        moved = self._place(bodies, np.asarray(transforms, float))
        if moved and self.light and not self.moving and self._posed:
            self.moving = True
            self._show_set()
        self._posed = True

    def settle(self):
        """The full set again (at the last posture shown: both sets hang from the same frames)."""
        if not self.moving:
            return
        self.moving = False
        self._show_set()

    def _place(self, bodies, x) -> bool:
        """Send the frames whose placement changed (all compared at once); True if any did."""
        if bodies != self._posed_as:  # other bodies than the frames': those it can place
            at = {b: i for i, b in enumerate(bodies)}
            keep = [b for b in self.frames if all(a in at for a in self._ancestors(b))]
            self._arrange(bodies, [at[b] for b in keep], tuple(keep))
        if self._rows is not None:
            x = x[self._rows]
        bodies = self._placed_bodies
        last = self._placed
        # rounding noise (1e-16) from re-evaluating the same joint is no change worth a message
        local, turned, moved = frame_placements(x, self._parent, last)
        for bi in np.flatnonzero(turned | moved):
            h = self.frames[bodies[bi]]  # every placed body has its frame
            if turned[bi]:  # what the browser now has: `last`
                send(h, "wxyz", local[bi, :4])
                last[bi, :4] = local[bi, :4]
            if moved[bi]:
                send(h, "position", local[bi, 4:])
                last[bi, 4:] = local[bi, 4:]
        return bool((turned | moved).any())

    def _ancestors(self, b):
        while b is not None:
            yield b
            b = self._up.get(b)

    def _arrange(self, posed_as, rows, bodies):
        """Place `bodies` (rows `rows` of the transforms given for `posed_as`), nothing sent for them yet."""
        at = {b: i for i, b in enumerate(bodies)}
        self._posed_as, self._rows, self._placed_bodies = tuple(posed_as), rows, tuple(bodies)
        self._parent = np.array([at.get(self._up.get(b), -1) for b in bodies], np.int64).reshape(-1)
        self._placed = np.full((len(bodies), 7), np.nan)
