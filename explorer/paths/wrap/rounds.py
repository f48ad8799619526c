"""OpenSim's wrap rounds over one muscle path (GeometryPath::applyWrapObjects), compiled, row by row.

The algorithm is described in explorer/wrapping.py; this is its loop, one (posture, muscle) row at
a time in numba: each row's path lives in S = P + 2W slots (its points, then two per wrap), a
slot's place in the path being an ordering key. Per row: up to 8 rounds; per round each wrap
object in turn; per wrap every candidate segment in path order through `cylinder.wrap_cylinder`.
Compiled once per install, cached in the user's cache folder (explorer.jit.CACHE_DIR); an edit of
any file holding a compiled loop clears that cache (explorer.jit._refresh).
"""

from __future__ import annotations

import numpy as np

from explorer.jit import jit
from explorer.paths.wrap.cylinder import INSIDE_RADIUS, MANDATORY_WRAP, NO_WRAP, WRAPPED, wrap_cylinder
from explorer.paths.wrap.vec import _distance

MAX_ROUNDS = 8  # OpenSim's iterations over two or more wrap objects
CONVERGED = 0.0005  # m: the length change that stops them


@jit
def _sort_valid(valid, key, order, place):
    """Valid slots by key (stable), then the invalid ones in slot order; `place` its inverse.
    Returns the number of valid slots."""
    s = len(key)
    nv = 0
    for i in range(s):
        if valid[i]:
            j = nv
            while j > 0 and key[order[j - 1]] > key[i]:
                order[j] = order[j - 1]
                j -= 1
            order[j] = i
            nv += 1
    k = nv
    for i in range(s):
        if not valid[i]:
            order[k] = i
            k += 1
    for i in range(s):
        place[order[i]] = i
    return nv


@jit
def _length(pts, valid, key, arc, obj, order, place):
    """The path's length over `pts` (chords, helices on arcs) and the helices' length beyond chords."""
    nv = _sort_valid(valid, key, order, place)
    total, extra = 0.0, 0.0
    for k in range(nv - 1):
        i, j = order[k], order[k + 1]
        d0, d1, d2 = pts[j, 0] - pts[i, 0], pts[j, 1] - pts[i, 1], pts[j, 2] - pts[i, 2]
        chord = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        if obj[j] >= 0 and obj[j] == obj[i]:
            total += arc[j]
            extra += arc[j] - chord
        else:
            total += chord
    return total, extra


@jit
def _to_frame(fr, fo, g):
    d = (g[0] - fo[0], g[1] - fo[1], g[2] - fo[2])
    return (fr[0, 0] * d[0] + fr[1, 0] * d[1] + fr[2, 0] * d[2],
            fr[0, 1] * d[0] + fr[1, 1] * d[1] + fr[2, 1] * d[2],
            fr[0, 2] * d[0] + fr[1, 2] * d[1] + fr[2, 2] * d[2])


@jit
def _from_frame(fr, fo, r, out):
    for i in range(3):
        out[i] = fr[i, 0] * r[0] + fr[i, 1] * r[1] + fr[i, 2] * r[2] + fo[i]


@jit
def _step(e, ws, p_max, lo, hi, radius, length, axis, sign, adjust, fr, fo,
          pos, seen, cached, valid, key, arc, obj, order, place, r1, r2, g1, g2, best1, best2):
    """Apply wrap entry e (its slots ws, ws + 1) to the row's current path; the WrapAction code of
    the last segment tried (OpenSim keeps it)."""
    valid[ws] = valid[ws + 1] = False
    _sort_valid(valid, key, order, place)
    first, last = -1, -1
    for j in range(p_max):
        if valid[j] and lo <= j <= hi:
            if first < 0:
                first = j
            last = j
    if first < 0:
        return NO_WRAP
    result, best, best_len, best_k, any_nan = NO_WRAP, np.inf, 0.0, -1, False
    for k in range(place[first], place[last]):
        s1, s2 = order[k], order[k + 1]
        if obj[s1] >= 0 and obj[s1] == obj[s2]:
            continue  # the arc of another wrap
        a = _to_frame(fr, fo, pos[s1])
        b = _to_frame(fr, fo, pos[s2])
        code, arc_len = wrap_cylinder(a, b, radius, length, axis, sign, adjust, r1, r2)
        result = code
        _from_frame(fr, fo, r1, g1)
        _from_frame(fr, fo, r2, g2)
        if code == MANDATORY_WRAP:  # must wrap here; OpenSim stops trying
            best1[:] = g1
            best2[:] = g2
            best_len, best_k, any_nan = arc_len, k, False
            break
        if code == WRAPPED:  # its length change, from the ends as OpenSim cached them
            for s in (s1, s2):
                if not cached[s]:
                    seen[s] = pos[s]
                    cached[s] = True
            cost = _distance(seen[s1], g1) + arc_len + _distance(seen[s2], g2) - _distance(seen[s1], seen[s2])
            if np.isnan(cost):
                any_nan = True
            elif cost < best:
                best1[:] = g1
                best2[:] = g2
                best, best_len, best_k = cost, arc_len, k
    if best_k >= 0 and not any_nan:
        k1, k2 = key[order[best_k]], key[order[best_k + 1]]
        pos[ws] = best1
        pos[ws + 1] = best2
        key[ws], key[ws + 1] = k1 + (k2 - k1) / 3.0, k1 + 2.0 * (k2 - k1) / 3.0
        valid[ws] = valid[ws + 1] = True
        arc[ws + 1] = best_len
    return result


@jit
def wrap_rows(pts, active, transforms, path_body, points, real, count, entry, body, rotation, translation,
              radius, length, axis, sign, obj, lo, hi, muscles,
              out_pts, out_seen, out_body, out_src, offset, extra, wrapped):
    """Every (posture, muscle) row of one WrapPlan: the path with its wraps applied, written into
    the pool arrays out_* (N, pool, ...) at `offset` + row * S (sorted slots, trailing ones repeating
    the last point), the helices' length beyond their chords added to extra[:, muscle], and which
    wrap entries are on the path into wrapped (N, Mw, W)."""
    n, mw, p_max, w_max = pts.shape[0], points.shape[0], points.shape[1], entry.shape[1]
    s = p_max + 2 * w_max
    pos, seen = np.zeros((s, 3)), np.zeros((s, 3))
    cached, valid = np.zeros(s, np.bool_), np.zeros(s, np.bool_)
    key, arc = np.zeros(s), np.zeros(s)
    slot_obj, order, place = np.full(s, -1), np.zeros(s, np.int64), np.zeros(s, np.int64)
    frames_r, frames_o = np.zeros((w_max, 3, 3)), np.zeros((w_max, 3))
    r1, r2, g1, g2, b1, b2 = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    order_w = np.zeros(w_max, np.int64)
    results = np.zeros(w_max, np.int64)
    for p in range(n):
        for m in range(mw):
            nw = count[m]
            multi = nw > 1
            for i in range(s):
                key[i], arc[i], slot_obj[i] = float(i), 0.0, -1
                cached[i] = i < p_max
                if i < p_max:
                    pos[i] = pts[p, points[m, i]]
                    valid[i] = active[p, points[m, i]] and real[m, i]
                else:
                    pos[i] = 0.0
                    valid[i] = False
                seen[i] = pos[i]
            for w in range(w_max):
                order_w[w] = w
                e = entry[m, w]
                if e >= 0:
                    slot_obj[p_max + 2 * w] = slot_obj[p_max + 2 * w + 1] = obj[e]
                    x = transforms[p, body[e]]
                    for i in range(3):
                        for j in range(3):
                            frames_r[w, i, j] = x[i, 0] * rotation[e, 0, j] + x[i, 1] * rotation[e, 1, j] + x[i, 2] * rotation[e, 2, j]
                        frames_o[w, i] = (x[i, 0] * translation[e, 0] + x[i, 1] * translation[e, 1]
                                          + x[i, 2] * translation[e, 2]) + x[i, 3]
            previous = np.inf
            for kk in range(MAX_ROUNDS):
                results[:] = NO_WRAP
                for i in range(nw):
                    w = order_w[i]
                    e = entry[m, w]
                    results[i] = _step(e, p_max + 2 * w, p_max, lo[e], hi[e], radius[e], length[e], axis[e], sign[e],
                                       multi, frames_r[w], frames_o[w], pos, seen, cached, valid, key, arc,
                                       slot_obj, order, place, r1, r2, g1, g2, b1, b2)
                for i in range(s):  # the round's length asks for every point on the path
                    if valid[i] and not cached[i]:
                        seen[i] = pos[i]
                    cached[i] = cached[i] or valid[i]
                total, _ = _length(seen, valid, key, arc, slot_obj, order, place)
                done = (np.abs(total - previous) < CONVERGED) or not multi
                previous = total
                if kk == 0 and w_max > 1 and not done and results[0] == NO_WRAP and results[1] == INSIDE_RADIUS:
                    order_w[0], order_w[1] = 1, 0
                    valid[p_max] = valid[p_max + 1] = False
                if done:
                    break
            _, beyond = _length(seen, valid, key, arc, slot_obj, order, place)
            nv = 0
            for i in range(s):
                nv += valid[i]
            extra[p, muscles[m]] += beyond
            base = offset + m * s
            for i in range(s):
                slot = order[min(i, nv - 1)] if nv > 0 else order[s - 1]
                out_pts[p, base + i] = pos[slot]
                out_seen[p, base + i] = seen[slot]
                if slot < p_max:
                    out_src[p, base + i] = points[m, slot]
                    out_body[p, base + i] = path_body[points[m, slot]]
                else:
                    out_src[p, base + i] = -1
                    out_body[p, base + i] = body[entry[m, (slot - p_max) // 2]]
            for w in range(w_max):
                wrapped[p, m, w] = valid[p_max + 2 * w]
