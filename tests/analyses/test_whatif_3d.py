"""What-if comparisons, posture search, and the live 3D OpenSim check."""

import numpy as np
import pytest

import explorer
from explorer.analyses import check3d as opensim3d
from explorer.analyses import whatif
from explorer.errors import InputError
from tests.support import bundled_osim, opensim_or_skip


def test_change_absolute_and_percent():
    d, p = whatif.change(np.array([1.0, -2.0, 0.0]), np.array([1.5, -1.0, 3.0]))
    assert d.tolist() == [0.5, 1.0, 3.0]
    assert p[0] == 50.0 and p[1] == 50.0 and np.isnan(p[2])  # relative to |A|; undefined from zero


def test_posture_search_finds_the_grid_maximum(gait2354):
    s = whatif.posture_search(gait2354, ["gluteus maximus"], "support", top=3)
    res = explorer.evaluate(gait2354, explorer.momentum_transfer_grid(), paths=False)
    cols = [res.muscles.index(f"glut_max{i}_r") for i in (1, 2, 3)]
    total = res.support[:, cols].sum(1)
    assert s.scores[0] == pytest.approx(total.max()) and np.all(np.diff(s.scores) <= 0)
    assert tuple(s.postures[0]) in {tuple(p) for p in explorer.momentum_transfer_grid()}
    weak = whatif.posture_search(gait2354, ["quadriceps"], "support capacity", strength={"quadriceps": 0.6}, top=1)
    strong = whatif.posture_search(gait2354, ["quadriceps"], "support capacity", top=1)
    assert weak.scores[0] == pytest.approx(0.6 * strong.scores[0])
    with pytest.raises(InputError, match="quantity 'speed'"):
        whatif.posture_search(gait2354, ["vasti"], "speed")


@pytest.mark.opensim
def test_3d_potentials_agree_with_the_welded_2d_model(gait2354):
    opensim_or_skip()
    bundled_osim("gait2354")
    post = [[-20, 90, -110, -15]]
    res = explorer.evaluate(gait2354, post, bilateral=True, welded_foot=True)
    three = opensim3d.potentials_3d(opensim3d.opensim_model_path(gait2354), res.coordinate_names, res.coordinates,
                                    res.muscles)
    legs = ~res.trunk
    sup3, sup2 = three.task[0, 1, legs], res.support[0, legs]
    assert np.corrcoef(sup2, sup3)[0, 1] > 0.95
    for m in ("glut_max3_r", "vas_int_r", "soleus_r"):  # the supporters, in 3D too
        assert three.task[0, 1, res.muscles.index(m)] > 0
    assert np.all(np.abs(three.task[0, :, res.trunk]) > 0)  # the 3D lumbar joint is free


def test_compare_recipe_matches_the_potentials_and_capacities(gait2354):
    from explorer.analyses import capacity

    a, b = [0, 90, -90, 0], [-20, 90, -110, -15]
    cmp, res = whatif.compare(gait2354, a, b, strength={"quadriceps": 0.6})
    caps = capacity.maximum_contributions(gait2354, res, {"quadriceps": 0.6})[:, 1]
    assert np.array_equal(cmp.support_a, res.support[0]) and np.array_equal(cmp.support_b, res.support[1])
    assert np.array_equal(cmp.capacity_a, caps[0]) and np.array_equal(cmp.capacity_b, caps[1])
    d, _ = cmp.support_change
    assert np.allclose(d, res.support[1] - res.support[0])
    grouped, _ = whatif.compare(gait2354, a, b, sum_groups=True)
    i = grouped.labels.index("vasti")
    from explorer.analyses.groups import groups_for

    vasti = [res.muscles.index(m) for m in groups_for(res.muscles)["vasti"]]
    assert grouped.support_a[i] == pytest.approx(res.support[0, vasti].mean())  # potentials: mean per newton
    full = capacity.maximum_contributions(gait2354, res)[:, 1]
    assert grouped.capacity_b[i] == pytest.approx(full[1, vasti].sum())  # capacities: summed


@pytest.mark.opensim
def test_check3d_recipe_is_the_cli_numbers(gait2354):
    opensim_or_skip()
    c = opensim3d.check(gait2354, [-20, 90, -110, -15])
    welded = explorer.evaluate(gait2354, [[-20, 90, -110, -15]], bilateral=True, welded_foot=True)
    assert np.array_equal(c.welded.support, welded.support) and c.pinned.options.bilateral
    assert c.three.task.shape == (1, 2, len(c.muscles)) and c.correlation > 0.9
