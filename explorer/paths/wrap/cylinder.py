"""A path segment wrapped over a WrapCylinder, as OpenSim 4.6 computes it, one segment at a time.

Everything is in the cylinder's own frame: its axis is the z axis, its `length` is centred on z = 0.
Given the two ends a, b of a straight segment, OpenSim (WrapCylinder::wrapLine) decides whether the
segment wraps, finds two tangent points r1, r2 by a chain of geometric constructions (tangent
candidates from each end, a choice by quadrant, an apex on the surface, a slide along the axis to
the plane through a, b and the apex), then lays a helix from r1 to r2 whose length is the wrapped
arc. With more than one wrap object on a path it also nudges r1, r2 until the lines a-r1 and r2-b
meet the helix within 0.1 deg of tangency (explorer/spiral.py). These constructions are approximate: the lines are not
exactly tangent, which is why OpenSim's moment arm (the unit tension held at r1, r2) differs from
-dl/dq. We reproduce the constructions, not an exact geodesic, because OpenSim's numbers are the
reference. Scalar code on 3-tuples, compiled with numba (explorer/wrap_rounds.py calls it per
segment); NaN flows as in OpenSim (numpy's error model).
"""

from __future__ import annotations

import numpy as np

from explorer.jit import jit
from explorer.paths.wrap.spiral import spiral
from explorer.paths.wrap.vec import _add, _cross, _dot, _scale, _sub, _unit

# WrapObject::WrapAction
NO_WRAP, INSIDE_RADIUS, WRAPPED, MANDATORY_WRAP = 0, 1, 2, 3

_LINE_EPSILON = 1e-5
_ROUNDOFF = 2e-13
_Z = (0.0, 0.0, 1.0)


@jit
def _closest_on_line(p, origin, direction):
    """The point of the line through `origin` along `direction` nearest to p."""
    v, mag = _unit(_sub(p, origin))
    d, _ = _unit(direction)
    return _add(origin, _scale(_dot(v, d) * mag, d))


@jit
def _closest_on_axis(p):
    return _closest_on_line(p, (0.0, 0.0, -1.0), _Z)


@jit
def _intersect_lines(p1, p2, p3, p4):
    """Closest points of the lines p1-p2 and p3-p4: (on the first, its parameter s along p1-p2 in
    units of |p2 - p1|, on the second). NaN for parallel lines."""
    v1, mag1 = _unit(_sub(p2, p1))
    v2, _ = _unit(_sub(p4, p3))
    c = _cross(v1, v2)
    denom = _dot(c, c)
    if np.abs(denom) <= _ROUNDOFF:
        denom = np.nan
    d = _sub(p3, p1)
    t = _dot(d, _cross(v1, c)) / denom
    s = _dot(d, _cross(v2, c)) / denom
    return _add(p1, _scale(s, v1)), s / mag1, _add(p3, _scale(t, v2))


@jit
def _side(x):
    """OpenSim's DSIGN: +1 for x >= 0, else -1."""
    return 1 if x >= 0.0 else -1


@jit
def _tangent_candidates(p, radius):
    """The two tangent points of the lines from p to the cylinder, in the plane through p normal to
    the axis; and p's foot on the axis and its distance from it."""
    foot = _closest_on_axis(p)
    out, dist = _unit(_sub(p, foot))
    along = radius * (radius / dist)  # NaN for an end inside: refused before use
    across = _scale(np.sqrt(radius * radius - along * along), _cross(_Z, out))
    mid = _add(foot, _scale(along, out))
    return _add(mid, across), _sub(mid, across), foot, dist


@jit
def _angle(u, v):
    return np.arccos(_dot(u, v) / (np.sqrt(_dot(u, u)) * np.sqrt(_dot(v, v))))


@jit
def _choose_constrained(sign, axis, r1a, r1b, r2a, r2b, alpha, beta):
    """The quadrant rule: which pair of candidates lies on the active side, and whether the wrap
    goes round the far side."""
    a_on, b_on = _side(r1a[axis]) == sign, _side(r1b[axis]) == sign
    c_on, d_on = _side(r2a[axis]) == sign, _side(r2b[axis]) == sign
    ab = alpha > beta  # False for NaN, as in C++
    # Pair "b-a" is (r1b, r2a) with far side = not ab; pair "a-b" is (r1a, r2b) with far side = ab.
    if a_on and b_on:
        use_ba = c_on
    elif a_on:
        use_ba = False
    elif b_on:
        use_ba = True
    elif c_on:
        use_ba = True
    elif d_on:
        use_ba = False
    else:
        use_ba = not ab
    far = (not ab) if use_ba else ab
    if not (a_on or b_on or c_on or d_on):
        far = True
    if use_ba:
        return r1b, r2a, far
    return r1a, r2b, far


@jit
def _choose_free(foot1, foot2, r1a, r1b, r2a, r2b):
    """No quadrant: the pair of candidates whose radial directions agree most."""
    ua, ub = _unit(_sub(r1a, foot1))[0], _unit(_sub(r1b, foot1))[0]
    va, vb = _unit(_sub(r2a, foot2))[0], _unit(_sub(r2b, foot2))[0]
    d1, d2, d3, d4 = _dot(ua, va), _dot(ua, vb), _dot(ub, va), _dot(ub, vb)
    first_a = (d1 > d2) and (d1 > d3) and (d1 > d4)
    second = not first_a and (d2 > d3) and (d2 > d4)
    third = not first_a and not second and (d3 > d4)
    return (r1a if first_a or second else r1b), (r2a if first_a or third else r2b)


@jit
def _slide(r, own, other, plane, offset):
    lo, hi = _sub(r, (0.0, 0.0, 10.0)), _add(r, (0.0, 0.0, 10.0))
    seg = _sub(hi, lo)
    along = _dot(seg, plane)
    s = (-offset - _dot(plane, lo)) / along
    hit = (np.abs(along) >= _LINE_EPSILON) and (s >= -_LINE_EPSILON) and (s <= 1.0 + _LINE_EPSILON)
    moved = _add(lo, _scale(s if hit else 0.0, seg))
    # OpenSim passes the other foot as the line's *direction* here; it is along the axis.
    on_axis = _closest_on_line(moved, own, other)
    d1, d2 = _sub(on_axis, other), _sub(own, other)
    return moved if hit and _dot(d1, d1) < _dot(d2, d2) else r


@jit
def _slide_to_plane(a, b, r1, r2, foot1, foot2, dist1, dist2, radius, far):
    """Slide r1, r2 along the axis onto the plane through a, b and the apex of the wrap."""
    t = dist1 / (dist1 + dist2)
    mid = _add(a, _scale(t, _sub(b, a)))
    axis_point = _closest_on_axis(mid)
    n, _ = _unit(_cross(_unit(_sub(a, axis_point))[0], _unit(_sub(b, axis_point))[0]))
    apex1 = _add(axis_point, _scale(radius, _unit(_cross(_Z, n))[0]))
    apex2 = _add(axis_point, _scale(radius, _unit(_cross(n, _Z))[0]))
    m1, m2 = _sub(mid, apex1), _sub(mid, apex2)
    apex = apex1 if (_dot(m1, m1) < _dot(m2, m2)) != far else apex2
    plane, _ = _unit(_cross(_unit(_sub(a, apex))[0], _unit(_sub(b, apex))[0]))
    offset = -_dot(a, plane)
    return _slide(r1, foot1, foot2, plane, offset), _slide(r2, foot2, foot1, plane, offset)


@jit
def wrap_cylinder(a, b, radius, length, axis, sign, adjust, r1_out, r2_out):
    """Wrap the segment a-b (3-tuples, cylinder frame) over a cylinder of `radius` and `length`
    (m), quadrant `axis` (0, 1, 2) and `sign` (+1, -1, or 0 for all sides); `adjust` for paths with
    several wrap objects. Returns the WrapAction code and the wrapped arc length (m), the tangent
    points in r1_out, r2_out ((3,) arrays); meaningful where the code is WRAPPED or MANDATORY_WRAP."""
    r2_sq = radius * radius
    code = WRAPPED
    inside = (a[0] ** 2 + a[1] ** 2 < r2_sq) or (b[0] ** 2 + b[1] ** 2 < r2_sq)
    half = 0.5 * length
    near_seg, t_seg, near_axis = _intersect_lines(a, b, (0.0, 0.0, -half), (0.0, 0.0, half))
    gap = _sub(near_seg, near_axis)
    crosses = (_dot(gap, gap) < r2_sq) and (t_seg > 0.0) and (t_seg < 1.0)
    free = sign == 0
    r1a, r1b, foot1, dist1 = _tangent_candidates(a, radius)
    r2a, r2b, foot2, dist2 = _tangent_candidates(b, radius)
    if free:
        code = MANDATORY_WRAP if crosses else NO_WRAP
        r1, r2 = _choose_free(foot1, foot2, r1a, r1b, r2a, r2b)
        far = False
        long_way = False
    else:
        s1, s2 = _side(a[axis]), _side(b[axis])
        if s1 == sign or s2 == sign:
            if crosses:
                code = MANDATORY_WRAP
            elif s1 != s2 and _side(near_seg[axis]) != sign:
                code = WRAPPED
            else:
                code = NO_WRAP
        alpha, beta = _angle(_sub(r1a, foot1), _sub(r2b, foot2)), _angle(_sub(r1b, foot1), _sub(r2a, foot2))
        r1, r2, far = _choose_constrained(sign, axis, r1a, r1b, r2a, r2b, alpha, beta)
        long_way = _dot(_add(_sub(r1, foot1), _sub(r2, foot2)), _add(_sub(r1, a), _sub(r2, b))) < 0.0
    r1, r2 = _slide_to_plane(a, b, r1, r2, foot1, foot2, dist1, dist2, radius, far)
    beyond = ((r1[2] < -half) or (r1[2] > half)) and ((r2[2] < -half) or (r2[2] > half))
    if inside:
        code = INSIDE_RADIUS
    elif beyond and code >= WRAPPED:
        code = NO_WRAP
    for i in range(3):
        r1_out[i], r2_out[i] = r1[i], r2[i]
    if code < WRAPPED:
        return code, 0.0
    return code, spiral(a, b, r1_out, r2_out, radius, long_way, adjust)
