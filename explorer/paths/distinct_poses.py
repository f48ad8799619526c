"""Computing once per distinct pose: over a posture grid each body's pose depends on a few of the
coordinates, and each muscle's path on the coordinates it spans, which take far fewer distinct
values than there are postures. The same numbers as the direct computation, gathered back."""

from __future__ import annotations

from dataclasses import dataclass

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


@dataclass(frozen=True)
class PosePool:
    """Body poses kept once per distinct pose: body b's transform (body to ground) at posture n is
    pool[rows[n, b]]. Over a posture grid the pool holds hundreds of transforms, not N x B."""

    pool: np.ndarray  # (K, 4, 4)
    rows: np.ndarray  # (N, B) int64

    @staticmethod
    def of(transforms: np.ndarray) -> PosePool:
        """Every transform of an (N, B, 4, 4) array its own entry."""
        n, b = transforms.shape[:2]
        return PosePool(transforms.reshape(n * b, 4, 4), np.arange(n * b, dtype=np.int64).reshape(n, b))

    def transforms(self) -> np.ndarray:
        """(N, B, 4, 4) gathered: a new array."""
        return np.take(self.pool, self.rows, axis=0)


def pose_pool(sk: Skeleton, q: np.ndarray, codes: dict | None = None) -> PosePool:
    """`forward_kinematics(sk, q)`'s transforms computed once per distinct value of the coordinates
    each body depends on (over a posture grid, hundreds of poses, not thousands), kept as a pool.
    `codes`: distinct_rows' per-column codes of this q, shared with another call."""
    q = enforce_couplers(sk, np.asarray(q, dtype=float))
    rows = np.empty((q.shape[0], len(sk.bodies)), np.int64)
    pools, size, codes = [], 0, {} if codes is None else codes
    for cols, bodies in _pose_groups(sk):
        first, inverse = distinct_rows(q, cols, codes)
        xu = forward_kinematics(sk, q[first]).transforms  # (U, B, 4, 4)
        for b in bodies:
            pools.append(xu[:, b])
            rows[:, b] = size + inverse
            size += len(first)
    return PosePool(np.concatenate(pools), rows)


def forward_kinematics_distinct(sk: Skeleton, q: np.ndarray) -> Poses:
    """`forward_kinematics(sk, q)` (no twists) from `pose_pool`, gathered: the same numbers."""
    x = pose_pool(sk, q).transforms()
    return Poses(x, np.zeros((len(x), 0, 3)), np.zeros((len(x), 0, 3)), _moves(sk, ()))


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


def lengths_and_moment_arms(sk: Skeleton, ps: PathSet, q: np.ndarray, wrt: tuple[str, ...],
                            codes: dict | None = None):
    """(N, M) lengths and (N, M, K) moment arms, computed once per distinct value of the
    coordinates each muscle spans: over a posture grid most muscles cross one or two joints, so
    this visits hundreds of poses instead of thousands. Same numbers as `muscle_geometry`.
    `codes`: distinct_rows' per-column codes of this q, shared with another call (pose_pool)."""
    q = enforce_couplers(sk, q)
    n, m, k = q.shape[0], len(ps.muscles), len(wrt)
    codes = {} if codes is None else codes  # each coordinate column's codes, computed once for every group
    groups = _muscle_groups(sk, tuple(ps.names))
    blocks, inverses = [], np.empty((len(groups), n), np.int64)
    group, slot, offset = np.empty(m, np.int64), np.empty(m, np.int64), np.zeros(len(groups), np.int64)
    for g, (cols, members) in enumerate(groups):
        first, inverses[g] = distinct_rows(q, cols, codes)
        qu = q[first]
        geom = muscle_geometry(sk, path_set(sk, [ps.muscles[i].name for i in members]),
                               forward_kinematics(sk, qu, wrt), qu, wrt)
        blocks.append(np.concatenate([geom.lengths[..., None], geom.moment_arms], axis=2).reshape(-1))  # (U, J, 1 + K)
        group[list(members)], slot[list(members)] = g, np.arange(len(members))
        if g + 1 < len(groups):
            offset[g + 1] = offset[g] + blocks[-1].size
    sizes = np.array([len(members) for _, members in groups], np.int64)
    lengths, arms = np.empty((n, m)), np.empty((n, m, k))
    _gather(np.concatenate(blocks), offset, sizes, inverses, group, slot, lengths, arms)
    return lengths, arms


@jit
def _gather(values, offset, size, inverse, group, slot, lengths, arms):
    """Muscle i of group g = group[i] (its slot[i]-th of size[g]) at posture n: its length and moment arms are
    the K + 1 values from values[offset[g] + (inverse[g, n] * size[g] + slot[i]) * (K + 1)]."""
    width = arms.shape[2] + 1
    for n in range(lengths.shape[0]):
        for i in range(lengths.shape[1]):
            g = group[i]
            base = offset[g] + (inverse[g, n] * size[g] + slot[i]) * width
            lengths[n, i] = values[base]
            for j in range(width - 1):
                arms[n, i, j] = values[base + 1 + j]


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
