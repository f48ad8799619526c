"""explorer.evaluate: path points only when drawn, the batch iterator, the posture bounds."""

import itertools

import numpy as np
import pytest

import explorer
from explorer.dynamics import evaluation, grid, posture
from explorer.dynamics import sagittal_model as sagittal
from explorer.dynamics.evaluation import GROUPED_FROM
from explorer.figures import muscle_paths
from explorer.paths import kinematics, muscles
from tests.support import random_postures


def _direct_paths(model, res):
    """Path points the long way: forward kinematics and muscle geometry at the result's coordinates."""
    sk = kinematics.skeleton(model, sagittal.sagittal_model(model).bodies)
    ps = muscles.path_set(sk, res.muscles)
    geom = muscles.muscle_geometry(sk, ps, kinematics.forward_kinematics(sk, res.coordinates), res.coordinates, ())
    return geom.points, geom.active


@pytest.mark.parametrize("n", [3, GROUPED_FROM + 500])
def test_path_points_on_first_access(gait2354, n):
    res = explorer.evaluate(gait2354, random_postures(n, seed=n, wide=True))
    if n >= GROUPED_FROM:
        assert "_path_geometry" not in res.__dict__  # a large batch computes no path points
    points, active = _direct_paths(gait2354, res)
    assert muscle_paths.path_points(res).shape == points.shape and np.array_equal(muscle_paths.path_active(res), active)
    assert np.abs(muscle_paths.path_points(res) - points).max() < 1e-12
    assert muscle_paths.path_points(res) is muscle_paths.path_points(res)  # computed once
    m = res.muscles.index("rect_fem_r")
    sl = slice(res.path_start[m], res.path_start[m + 1])
    for i in range(n):
        assert np.array_equal(muscle_paths.muscle_path(res, i, "rect_fem_r"), muscle_paths.path_points(res)[i, sl][active[i, sl]])


def test_paths_argument_still_accepted(gait2354):
    a = explorer.evaluate(gait2354, [explorer.INITIAL_POSTURE], paths=False)
    b = explorer.evaluate(gait2354, [explorer.INITIAL_POSTURE])
    assert np.array_equal(a.support, b.support)
    assert np.abs(muscle_paths.path_points(a) - muscle_paths.path_points(b)).max() < 1e-12


def test_evaluate_batches_equals_evaluate(gait2354):
    postures = explorer.momentum_transfer_grid()
    whole = explorer.evaluate(gait2354, postures, welded_foot=True)
    parts = list(explorer.evaluate_batches(gait2354, postures, chunk=2000, welded_foot=True))
    assert [len(r.postures) for r in parts] == [2000] * 4 + [1025]
    assert all(r.options.welded_foot for r in parts)
    for name in ("support", "progression", "moment_arms", "mass_matrix", "com"):
        joined = np.concatenate([getattr(r, name) for r in parts])
        assert np.abs(joined - getattr(whole, name)).max() < 1e-14, name


def test_evaluate_batches_takes_an_iterable_of_blocks(gait2354):
    blocks = grid.grid_chunks(5.0, chunk=3000)
    results = explorer.evaluate_batches(gait2354, blocks, chunk=1000)
    sizes = [len(r.postures) for r in results]
    assert sum(sizes) == 9025 and max(sizes) == 1000


def test_evaluate_batches_is_lazy(gait2354):
    def blocks():
        yield np.array([[-20, 90, -110, -15]] * 5, float)
        raise AssertionError("read past the first block")

    first = list(itertools.islice(explorer.evaluate_batches(gait2354, blocks(), chunk=2), 3))
    assert [len(r.postures) for r in first] == [2, 2, 1]


@pytest.mark.parametrize("chunk", [0, -5, 2.5, True])
def test_evaluate_batches_bad_chunk(gait2354, chunk):
    with pytest.raises(explorer.InputError, match="chunk"):
        next(explorer.evaluate_batches(gait2354, [[0, 90, -90, 0]], chunk=chunk))


def test_angle_bounds():
    assert posture.as_postures([[720, -720, 0, 0]]).shape == (1, 5)
    with pytest.raises(explorer.InputError, match="row 1 theta2 is 720.5 deg, beyond"):
        posture.as_postures([[0, 0, 0, 0], [0, 720.5, 0, 0]])
    with pytest.raises(explorer.InputError, match="theta1 is 1e\\+308"):
        posture.as_postures([[1e308, 1e308, -90, 0]])  # finite, but their sum overflows: refused at the edge


def test_solve_spd_agrees_with_lapack_and_refuses_what_is_not_positive_definite(gait2354):
    """The compiled elimination gives LAPACK's solution, for one posture and for many, and
    refuses a matrix that is not positive definite (or not finite)."""
    from explorer.dynamics import potentials

    res = explorer.evaluate(gait2354, explorer.momentum_transfer_grid()[:200])
    a, b = res.mass_matrix, res.generalized_forces
    many = potentials.solve_spd(a, b)
    lapack = np.linalg.solve(a, b)
    assert np.abs(many - lapack).max() < 1e-10 * np.abs(lapack).max()
    assert np.abs(potentials.solve_spd(a[7:8], b[7:8]) - lapack[7:8]).max() < 1e-10 * np.abs(lapack).max()
    assert np.abs(np.einsum("nij,njm->nim", a, many) - b).max() < 1e-12
    bad = a.copy()
    bad[:, 0, 0] = -1.0
    nan = a.copy()
    nan[5, 1, 1] = np.nan
    for n, m in ((1, bad), (3, bad), (200, bad), (200, nan)):
        with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
            potentials.solve_spd(m[:n], b[:n])


def test_drawn_paths_of_a_wrapping_model_carry_the_tangent_points():
    """LaiUhlrich2022 wraps: the drawn path adds points, and every added point lies on the surface
    of one of that muscle's wrap cylinders (distance to its axis = its radius). An unwrapped
    model draws exactly its path points."""
    from explorer.paths.kinematics import xyz_body_fixed

    lai = explorer.load_model("LaiUhlrich2022")
    res = explorer.evaluate(lai, [[0.0, 100.0, -100.0, 0.0], [0.0, 40.0, -20.0, 5.0]])
    added = 0
    for i in range(2):
        for name in res.muscles:
            drawn, via = muscle_paths.drawn_path(res, i, name), muscle_paths.muscle_path(res, i, name)
            wraps = [lai.wrap_object(w.wrap_object) for w in lai.muscle(name).wraps]
            for p in drawn:
                if np.linalg.norm(via - p, axis=1).min() < 1e-12:
                    continue
                distances = []
                for w in wraps:
                    x = res.body_transforms[i, res.bodies.index(w.body)]
                    r = x[:3, :3] @ xyz_body_fixed(w.rotation)
                    d = p - (x[:3, :3] @ w.translation + x[:3, 3])
                    distances.append(abs(np.linalg.norm(d - (d @ r[:, 2]) * r[:, 2]) - w.radius))
                assert distances and min(distances) < 1e-9, (name, p)
                added += 1
    assert added >= 20
    g = explorer.evaluate(explorer.load_model("gait2354"), [[0.0, 100.0, -100.0, 0.0]])
    points, start = muscle_paths.drawn_paths(g)
    assert np.array_equal(points, muscle_paths.path_points(g)) and np.array_equal(start, g.path_start)


def _same_result(a, b, tol):
    """Every field of two Results equal: arrays within tol (NaN where the other has NaN), the rest equal."""
    import dataclasses

    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name in ("planar", "body_poses", "compiled"):
            continue  # compared through what they give below (the compiled model is the same object)
        if isinstance(x, np.ndarray):
            assert x.shape == y.shape and np.allclose(x, y, atol=tol, rtol=0, equal_nan=True), f.name
        elif f.name == "placed_paths":
            assert (x is None) == (y is None), f.name
            for u, v in zip(x or (), y or ()):
                assert (u is None and v is None) or np.allclose(u, v, atol=tol, rtol=0, equal_nan=True), f.name
        else:
            assert x == y, f.name
    assert a.compiled is b.compiled
    for f in dataclasses.fields(a.planar):
        x, y = getattr(a.planar, f.name), getattr(b.planar, f.name)
        assert np.allclose(x, y, atol=tol, rtol=0) if isinstance(x, np.ndarray) else x == y, f.name
    assert np.allclose(a.body_transforms, b.body_transforms, atol=tol, rtol=0)
    assert np.allclose(a.path_points, b.path_points, atol=tol, rtol=0, equal_nan=True)


@pytest.mark.parametrize("name", ["gait2354", "LaiUhlrich2022"])
def test_take_gives_each_posture_what_its_own_evaluation_gives(name):
    """Postures evaluated together, then taken one by one (the server's shared update), equal each posture
    evaluated alone: every field, the body transforms and the drawn paths (LaiUhlrich2022's wrap too)."""
    model = explorer.compiled_model(explorer.load_model(name))
    p = random_postures(6, seed=3, wide=True)
    p[:, 0] = [-5, 0, 3, 0, 0, 8]  # theta0 too
    together = explorer.evaluate(model, p)
    for i in range(len(p)):
        alone = explorer.evaluate(model, p[i:i + 1])
        _same_result(evaluation.take(together, slice(i, i + 1)), alone, 1e-12)
        _same_result(evaluation.take(together, [i]), alone, 1e-12)
    both = evaluation.take(together, [4, 1])
    _same_result(both, explorer.evaluate(model, p[[4, 1]]), 1e-12)


def test_take_knows_every_per_posture_field(gait2354):
    """A Result field with one row per posture that `take` does not slice would hand a tab the whole batch's rows:
    every array field whose first axis follows N is listed (checked at two N, so a model-sized axis is not)."""
    import dataclasses

    def per_posture(cls, a, b):
        return {f.name for f in dataclasses.fields(cls) if isinstance(getattr(a, f.name), np.ndarray)
                and getattr(a, f.name).shape[:1] != getattr(b, f.name).shape[:1]}

    a, b = explorer.evaluate(gait2354, random_postures(3)), explorer.evaluate(gait2354, random_postures(5))
    assert per_posture(explorer.Result, a, b) == set(evaluation.PER_POSTURE)
    assert per_posture(type(a.planar), a.planar, b.planar) == set(evaluation.PLANAR_PER_POSTURE)
