"""The helix of a wrapped cylinder segment and OpenSim's tangency adjustment, for one segment.

OpenSim lays the wrapped path from tangent point r1 to r2 as a helix (WrapCylinder's
_make_spiral_path). On a path with several wrap objects it then checks, at the helix's first
2 mm sample, that the line from the segment's end meets the helix within 0.1 deg of tangency; if
not it slides the tangent point along the axis (1.5 times towards where the two lines come
closest) and starts again, up to 100 times, and does the same at the other end with the moved
r1 and the old angle. A scalar loop with a data-dependent number of restarts: compiled with numba.
"""

from __future__ import annotations

import math

from explorer.jit import jit
from explorer.paths.wrap.vec import _unit3

TANGENCY_THRESHOLD = math.radians(0.1)  # rad
MAX_ADJUSTMENTS = 100
SPIRAL_STEP = 0.002  # m: the helix's sampling; the adjustment needs at least two samples
_ROUNDOFF = 2e-13  # SimmMacros' ROUNDOFF_ERROR: parallel lines


@jit
def _on_axis(x, y, z, ox, oy, oz):
    """z of the point nearest (x, y, z) on the line through (ox, oy, oz) along the axis."""
    _, _, vz, mag = _unit3(x - ox, y - oy, z - oz)
    return oz + vz * mag


@jit
def _helix(r1, r2, radius, long_way):
    """Angle swept (signed as OpenSim's), axial advance and length of the helix from r1 to r2."""
    f1 = _on_axis(r1[0], r1[1], r1[2], 0.0, 0.0, -1.0)
    f2 = _on_axis(r2[0], r2[1], r2[2], 0.0, 0.0, -1.0)
    ux, uy, uz = r1[0], r1[1], r1[2] - f1
    vx, vy, vz = r2[0], r2[1], r2[2] - f2
    theta = math.atan2(ux * vy - uy * vx, ux * vx + uy * vy + uz * vz)
    if long_way:
        theta = 2.0 * math.pi - theta
    x, y = radius * theta, f2 - f1
    return theta, f2 - f1, math.sqrt(x * x + y * y)


@jit
def _adjust(p, r, w):
    """Nudge tangent point r along the axis when the line p-r and the helix's first chord r-w
    differ in inclination by more than the threshold; True if it moved."""
    _, _, prz, _ = _unit3(r[0] - p[0], r[1] - p[1], r[2] - p[2])
    _, _, rwz, _ = _unit3(w[0] - r[0], w[1] - r[1], w[2] - r[2])
    if not abs(math.acos(prz) - math.acos(rwz)) > TANGENCY_THRESHOLD:
        return False
    pa = (r[0], r[1], _on_axis(p[0], p[1], p[2], r[0], r[1], r[2]))
    wa = (r[0], r[1], _on_axis(w[0], w[1], w[2], r[0], r[1], r[2]))
    # where the line p-w comes closest to the line pa-wa (WrapMath::IntersectLines)
    e1x, e1y, e1z, _ = _unit3(w[0] - p[0], w[1] - p[1], w[2] - p[2])
    e2x, e2y, e2z, _ = _unit3(wa[0] - pa[0], wa[1] - pa[1], wa[2] - pa[2])
    cx, cy, cz = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
    denom = cx * cx + cy * cy + cz * cz
    if abs(denom) <= _ROUNDOFF:
        meet = (math.nan, math.nan, math.nan)
    else:
        dx, dy, dz = pa[0] - p[0], pa[1] - p[1], pa[2] - p[2]
        t = (dx * (e1y * cz - e1z * cy) + dy * (e1z * cx - e1x * cz) + dz * (e1x * cy - e1y * cx)) / denom
        meet = (pa[0] + t * e2x, pa[1] + t * e2y, pa[2] + t * e2z)
    for i in range(3):
        r[i] += 1.5 * (meet[i] - r[i])
    return True


@jit
def spiral(a, b, r1, r2, radius, long_way, adjust):
    """The helix length from r1 to r2 ((3,) arrays, cylinder frame; adjusted in place where
    `adjust`) for the segment ends a, b (3-tuples) on a cylinder of `radius`."""
    sense = -1.0 if long_way else 1.0
    adjustments = 0
    while True:
        theta, axial, length = _helix(r1, r2, radius, long_way)
        segments = max(int(length / SPIRAL_STEP), 1)
        if not adjust or segments < 2 or adjustments >= MAX_ADJUSTMENTS:
            return length
        t = 1.0 / segments
        c, s = math.cos(sense * t * theta), math.sin(sense * t * theta)
        x, y, z = r1[0], r1[1], r1[2]
        moved1 = _adjust(a, r1, (c * x - s * y, s * x + c * y, z + t * axial))
        c, s = math.cos(sense * (1.0 - t) * theta), math.sin(sense * (1.0 - t) * theta)
        x, y, z = r1[0], r1[1], r1[2]  # the moved r1, with the old angle: as OpenSim
        moved2 = _adjust(b, r2, (c * x - s * y, s * x + c * y, z + (1.0 - t) * axial))
        if not (moved1 or moved2):
            return length
        adjustments += 1
