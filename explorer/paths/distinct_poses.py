"""Computing once per distinct pose: over a posture grid each body's pose depends on a few of the
coordinates, and each muscle's path on the coordinates it spans, which take far fewer distinct
values than there are postures. The same numbers as the direct computation, gathered back."""

from __future__ import annotations

import numpy as np

from explorer.jit import jit
from explorer.memo import per_instance
from explorer.osim.model import Muscle
from explorer.paths.kinematics import Poses, Skeleton, _moves, enforce_couplers, forward_kinematics
from explorer.paths.muscles import PathSet, muscle_geometry, path_set


@per_instance
def _pose_groups(sk: Skeleton) -> tuple[tuple[tuple[int, ...], tuple[int, ...]], ...]:
    """Bodies grouped so that each group's poses depend only on its coordinate columns: a body
    joins the group of any body whose chain to ground contains its own (pelvis, femur, ... toes
    all follow the toes' coordinates)."""
    def chain_columns(i):
        cols = set()
        while i >= 0:
            cols |= {sk.coordinate_index(c) for c in sk.joints[i].coordinates}
            i = sk.parent_index[i]
        return frozenset(cols)

    chains = [chain_columns(i) for i in range(len(sk.bodies))]
    tops = [c for c in set(chains) if not any(c < other for other in chains)]
    groups = {c: [] for c in tops}
    for i, c in enumerate(chains):
        groups[next(t for t in tops if c <= t)].append(i)
    return tuple((tuple(sorted(t)), tuple(b)) for t, b in groups.items())


def distinct_rows(q: np.ndarray, cols, codes: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Rows of q (N, C) with distinct values in columns `cols`: the index of the first of each,
    and each row's group (N,). Exact: per-column integer codes combined in mixed radix (np.unique
    with axis=0 is several times slower). `codes` caches each column's codes between calls."""
    codes = {} if codes is None else codes
    key, size = np.zeros(len(q), dtype=np.int64), 1
    for c in cols:
        if c not in codes:
            col = q[:, c]
            if (col == col[0]).all():  # a coordinate at its default throughout: one code
                codes[c] = (1, np.zeros(len(q), dtype=np.int64))
            else:
                values, code = np.unique(col, return_inverse=True)
                codes[c] = (len(values), code.reshape(-1))
        count, code = codes[c]
        if count > 1:
            key = key * count + code
            size = size * count
    if size > 4 * len(q) + 1024:  # sparse keys: sort them
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
        return first, inverse.reshape(-1)
    # Dense keys: the distinct ones in increasing order (np.unique's) by marking, without a sort.
    seen = np.zeros(size, bool)
    seen[key] = True
    rank = np.cumsum(seen) - 1
    inverse = rank[key]
    first = np.empty(rank[-1] + 1, np.int64)
    first[inverse[::-1]] = np.arange(len(q) - 1, -1, -1)  # the last write is each one's first row
    return first, inverse


def forward_kinematics_distinct(sk: Skeleton, q: np.ndarray) -> Poses:
    """`forward_kinematics(sk, q)` (no twists) computed once per distinct value of the coordinates
    each body depends on, then gathered: over a posture grid, hundreds of poses, not thousands.
    The same numbers."""
    q = enforce_couplers(sk, np.asarray(q, dtype=float))
    x = np.empty((q.shape[0], len(sk.bodies), 4, 4))
    codes: dict = {}
    for cols, bodies in _pose_groups(sk):
        first, inverse = distinct_rows(q, cols, codes)
        xu = forward_kinematics(sk, q[first]).transforms
        for b in bodies:
            x[:, b] = np.take(xu[:, b], inverse, axis=0)
    return Poses(x, np.zeros((len(q), 0, 3)), np.zeros((len(q), 0, 3)), _moves(sk, ()))


def spanned_coordinates(sk: Skeleton, muscle: Muscle) -> tuple[int, ...]:
    """Columns of the coordinates that can change this muscle's path: those of the joints between
    its bodies and wrap objects' bodies (below their common ancestor) and those its conditional and
    moving points follow (a coupled coordinate's value follows its independent one's column)."""
    def chain(b):  # joint indices from body b up to ground
        out, i = [], sk.index(b)
        while i >= 0:
            out.append(i)
            i = sk.parent_index[i]
        return out

    chains = [chain(p.body) for p in muscle.points] + [chain(sk.model.wrap_object(w.wrap_object).body) for w in muscle.wraps]
    common = set.intersection(*(set(c) for c in chains))
    joints = {j for c in chains for j in c if j not in common}
    cols = {sk.coordinate_index(c) for j in joints for c in sk.joints[j].coordinates}
    for k in sk.model.constraints:  # a coupled coordinate's value and rate follow its independent one
        if sk.coordinate_index(k.dependent) in cols:
            cols.add(sk.coordinate_index(k.independent))
    for p in muscle.points:
        if p.condition:
            cols.add(sk.coordinate_index(p.condition[0]))
        for c, f in p.moving or ():
            if not f.is_constant:
                cols.add(sk.coordinate_index(c))
    return tuple(sorted(cols))


@per_instance
def _muscle_groups(sk: Skeleton, names: tuple[str, ...]) -> tuple[tuple[tuple[int, ...], tuple[int, ...]], ...]:
    """The muscles (indices into `names`) grouped by the coordinate columns they span."""
    groups: dict[tuple[int, ...], list[int]] = {}
    for i, name in enumerate(names):
        groups.setdefault(spanned_coordinates(sk, sk.model.muscle(name)), []).append(i)
    return tuple((cols, tuple(members)) for cols, members in groups.items())


def lengths_and_moment_arms(sk: Skeleton, ps: PathSet, q: np.ndarray, wrt: tuple[str, ...]):
    """(N, M) lengths and (N, M, K) moment arms, computed once per distinct value of the
    coordinates each muscle spans: over a posture grid most muscles cross one or two joints, so
    this visits hundreds of poses instead of thousands. Same numbers as `muscle_geometry`."""
    q = enforce_couplers(sk, q)
    n, m = q.shape[0], len(ps.muscles)
    lengths = np.empty((n, m, 1))
    arms = np.empty((n, m, len(wrt)))
    codes: dict = {}  # each coordinate column's codes, computed once for every group
    for cols, members in _muscle_groups(sk, tuple(ps.names)):
        first, inverse = distinct_rows(q, cols, codes)
        qu = q[first]
        sub = path_set(sk, [ps.muscles[i].name for i in members])
        g = muscle_geometry(sk, sub, forward_kinematics(sk, qu, wrt), qu, wrt)
        where = np.array(members, np.int64)
        _gather(np.ascontiguousarray(g.lengths[..., None]), inverse, where, lengths)
        _gather(np.ascontiguousarray(g.moment_arms), inverse, where, arms)
    return lengths[..., 0], arms


@jit
def _gather(values, inverse, columns, out):
    """out[n, columns[j]] = values[inverse[n], j] for values (U, J, K), out (N, M, K)."""
    for n in range(inverse.shape[0]):
        u = inverse[n]
        for j in range(columns.shape[0]):
            for k in range(values.shape[2]):
                out[n, columns[j], k] = values[u, j, k]


def spanned_groups(sk: Skeleton, ps: PathSet, q: np.ndarray):
    """[(muscle indices, first row of each distinct posture, each row's distinct posture)]: the
    muscles grouped by the coordinates they span, and the distinct values of those in q; one
    group of all muscles over all rows where grouping would not pay."""
    rows = np.arange(len(q))
    everything = [(list(range(len(ps.muscles))), rows, rows)]
    if len(q) < 64:
        return everything  # too few postures to repeat
    codes: dict = {}
    out = [(list(members), *distinct_rows(q, cols, codes)) for cols, members in _muscle_groups(sk, tuple(ps.names))]
    visits = sum(len(first) * len(members) for members, first, _ in out)
    return everything if visits > 0.5 * len(q) * len(ps.muscles) else out
