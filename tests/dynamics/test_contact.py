"""The contact model: pivot and free joints, one concept through the planar dynamics."""

import numpy as np
import pytest

import explorer
from explorer.dynamics.contact import Contact


def test_free_joints_and_validation():
    assert Contact().free_joints.tolist() == [0, 1, 2, 3] and Contact("T", True).free_joints.tolist() == [1, 2, 3]
    assert Contact(welded_foot=True).dof == 3
    with pytest.raises(explorer.InputError, match="pivot 'X'"):
        Contact("X")
    with pytest.raises(explorer.InputError, match="pivot 'X'"):
        explorer.Options("X")


def test_evaluate_keeps_its_keywords_and_uses_the_contact(gait2354):
    post = [[-20, 90, -110, -15]]
    a = explorer.evaluate(gait2354, post, pivot="C", welded_foot=True)
    b = explorer.evaluate(gait2354, post, options=explorer.Options("C", False, True))
    assert a.options.contact == Contact("C", True) == a.planar.contact
    assert np.array_equal(a.support, b.support) and a.mass_matrix.shape == (1, 3, 3)
    assert np.allclose(a.planar.joints[0, 0], 0.0)  # the heel is the origin
    assert a.generalized_forces.shape[1] == 3 and a.planar.welded_foot
