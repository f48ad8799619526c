"""A subject's model beside the generic model of its family: which family, and the potentials side by side."""

from dataclasses import replace

import numpy as np
import pytest

import explorer
from explorer.analyses.subject import compare_to_generic, generic_model_of, total_mass
from explorer.errors import InputError
from tests.support import random_postures


@pytest.fixture(scope="module")
def lai():
    return explorer.load_model("LaiUhlrich2022")


def scaled_masses(model, k, name="mass-scaled"):
    """Every body's mass and inertia times k: the same skeleton, a lighter or heavier subject."""
    return replace(model, name=name, bodies={n: replace(b, mass=b.mass * k, inertia=b.inertia * k)
                                             for n, b in model.bodies.items()})


@pytest.mark.parametrize("name", ["gait2354", "gait2392", "LaiUhlrich2022"])
def test_a_generic_model_is_its_own_family(name):
    match = generic_model_of(explorer.load_model(name))
    assert match.family == name and match.same and "itself" in match.reason


def test_a_changed_copy_is_found_by_its_names_not_its_file(lai, gait2354):
    for generic, family in ((lai, "LaiUhlrich2022"), (gait2354, "gait2354")):
        sub = scaled_masses(generic, 0.9, name="someone")
        match = generic_model_of(sub)
        assert match.family == family and match.model.name == generic.name and not match.same
        assert "scaled from" in match.reason


def test_a_strength_change_is_noted_not_refused(gait2354):
    m = gait2354.muscles[0]
    sub = replace(scaled_masses(gait2354, 1.1), muscles=(replace(m, max_isometric_force=2 * m.max_isometric_force),)
                  + gait2354.muscles[1:])
    match = generic_model_of(sub)
    assert match.family == "gait2354" and "1 muscles' maximum isometric force differs" in match.reason


def test_an_unknown_family_is_none_with_what_differs(gait2354):
    sub = replace(gait2354, name="odd", muscles=gait2354.muscles[1:])
    match = generic_model_of(sub)
    assert match.model is None and match.family is None
    assert "nearest gait2354" in match.reason and f"1 missing ({gait2354.muscles[0].name})" in match.reason
    with pytest.raises(InputError, match="no generic model of the explorer"):
        compare_to_generic(sub, None, [[0, 90, -90, 0]])


def test_masses_and_inertias_times_k_divide_every_potential_by_k(lai):
    """M -> k M with J and R unchanged: J M^-1 R -> / k exactly, at every posture and muscle."""
    k = 72.0 / total_mass(lai)
    sub = scaled_masses(lai, k)
    p = random_postures(20, seed=3)
    cmp = compare_to_generic(sub, None, p)
    assert cmp.generic == lai.name and cmp.subject_mass == pytest.approx(72.0)
    moving = np.abs(cmp.generic_support) > 1e-9
    assert moving.sum() > 500
    np.testing.assert_allclose(cmp.subject_support, cmp.generic_support / k, rtol=1e-9, atol=1e-15)
    expected = np.sign(cmp.generic_support) * 100 * (1 / k - 1)
    np.testing.assert_allclose(cmp.support_share[moving], expected[moving], rtol=1e-7)
    assert np.isnan(cmp.support_share[~moving]).all()  # trunk muscles: zero in both, share undefined


def test_the_comparison_is_both_evaluations_side_by_side(gait2354):
    sub = scaled_masses(gait2354, 1.2)
    sub = replace(sub, bodies={**sub.bodies, "torso": replace(sub.bodies["torso"], mass=40.0)})  # not uniform
    p = random_postures(7, seed=5)
    opts = explorer.Options("C", bilateral=True)
    cmp = compare_to_generic(sub, gait2354, p, opts)
    rs, rg = explorer.evaluate(sub, p, options=opts), explorer.evaluate(gait2354, p, options=opts)
    np.testing.assert_array_equal(cmp.subject_support, rs.support)
    np.testing.assert_array_equal(cmp.generic_progression, rg.progression)
    np.testing.assert_array_equal(cmp.support_difference, rs.support - rg.support)
    j = rs.muscles.index("vas_int_r")
    assert cmp.support_share[2, j] == pytest.approx(100 * (rs.support[2, j] - rg.support[2, j]) / abs(rg.support[2, j]))
    again = compare_to_generic(sub, gait2354, p, opts, subject_result=rs)
    np.testing.assert_array_equal(again.support_share, cmp.support_share)
    table = cmp.table()
    assert len(table) == 7 * len(rs.muscles)
    row = table[(table.posture == 2) & (table.muscle == "vas_int_r")].iloc[0]
    assert row.support_share_pct == pytest.approx(cmp.support_share[2, j])
    assert row.theta2 == pytest.approx(p[2, 2])
    js = cmp.row(2)["vas_int_r"]
    assert js["support_generic"] == rg.support[2, j] and js["support_share_pct"] == pytest.approx(cmp.support_share[2, j])


def osim(stem):
    from explorer.osim.loading import ASSETS

    return explorer.load_model(ASSETS / "osim" / f"{stem}.osim")


@pytest.mark.parametrize("stem, family, same", [
    ("subject01_simbody", "gait2354", False),  # the gait2354 tutorial's subject, scaled by OpenSim's Scale tool
    ("LaiUhlrich2022_scaled", "LaiUhlrich2022", False),  # the example OpenCap session's model
    ("Rajagopal2016", "Rajagopal2016", True),
    ("LaiArnoldModified2017_poly_withArms_weldHand", "LaiArnoldModified2017", True),  # LaiUhlrich2022's names, its own ranges
])
def test_the_shipped_models_families(stem, family, same):
    match = generic_model_of(osim(stem))
    assert (match.family, match.same) == (family, same), match.reason
    assert explorer.load_model(match.spec).name == match.model.name


def test_names_of_one_family_and_ranges_of_none_is_the_first_with_a_note(lai):
    pelvis = lai.coordinates["pelvis_tilt"]
    sub = replace(scaled_masses(lai, 0.95), coordinates={**lai.coordinates, "pelvis_tilt": replace(pelvis, range=(-1.0, 1.0))})
    match = generic_model_of(sub)
    assert match.family == "LaiUhlrich2022" and "1 coordinate ranges differ (pelvis_tilt)" in match.reason


def test_opensims_uniform_scaling_changes_every_potential_by_the_mass_alone():
    """LaiUhlrich2022 scaled by OpenSim 4.6's Model.scale (x1.14, to 72 kg): R and J grow by s, M by k s^2, so
    J M^-1 R changes by 1/k whatever s is. Every muscle within 1e-9 but the two-cylinder gastrocnemii (1.4e-4)."""
    sub = osim("LaiUhlrich2022_scaled")
    cmp = compare_to_generic(sub, None, random_postures(60, seed=7))
    k = cmp.subject_mass / cmp.generic_mass
    assert k == pytest.approx(72.0 / 75.337, abs=1e-4)
    keep = np.abs(cmp.generic_support) > 1e-5
    ratio = np.where(keep, cmp.subject_support / np.where(keep, cmp.generic_support, 1.0), 1 / k) * k
    worst = np.abs(ratio - 1).max(axis=0)
    gas = [cmp.muscles.index(m) for m in ("gasmed_r", "gaslat_r")]
    assert np.delete(worst, gas).max() < 1e-9
    assert worst[gas].max() < 5e-4


def test_generic_result_at_a_trials_postures(gait2354):
    from explorer.analyses.subject import generic_result

    p = random_postures(9, seed=8)
    match, res = generic_result(scaled_masses(gait2354, 1.3), p, explorer.Options("T"))
    np.testing.assert_array_equal(res.support, explorer.evaluate(gait2354, p, options=explorer.Options("T")).support)
    assert generic_result(gait2354, p)[1] is None  # the generic itself: nothing to overlay
    assert generic_result(replace(gait2354, muscles=gait2354.muscles[1:]), p)[1] is None
