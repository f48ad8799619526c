"""Sagittal bone outlines: the union of projected triangles, checked against an independent point test."""

import numpy as np
import pytest
import shapely

import explorer
from explorer.figures import outlines


def prism(poly_xy, depth=0.1):
    """A closed extruded prism over a simple polygon (fan-triangulated caps: `poly_xy` star-shaped about
    its first vertex), as (vertices, faces)."""
    p = np.asarray(poly_xy, float)
    n = len(p)
    v = np.concatenate([np.c_[p, np.zeros(n)], np.c_[p, np.full(n, depth)]])
    caps = [(0, i, i + 1) for i in range(1, n - 1)] + [(n, n + i + 1, n + i) for i in range(1, n - 1)]
    sides = [f for i in range(n) for f in ((i, (i + 1) % n, n + (i + 1) % n), (i, n + (i + 1) % n, n + i))]
    return v, np.array(caps + sides)


L_SHAPE = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]  # area 3, hull 3.5


def test_l_shaped_prism_outline_is_the_l_not_its_hull():
    g = outlines.outline([prism(L_SHAPE)], simplify=0)
    assert g.area == pytest.approx(3.0, abs=1e-9)
    assert g.convex_hull.area == pytest.approx(3.5, abs=1e-9)
    assert g.equals(shapely.Polygon(L_SHAPE).normalize())


def test_prism_seen_edge_on_projects_to_its_side():
    # turned 90 deg about x: the L is seen edge-on, its outline is the 2 x 0.1 rectangle of its depth
    rx = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)
    g = outlines.outline([prism(L_SHAPE, 0.1)], rotation=rx, simplify=0)
    assert g.area == pytest.approx(0.2, abs=1e-9)


@pytest.fixture(scope="module")
def seated():
    model = explorer.load_model()
    res = explorer.evaluate(model, [[0, 0, 90, -90, 0], [-4, -15, 95, -115, -15]], paths=False)
    return res, outlines.Outliner(outlines.model_meshes(model, res.bodies))


def point_in_triangles(points, tris):
    """(P,) bool: inside any of the (F, 3, 2) triangles (barycentric signs), independent of shapely."""
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]

    def cross(o, p, q):
        return (p[None, :, 0] - o[None, :, 0]) * (q[:, None, 1] - o[None, :, 1]) - \
               (p[None, :, 1] - o[None, :, 1]) * (q[:, None, 0] - o[None, :, 0])

    d1, d2, d3 = cross(a, b, points), cross(b, c, points), cross(c, a, points)
    inside = ((d1 >= 0) & (d2 >= 0) & (d3 >= 0)) | ((d1 <= 0) & (d2 <= 0) & (d3 <= 0))
    return inside.any(axis=1)


@pytest.mark.parametrize("body", ["femur_r", "calcn_r", "pelvis"])
def test_outline_matches_the_projected_triangles_point_by_point(seated, body):
    res, ol = seated
    bi = res.bodies.index(body)
    x = res.body_transforms[0, bi]
    g = ol.body(body, x)
    tris = np.concatenate([outlines.project_triangles(v @ x[:3, :3].T + x[:3, 3], f) for v, f in ol.meshes[body]])
    lo, hi = tris.reshape(-1, 2).min(0), tris.reshape(-1, 2).max(0)
    rng = np.random.default_rng(1)
    pts = lo + rng.random((1500, 2)) * (hi - lo)
    truth = point_in_triangles(pts, tris)
    near_edge = shapely.distance(g.boundary, shapely.points(pts)) < 2 * outlines.SIMPLIFY_M
    got = shapely.contains_xy(g, pts[:, 0], pts[:, 1])
    assert truth.sum() > 200 and (~truth).sum() > 100  # both sides sampled
    assert np.array_equal(got[~near_edge], truth[~near_edge])


def test_concave_bones_are_well_below_their_hulls(seated):
    res, ol = seated
    g = dict(ol.at(res, 0))
    ratio = {b: g[b].area / g[b].convex_hull.area for b in ("femur_r", "pelvis", "calcn_r", "torso")}
    # measured 0.48, 0.80, 0.71, 0.60: a convex hull would give 1 for each
    assert ratio["femur_r"] < 0.6
    assert ratio["pelvis"] < 0.88
    assert ratio["calcn_r"] < 0.8
    assert ratio["torso"] < 0.7


def test_about_z_the_cached_outline_moved_in_2d_equals_a_fresh_union(seated):
    res, ol = seated
    for body in ("femur_r", "torso", "tibia_r"):
        bi = res.bodies.index(body)
        x = res.body_transforms[1, bi]
        assert np.allclose(outlines.split_rotation(x[:3, :3])[1], np.eye(3), atol=1e-9)
        moved = ol.body(body, x)
        fresh = outlines.outline([(v @ x[:3, :3].T + x[:3, 3], f) for v, f in ol.meshes[body]])
        assert moved.symmetric_difference(fresh).area < 1e-3 * fresh.area


def test_out_of_plane_foot_snapped_rotation_stays_within_its_bound(seated):
    res, ol = seated
    q_true = np.array([[1, 0, 0], [0, np.cos(0.1), -np.sin(0.1)], [0, np.sin(0.1), np.cos(0.1)]])  # 5.7 deg about x
    key, q = outlines.snap_rotation(q_true, 0.005)
    assert key is not None
    err = np.arccos(np.clip((np.trace(q.T @ q_true) - 1) / 2, -1, 1))
    assert 0 < err < 0.87 * 0.005
    assert np.allclose(q @ q.T, np.eye(3), atol=1e-12)
    x = np.eye(4)
    x[:3, :3] = q_true
    exact = outlines.Outliner(ol.meshes).body("calcn_r", x)
    snapped = outlines.Outliner(ol.meshes, rotation_step=0.005).body("calcn_r", x)
    assert exact.area != snapped.area  # a different rotation was used ...
    assert exact.symmetric_difference(snapped).area < 0.03 * exact.area  # ... within a millimetre or so


def test_rings_give_exterior_and_holes():
    ring = shapely.Polygon([(0, 0), (3, 0), (3, 3), (0, 3)], [[(1, 1), (2, 1), (2, 2), (1, 2)]])
    (ext, holes), = outlines.rings(ring)
    assert len(ext) == 5 and len(holes) == 1
    assert len(outlines.rings(shapely.MultiPolygon([ring, shapely.box(5, 5, 6, 6)]))) == 2
    assert outlines.rings(shapely.Polygon()) == []
