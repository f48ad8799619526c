"""Display geometry: bone meshes simplified for software WebGL keep their shape; the marker sphere."""

from __future__ import annotations

import numpy as np

import explorer
from explorer.app.view_geometry import DISPLAY_MIN_FACES, merged_body_meshes, simplify, unit_sphere
from explorer.osim.meshes import body_meshes


def _box(v):
    v = np.asarray(v)
    return v.min(0), v.max(0)


def test_bones_simplified_to_a_tenth_keep_their_extent():
    model = explorer.load_model()
    total_raw = total = 0
    for body in ("pelvis", "femur_r", "torso", "tibia_r", "calcn_r"):
        raw = body_meshes(model, body, notes=[])
        v, f = merged_body_meshes(model, body)
        n_raw = sum(len(m.faces) for m in raw)
        total_raw, total = total_raw + n_raw, total + len(f)
        assert len(f) <= max(len(raw) * DISPLAY_MIN_FACES, 0.12 * n_raw)
        assert f.min() >= 0 and f.max() < len(v) and v.dtype == np.float32 and f.dtype == np.uint32
        lo, hi = _box(np.concatenate([m.vertices for m in raw]))
        slo, shi = _box(v)
        assert np.abs(slo - lo).max() < 0.01 and np.abs(shi - hi).max() < 0.01, body  # within 1 cm
    assert total < 0.2 * total_raw


def test_simplify_leaves_small_meshes_alone_and_reduces_large_ones():
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    s = (np.asarray(m.vertices, np.float32), np.asarray(m.faces, np.uint32))  # 320 faces
    v, f = simplify(*s, keep=0.1, min_faces=400)
    assert v is s[0] and f is s[1]
    v, f = simplify(*s, keep=0.25, min_faces=10)
    assert 60 <= len(f) <= 90
    r = np.linalg.norm(v, axis=1)
    assert 0.9 < r.min() and r.max() < 1.1  # still a unit sphere, not a collapsed blob


def test_marker_sphere_is_light():
    v, f = unit_sphere()
    assert len(f) == 80 and np.allclose(np.linalg.norm(v, axis=1), 1.0, atol=1e-6)


def test_the_com_acceleration_arrow_is_as_long_as_its_share_of_the_limit_and_collapses_when_zero():
    from explorer.app.view_geometry import ARROW_HEAD_M, ARROW_M, arrow_strokes

    com = np.array([0.1, 0.9, 0.05])
    a = arrow_strokes(com, 3.0, 4.0, 10.0)  # |a| = 5, half the limit: half the full length, along (0.6, 0.8)
    assert a.shape == (3, 2, 3) and a.dtype == np.float32
    assert np.allclose(a[0, 0], com) and np.allclose(a[0, 1, :2] - com[:2], 0.5 * ARROW_M * np.array([0.6, 0.8]))
    assert np.allclose(a[:, :, 2], com[2]) and np.allclose(a[1:, 0], a[0, 1])  # the head starts at the tip
    for k in (1, 2):  # each head stroke: back along the shaft by the head size, half of it to one side
        back = a[0, 1, :2] - a[k, 1, :2]
        assert np.isclose(back @ np.array([0.6, 0.8]), ARROW_HEAD_M, atol=1e-6)
        assert np.isclose(abs(back @ np.array([-0.8, 0.6])), 0.5 * ARROW_HEAD_M, atol=1e-6)
    assert np.allclose(np.linalg.norm(arrow_strokes(com, 0.0, 1e9, 1.0)[0, 1] - com), ARROW_M)  # never longer
    for ax, ay in ((0.0, 0.0), (np.nan, 1.0), (np.inf, 0.0)):
        assert np.allclose(arrow_strokes(com, ax, ay, 1.0), com)  # a point inside the COM marker
