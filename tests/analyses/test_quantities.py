"""The quantity registry the CLI and the GUI share."""

import numpy as np
import pytest

import explorer
from explorer.analyses import capacity, quantities, whatif


def test_every_quantity_from_the_result(gait2354):
    res = explorer.evaluate(gait2354, [[0, 90, -90, 0], [-20, 90, -110, -15]])
    caps = capacity.maximum_contributions(gait2354, res, {"vasti": 0.5})
    q = quantities.QUANTITIES
    assert np.array_equal(q["Support potential"].of(res), res.support)
    assert np.array_equal(q["Progression potential"].of(res), res.progression)
    assert np.array_equal(q["Support capacity"].of(res, gait2354, {"vasti": 0.5}), caps[:, 1])
    assert np.array_equal(q["Progression capacity"].of(res, gait2354, {"vasti": 0.5}), caps[:, 0])
    assert np.array_equal(q["Moment arm about knee"].of(res), res.moment_arms[..., 1])
    for name in whatif.QUANTITIES:  # the CLI's names are the registry's
        assert np.array_equal(whatif.quantity(gait2354, res, name), quantities.lookup(name).of(res, gait2354))


def test_lookup_and_bad_names():
    assert quantities.lookup("support capacity") is quantities.lookup("Support capacity")
    with pytest.raises(explorer.InputError, match="quantity 'speed'"):
        quantities.lookup("speed")
    with pytest.raises(explorer.InputError, match="needs the model"):
        quantities.QUANTITIES["Support capacity"].of(None)
