"""Bone outlines in the sagittal plane: each bone mesh's triangles projected onto (x, y) and united.

The outline of a body is exactly the union of its projected triangles (shapely's `union_all`), so a
concave bone (a femur's neck, the pelvis, the arch of the foot) keeps its shape, unlike a convex hull.

Projection onto z = 0 commutes with a rotation about z: for R = Rz(phi) Q, proj(R v + t) =
Rz2(phi) proj(Q v) + t_xy. So the union is computed once per body and per residual rotation Q (the
identity for every body whose joints turn about z) and then only moved in 2D.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import numpy as np
import shapely

SIMPLIFY_M = 2e-4  # outline simplification tolerance (m): far below a printed line width
MIN_TRIANGLE_M2 = 1e-12  # projected triangles smaller than this (edge-on) add nothing to the union


def project_triangles(vertices: np.ndarray, faces: np.ndarray, rotation: np.ndarray | None = None) -> np.ndarray:
    """(F', 3, 2) the mesh's triangles rotated by `rotation` (3, 3) and projected onto (x, y), edge-on
    (zero-area) ones dropped."""
    v = np.asarray(vertices, float)
    if rotation is not None:
        v = v @ np.asarray(rotation, float).T
    tri = v[np.asarray(faces, np.int64)][:, :, :2]
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    return tri[area > MIN_TRIANGLE_M2]


def outline(meshes, rotation: np.ndarray | None = None, simplify: float = SIMPLIFY_M):
    """The projected outline (shapely Polygon or MultiPolygon, m) of one body's meshes [(vertices, faces)],
    rotated by `rotation` (3, 3) before the projection: the union of all projected triangles."""
    tris = [project_triangles(v, f, rotation) for v, f in meshes]
    tris = np.concatenate(tris) if tris else np.zeros((0, 3, 2))
    if not len(tris):
        return shapely.Polygon()
    u = shapely.union_all(shapely.polygons(tris))
    return u.simplify(simplify) if simplify else u


def split_rotation(r: np.ndarray) -> tuple[float, np.ndarray]:
    """R = Rz(phi) Q with phi the angle of R's x axis in the (x, y) plane: (phi rad, Q (3, 3)). Q is the
    identity for a rotation about z."""
    r = np.asarray(r, float)
    phi = float(np.arctan2(r[1, 0], r[0, 0]))
    c, s = np.cos(phi), np.sin(phi)
    rz_inv = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    return phi, rz_inv @ r


def snap_rotation(q: np.ndarray, step: float) -> tuple[tuple, np.ndarray]:
    """(key, Q') with Q' the rotation near Q whose sin(angle) * axis is a multiple of `step`; (None, Q)
    for an angle over 90 degrees."""
    q = np.asarray(q, float)
    w = 0.5 * np.array([q[2, 1] - q[1, 2], q[0, 2] - q[2, 0], q[1, 0] - q[0, 1]])  # sin(angle) * axis
    if np.trace(q) < 1.0:  # angle over 90 deg: sin(angle) * axis is ambiguous; not snapped
        return None, q
    k = np.round(w / step).astype(int)
    ws = k * step
    s = float(np.linalg.norm(ws))
    if s == 0.0:
        return tuple(k), np.eye(3)
    angle = np.arcsin(min(s, 1.0))
    a = ws / s
    kx = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return tuple(k), np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def _move(geom, phi: float, offset_xy) -> object:
    c, s = np.cos(phi), np.sin(phi)
    rot = np.array([[c, -s], [s, c]])
    off = np.asarray(offset_xy, float)
    return shapely.transform(geom, lambda xy: xy @ rot.T + off)


@dataclass
class Outliner:
    """Sagittal outlines of a model's bodies, cached per residual rotation.

    meshes: body name -> list of (vertices (V, 3) m, faces (F, 3)) in the body frame.
    rotation_step: 0 keeps every outline exact (a new union for every residual rotation Q that is not
    the identity); > 0 snaps Q to the rotation whose sin(angle) * axis lies on a grid of this step
    (rad), so that nearby Qs share one union: an angle error below 0.87 * rotation_step (0.005: under
    1.1 mm at the tip of a 25 cm foot), which makes an animation of a foot turning about the oblique
    ankle axis affordable."""

    meshes: dict
    rotation_step: float = 0.0
    _cache: dict = field(default_factory=dict, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def body(self, name: str, transform: np.ndarray):
        """One body's outline in ground (x, y), m, for its (4, 4) body-to-ground transform."""
        ms = self.meshes.get(name)
        if not ms:
            return shapely.Polygon()
        x = np.asarray(transform, float)
        phi, q = split_rotation(x[:3, :3])
        if np.allclose(q, np.eye(3), atol=1e-9):
            key = (name, "z")
        elif self.rotation_step > 0:
            k, q = snap_rotation(q, self.rotation_step)
            key = None if k is None else (name, k)
        else:
            key = None
        with self._lock:
            local = self._cache.get(key) if key is not None else None
        if local is None:
            local = outline(ms, None if key is not None and key[1] == "z" else q)
            if key is not None:
                with self._lock:
                    self._cache.setdefault(key, local)
        return _move(local, phi, x[:2, 3])

    def at(self, res, frame: int = 0) -> list:
        """[(body, outline)] of every body of `res` that has meshes, at posture `frame`."""
        return [(b, self.body(b, res.body_transforms[frame, bi])) for bi, b in enumerate(res.bodies)
                if self.meshes.get(b)]


def model_meshes(model, bodies) -> dict:
    """body -> [(vertices, faces)] of the core's (full-resolution, scaled) meshes; [] for a body whose
    mesh files cannot be found (drawn without bone, as in the 3D view)."""
    from explorer.errors import ModelError
    from explorer.osim.meshes import body_meshes

    out = {}
    for b in bodies:
        try:
            out[b] = [(m.vertices, m.faces) for m in body_meshes(model, b)]
        except ModelError:
            out[b] = []
    return out


def rings(geom) -> list[tuple[np.ndarray, list[np.ndarray]]]:
    """[(exterior (K, 2), [interior (K', 2), ...])] of a Polygon or MultiPolygon, for drawing: exteriors
    counter-clockwise, holes clockwise (so a non-zero fill leaves the holes empty)."""
    parts = getattr(shapely.orient_polygons(geom), "geoms", [shapely.orient_polygons(geom)])
    return [(np.asarray(p.exterior.coords), [np.asarray(i.coords) for i in p.interiors])
            for p in parts if not p.is_empty and p.geom_type == "Polygon"]
