"""explorer.paths.function_table: every function kind, compiled, gives what its own numpy method gives
(those are checked against OpenSim in test_opensim_reference), inside and outside its knots."""

import numpy as np
import pytest

from explorer.errors import ModelError
from explorer.osim import functions as fn
from explorer.paths.function_table import function_table, function_value

KNOTS_X = np.array([-1.2, -0.4, 0.1, 0.9, 1.7])
KNOTS_Y = np.array([0.3, -0.2, 0.05, 0.4, -0.1])

FUNCTIONS = [
    fn.Constant(0.37),
    fn.LinearFunction(-1.5, 0.25),
    fn.simm_spline(KNOTS_X, KNOTS_Y),
    fn.simm_spline(KNOTS_X[:2], KNOTS_Y[:2]),  # two knots: a line
    fn.simm_spline(KNOTS_X[:3], KNOTS_Y[:3]),
    fn.natural_cubic_spline(KNOTS_X, KNOTS_Y),
    fn.PiecewiseLinearFunction(KNOTS_X, KNOTS_Y),
    fn.PolynomialFunction((0.5, -1.0, 2.0, 0.1)),
    fn.PolynomialFunction((3.0,)),
    fn.MultiplierFunction(-2.5, fn.simm_spline(KNOTS_X, KNOTS_Y)),
    fn.MultiplierFunction(0.5, fn.MultiplierFunction(3.0, fn.LinearFunction(2.0, -1.0))),
    fn.gcv_spline(KNOTS_X, KNOTS_Y, 1),
    fn.gcv_spline(KNOTS_X, KNOTS_Y, 2),
    fn.gcv_spline(np.linspace(-1.2, 1.7, 8), np.sin(np.linspace(-1.2, 1.7, 8)), 3),
    fn.MultiplierFunction(1.3, fn.MultiplierFunction(-0.5, fn.gcv_spline(np.linspace(-1.2, 1.7, 9), np.cos(np.linspace(-1.2, 1.7, 9)), 4))),
]

# Inside, on every knot, between them, and beyond both ends.
X = np.concatenate([np.linspace(-3.0, 3.5, 131), KNOTS_X])


@pytest.mark.parametrize("index", range(len(FUNCTIONS)), ids=[type(f).__name__ for f in FUNCTIONS])
def test_compiled_value_and_slope_match_the_numpy_method(index):
    table = function_table(FUNCTIONS).arrays()
    f = FUNCTIONS[index]
    got = np.array([function_value(*table, index, x) for x in X])
    np.testing.assert_allclose(got[:, 0], f(X), rtol=0, atol=1e-14)
    np.testing.assert_allclose(got[:, 1], f.derivative(X), rtol=0, atol=1e-13)


def test_the_slope_is_the_derivative_of_the_value():
    """Independent of the numpy methods: central differences of the compiled values."""
    table = function_table(FUNCTIONS).arrays()
    h = 1e-6
    for index in range(len(FUNCTIONS)):
        for x in (-2.0, -0.7, 0.3, 1.2, 2.6):  # away from knots (a spline's slope is continuous anyway)
            slope = function_value(*table, index, x)[1]
            numeric = (function_value(*table, index, x + h)[0] - function_value(*table, index, x - h)[0]) / (2 * h)
            assert slope == pytest.approx(numeric, abs=1e-6), (index, x)


def test_an_unknown_function_is_refused_by_name():
    with pytest.raises(ModelError, match="cannot compile function"):
        function_table([object()])
