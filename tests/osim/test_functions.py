"""explorer.osim.functions.GCVSpline: as OpenSim 4.6 evaluates a GCVSpline read from a file (the
committed reference, tests/reference/functions_opensim.npz, and live OpenSim where it imports), and
the natural spline it is, independently of both."""

from math import factorial

import numpy as np
import pytest

from explorer.errors import ModelError
from explorer.osim import functions as fn
from tests.support import REFERENCE, opensim_or_skip

TOL = 1e-11  # measured: 5e-13 at worst (half order 4, 17 knots), ~1e-15 for cubic and quintic


@pytest.fixture(scope="module")
def ref():
    return np.load(REFERENCE / "functions_opensim.npz")


def _cases(ref):
    for i, m in enumerate(ref["half_order"]):
        yield int(m), ref[f"x_{i}"], ref[f"y_{i}"], ref[f"t_{i}"], ref[f"value_{i}"], ref[f"slope_{i}"]


def test_committed_opensim_values_and_slopes(ref):
    assert sorted(set(ref["half_order"].tolist())) == [1, 2, 3, 4]
    for m, x, y, t, value, slope in _cases(ref):
        f = fn.gcv_spline(x, y, m)
        assert t.min() < x[0] and t.max() > x[-1]  # beyond both ends too
        assert np.abs(f(t) - value).max() < TOL, (m, len(x))
        assert np.abs(f.derivative(t) - slope).max() < TOL, (m, len(x))


def _piece_derivative(f, row, d, at):
    """The d-th derivative of piece `row` of a GCVSpline at `at`, from its Taylor coefficients."""
    c = f.pieces[row]
    base = f.x[max(row - 1, 0)]
    return sum(c[k] * factorial(k) / factorial(k - d) * (at - base) ** (k - d) for k in range(d, len(c)))


def test_it_is_the_natural_interpolating_spline():
    """Through the knots; derivatives 0 .. 2m-2 continuous at every inner knot; m .. 2m-2 zero at the
    ends; beyond the ends a polynomial of degree m - 1 (its m-th derivative zero)."""
    rng = np.random.default_rng(2)
    x = np.sort(rng.uniform(-1.5, 1.5, 11))
    y = rng.normal(size=11) * 0.1
    for m in (1, 2, 3, 4):
        f = fn.gcv_spline(x, y, m)
        assert np.abs(f(x) - y).max() < 1e-12
        order = 2 * m

        def derivative(row, d, at, f=f):
            return _piece_derivative(f, row, d, at)

        for d in range(order - 1):
            scale = 1e-10 * max(abs(derivative(i, d, x[i])) for i in range(1, len(x)))  # relative to its size
            for i in range(1, len(x) - 1):  # piece i ends at x[i], piece i + 1 starts there
                assert abs(derivative(i, d, x[i]) - derivative(i + 1, d, x[i])) < scale, (m, d, i)
            if d >= m:
                assert abs(derivative(1, d, x[0])) < scale and abs(derivative(len(x) - 1, d, x[-1])) < scale, (m, d)
        assert not f.pieces[0, m:].any() and not f.pieces[-1, m:].any()


def test_bad_gcv_splines_are_refused():
    with pytest.raises(ModelError, match="needs at least 6 points, got 5"):
        fn.gcv_spline(np.arange(5.0), np.zeros(5), 3)
    with pytest.raises(ModelError, match="half_order 5 is not 1..4"):
        fn.gcv_spline(np.arange(12.0), np.zeros(12), 5)
    with pytest.raises(ModelError, match="strictly increasing"):
        fn.gcv_spline([0, 1, 1, 2], [0, 0, 0, 0], 2)


def test_round_trip_through_the_json_form():
    f = fn.gcv_spline(np.linspace(0, 1, 7), np.sin(np.linspace(0, 1, 7)), 3)
    again = fn.from_dict(fn.to_dict(f))
    t = np.linspace(-0.5, 1.5, 41)
    assert np.array_equal(again(t), f(t)) and again.half_order == 3


@pytest.mark.opensim
def test_live_opensim_gcv_spline(tmp_path):
    osim = opensim_or_skip()
    rng = np.random.default_rng(11)
    for m in (2, 3):
        x = np.sort(np.linspace(0.0, 2.0, 13) + rng.uniform(-0.05, 0.05, 13))
        y = np.cos(x) * 0.03
        path = tmp_path / "f.xml"
        path.write_text(f'<OpenSimDocument Version="40000"><GCVSpline name="f"><half_order>{m}</half_order>'
                        f'<x>{" ".join(map(repr, x.tolist()))}</x><y>{" ".join(map(repr, y.tolist()))}</y>'
                        '</GCVSpline></OpenSimDocument>')
        theirs = osim.Function.safeDownCast(osim.OpenSimObject.makeObjectFromFile(str(path)))
        ours = fn.gcv_spline(x, y, m)
        t = np.linspace(-0.7, 2.7, 69)
        value = np.array([theirs.calcValue(osim.Vector(1, float(v))) for v in t])
        assert np.abs(ours(t) - value).max() < TOL
