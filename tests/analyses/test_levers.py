"""The paper's two levers: the postures they make, checked with the model's own kinematics, and their effects."""

import numpy as np
import pytest

import explorer
from explorer.analyses import levers
from explorer.errors import InputError
from tests.support import random_postures


def geometry(model, p):
    r = explorer.evaluate(model, p)
    j = r.planar.joints
    return r, j[:, 1, 0] - r.com[:, 0], j[:, 3], r.opensim_angles


@pytest.mark.parametrize("name", ["gait2354", "LaiUhlrich2022"])
def test_feet_posterior_moves_the_ankle_behind_the_com_and_holds_the_rest(name):
    model = explorer.load_model(name)
    p = random_postures(12, seed=1)
    q = levers.feet_posterior(model, p, 0.05)
    _, f0, hip0, a0 = geometry(model, p)
    r1, f1, hip1, a1 = geometry(model, q)
    np.testing.assert_allclose(f1 - f0, -0.05, atol=1e-8)  # the ankle 5 cm further behind the COM
    np.testing.assert_allclose(hip1[:, 1], hip0[:, 1], atol=1e-8)  # the hip at its height
    np.testing.assert_allclose(q[:, :4].sum(1), p[:, :4].sum(1), atol=1e-9)  # the HAT's angle
    np.testing.assert_array_equal(q[:, [0, 4]], p[:, [0, 4]])  # the foot and the pelvic tilt
    np.testing.assert_allclose(a1[:, 3], a0[:, 3], atol=1e-9)  # so the lumbar coordinate holds too
    assert np.all(hip1[:, 0] > hip0[:, 0])  # the hip ends up further ahead of the ankle
    assert np.all(np.abs(q - p).max(1) < 30)


def test_pelvis_anterior_turns_only_the_pelvis():
    p = random_postures(4, seed=2)
    q = levers.pelvis_anterior(p, 5)
    np.testing.assert_array_equal(q[:, :4], p[:, :4])
    np.testing.assert_array_equal(q[:, 4], p[:, 4] - 5)


def test_lever_effects_are_the_evaluated_supports(gait2354):
    p = random_postures(5, seed=4)
    eff = levers.lever_effects(gait2354, p)
    assert eff.labels == list(levers.LEVER_LABELS)
    assert eff.members[0] == ["glut_max1_r", "glut_max2_r", "glut_max3_r"] and eff.members[3] == ["med_gas_r"]  # gait2354 has one gastrocnemius
    r = explorer.evaluate(gait2354, levers.feet_posterior(gait2354, p))
    gmax = r.support[:, [r.muscles.index(m) for m in eff.members[0]]].mean(1)
    np.testing.assert_allclose(eff.feet[:, 0], gmax, rtol=1e-12)
    r = explorer.evaluate(gait2354, levers.pelvis_anterior(p))
    np.testing.assert_allclose(eff.tilt[:, 4], r.support[:, r.muscles.index("rect_fem_r")], rtol=1e-12)
    d, pct = eff.change("tilt")
    np.testing.assert_allclose(pct, 100 * d / np.abs(eff.base))
    np.testing.assert_allclose(eff.foot_position[:, 0], explorer.evaluate(gait2354, p).foot_position)
    with pytest.raises(InputError, match="use 'feet' or 'tilt'"):
        eff.change("arms")


def test_lai_uhlrich_names_and_a_muscle_it_lacks():
    lai = explorer.load_model("LaiUhlrich2022")
    eff = levers.lever_effects(lai, [[-20, 90, -110, -15]])
    assert eff.members[1] == ["bflh_r"] and eff.members[4] == ["recfem_r"]
    with pytest.raises(InputError, match="'nope'"):
        levers.lever_effects(lai, [[-20, 90, -110, -15]], muscles=("nope",))


def test_an_unreachable_lever_is_one_line(gait2354):
    with pytest.raises(InputError, match="posture 0 .*5000 cm more posterior"):
        levers.feet_posterior(gait2354, [[-20, 90, -110, -15]], 50.0)
