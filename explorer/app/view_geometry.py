"""Display geometry, computed from the core's results and nothing else: simplified bone meshes, the box
the bodies occupy (for the camera), and the camera that frames it. No viser here."""

from __future__ import annotations

import functools
import math

import numpy as np

from explorer.figures import muscle_paths
from explorer.osim.meshes import body_meshes

PLANE_Z = 0.2  # the 4-link model is drawn in this sagittal plane, in front of the right leg (camera at +Z)
CAMERA_FOV = np.radians(40.0)
# viser's camera in a tab's browser before the tab frames it, and whenever its canvas mounts again: position,
# look_at (m); the server's initial camera
INITIAL_CAMERA = ((0.05, 0.75, 2.8), (0.05, 0.75, 0.08))


# Software WebGL (SwiftShader, what a lab PC without a GPU draws with) pays per triangle drawn: the bones,
# see-through and double-sided, are drawn twice per frame, and were most of the frame at 16k triangles.
DISPLAY_KEEP = 0.1  # share of each mesh's triangles kept for display (quadric simplification) ...
DISPLAY_MIN_FACES = 120  # ... but never fewer than this (small bones keep their shape) ...
DISPLAY_MAX_FACES = 600  # ... nor more (a densely meshed spine or skull costs as much as the rest of a leg)
# While the posture keeps moving (a slider dragged, a trial played) the bones are drawn from a lighter set,
# and the full display meshes come back once it rests (app/panels/view3d.py): a frame's cost follows its
# triangles, and the bones are most of them.
MOVING_KEEP = 0.35  # share of each mesh's display triangles kept while moving (min_faces halved too)


def simplify(vertices, faces, keep=DISPLAY_KEEP, min_faces=DISPLAY_MIN_FACES, max_faces=DISPLAY_MAX_FACES):
    """Quadric edge-collapse simplification for display (fast-simplification): about `keep` of the
    triangles, at least `min_faces` and at most `max_faces`; a mesh already that small is returned as it is."""
    faces = np.asarray(faces)
    target = max(int(min_faces), min(int(max_faces), int(round(keep * len(faces)))))
    if len(faces) <= target:
        return vertices, faces
    import fast_simplification

    v, f = fast_simplification.simplify(np.asarray(vertices, np.float64), faces.astype(np.int32),
                                        target_reduction=1.0 - target / len(faces))
    if len(f) == 0:  # degenerate input: drawn as it is rather than not at all
        return vertices, faces
    return v, f


def merged_body_meshes(model, body, share: float = 1.0):
    """All meshes of one body as one (vertices, faces) pair, body frame; None if it has none. Each mesh is
    simplified for display (`simplify`; the core's meshes are untouched). A mesh that cannot be read
    (missing, or refused: see explorer.osim.meshes) is left out; the others are still drawn."""
    ms = body_meshes(model, body, notes=[])
    if not ms:
        return None
    verts, faces, off = [], [], 0
    for m in ms:
        v, f = simplify(m.vertices, m.faces, keep=DISPLAY_KEEP * share, min_faces=DISPLAY_MIN_FACES * min(1.0, 2 * share),
                        max_faces=DISPLAY_MAX_FACES * share)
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


def meshes_for(cache, bodies, moving: bool = False) -> dict:
    """{body: (vertices, faces) or None} of the cache's model, computed once per body (shared, read-only).
    moving: the lighter set drawn while the posture keeps moving (`MOVING_KEEP` of those triangles)."""
    import explorer

    for b in bodies:
        if b not in cache.meshes:
            try:
                cache.meshes[b] = merged_body_meshes(cache.model, b)
            except explorer.ModelError:
                cache.meshes[b] = None
    if not moving:
        return {b: cache.meshes[b] for b in bodies}
    light = cache.moving_meshes
    for b in bodies:
        if b not in light:
            try:  # each mesh of the body simplified on its own, from its full resolution (thin ribs survive)
                light[b] = None if cache.meshes[b] is None else merged_body_meshes(cache.model, b, MOVING_KEEP)
            except explorer.ModelError:
                light[b] = None
    return {b: light[b] for b in bodies}


def body_parents(res) -> dict:
    """{body: its parent body} as the model's joints join the evaluated bodies (the ground's children: None)."""
    sk = res.compiled.skeleton
    return {b: (sk.bodies[p] if p >= 0 else None) for b, p in zip(sk.bodies, sk.parent_index)}


def sagittal_muscles(res, i=0):
    """(S, 2, 3) segments of every muscle path at posture i as drawn (`muscle_paths.drawn_paths`: with a
    wrapping model's tangent points) with a fixed count per model: an inactive (conditional) path
    point or an unused wrap slot sits on a neighbour, so its segments have zero length instead of
    disappearing (the line buffer keeps its length); and (S,) the muscle index of each segment.
    Every muscle at once (no loop over muscles: this runs on every posture update of every tab)."""
    points, start = muscle_paths.drawn_paths(res)
    pairs, owner = _segment_pairs(np.asarray(start, np.int64).tobytes(), points.shape[1])
    return points[i].astype(np.float32)[pairs], owner


def muscle_segments(owner: np.ndarray, m: int) -> tuple[int, int]:
    """[a, b): the segments of muscle m in `sagittal_muscles`' (S,) owners (in muscle order: one run each)."""
    a, b = np.searchsorted(owner, (m, m + 1))
    return int(a), int(b)


def chain_points(res, i=0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The 4-link model at posture i as drawn in the muscle plane: (9, 3) float32 marker centres (pivot, A,
    K, H; the four segment COMs; the whole-body COM, each a little nearer the camera than the last kind),
    (4, 2, 3) float32 the links (pivot-A, A-K, K-H, H-HAT COM) and (3,) the whole-body COM marker's centre."""
    pm = res.planar
    joints, coms = pm.joints[i], pm.link_com[i]
    markers = np.empty((9, 3), np.float32)
    markers[:4, :2], markers[4:8, :2], markers[8, :2] = joints[:4], coms[:4], res.com[i]
    markers[:4, 2], markers[4:8, 2], markers[8, 2] = PLANE_Z, PLANE_Z + 0.01, PLANE_Z + 0.02
    links = np.empty((4, 2, 3), np.float32)
    links[:, 0, :2], links[:3, 1, :2], links[3, 1, :2] = joints[:4], joints[1:4], coms[3]
    links[..., 2] = PLANE_Z
    return markers, links, markers[8].astype(float)


@functools.lru_cache(maxsize=64)
def _segment_pairs(start: bytes, n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """(S, 2) point indices of each drawn segment and (S,) its muscle, for muscles starting at `start`
    ((M,) int64 bytes) in a path of `n_points`: fixed per model, found once (read-only arrays)."""
    start = np.frombuffer(start, np.int64)
    muscle = np.repeat(np.arange(len(start)), np.diff(np.append(start, n_points)))  # of each point
    seg = np.flatnonzero(muscle[:-1] == muscle[1:])  # segment (j, j + 1) inside one muscle
    pairs, owner = np.stack([seg, seg + 1], axis=1), muscle[seg]
    pairs.flags.writeable = owner.flags.writeable = False
    return pairs, owner


ARROW_M = 0.4  # m: the arrow of a COM acceleration at the colour scale's limit (and the longest one)
ARROW_HEAD_M = 0.04


def arrow_strokes(com, ax: float, ay: float, limit: float) -> np.ndarray:
    """(3, 2, 3) float32 the shaft and the two head strokes of the arrow of a COM acceleration (ax, ay) per
    newton drawn from `com` (x, y, z; m), ARROW_M long at `limit` and never longer; a zero (or non-finite)
    acceleration collapses to a point inside the COM marker. Two-vector arithmetic in Python floats: a numpy
    call per step costs more than the step, on every posture update of every tab."""
    out = np.empty((3, 2, 3), np.float32)
    out[:] = com
    n = math.hypot(ax, ay)
    if not (n > 0 and math.isfinite(n)):
        return out
    scale = min(ARROW_M, ARROW_M * n / max(limit, 1e-12)) / n
    dx, dy = ax * scale, ay * scale
    d = math.hypot(dx, dy) + 1e-12
    ux, uy = dx / d, dy / d
    tx, ty = float(com[0]) + dx, float(com[1]) + dy
    h = ARROW_HEAD_M
    out[0, 1, :2] = tx, ty  # the shaft, then the two strokes of the head
    out[1:, 0, :2] = tx, ty
    out[1, 1, :2] = tx - h * ux - h * 0.5 * uy, ty - h * uy + h * 0.5 * ux
    out[2, 1, :2] = tx - h * ux + h * 0.5 * uy, ty - h * uy - h * 0.5 * ux
    return out


def nearest_segment(segs, origin, direction):
    """The segment of (S, 2, 3) `segs` nearest to a click's ray (origin, direction; world metres), each
    measured in the x-y plane at its own depth (z of its middle; the view is sagittal, along z): (index,
    distance in metres), or None when the ray runs parallel to x-y or every segment lies behind it."""
    o, d = np.asarray(origin, float), np.asarray(direction, float)
    segs = np.asarray(segs, float)
    if abs(d[2]) < 1e-9 or len(segs) == 0:
        return None
    t = (segs[:, :, 2].mean(axis=1) - o[2]) / d[2]
    q = o[None, :2] + t[:, None] * d[None, :2]
    a, b = segs[:, 0, :2], segs[:, 1, :2]
    ab = b - a
    den = np.einsum("ij,ij->i", ab, ab)
    u = np.clip(np.einsum("ij,ij->i", q - a, ab) / np.where(den > 0, den, 1.0), 0.0, 1.0)
    dist = np.where(t > 0, np.linalg.norm(a + u[:, None] * ab - q, axis=1), np.inf)
    k = int(np.argmin(dist))
    return None if not np.isfinite(dist[k]) else (k, float(dist[k]))


def unit_sphere():
    """A unit icosphere of one subdivision (80 triangles, round at the markers' ~10 px; nine markers of
    1,280 triangles each cost software WebGL as much as the torso): (V, 3) float32, (F, 3) uint32."""
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=1, radius=1.0)
    return np.asarray(m.vertices, np.float32), np.asarray(m.faces, np.uint32)
