"""Scaling one thing at a time: the models between a generic model and a subject's, and docs/scaling.md kept current."""


import numpy as np
import pytest

import explorer
from explorer.analyses.scaling import body_factors, one_at_a_time, with_parts
from explorer.analyses.subject import compare_to_generic
from explorer.errors import InputError
from explorer.osim.loading import ASSETS
from tests.support import ROOT, random_postures, run_script


@pytest.fixture(scope="module")
def pair():
    return explorer.load_model(ASSETS / "osim" / "subject01_simbody.osim"), explorer.load_model("gait2354")


def test_each_part_comes_from_where_it_says(pair):
    sub, gen = pair
    m = with_parts(sub, gen, {"masses"})
    assert all(m.bodies[b].mass == sub.bodies[b].mass for b in m.bodies)
    assert all(np.array_equal(m.bodies[b].inertia, gen.bodies[b].inertia) for b in m.bodies)
    assert all(np.array_equal(m.bodies[b].mass_center, gen.bodies[b].mass_center) for b in m.bodies)
    assert m.joints is gen.joints and m.muscles is gen.muscles
    lengths = with_parts(sub, gen, {"lengths"})
    assert lengths.joints is sub.joints and lengths.muscles is sub.muscles
    assert all(lengths.bodies[b].mass == gen.bodies[b].mass for b in m.bodies)
    assert all(np.array_equal(lengths.bodies[b].mass_center, sub.bodies[b].mass_center) for b in m.bodies)
    inertias = with_parts(sub, gen, {"inertias"})
    assert all(np.array_equal(inertias.bodies[b].inertia, sub.bodies[b].inertia) for b in m.bodies)
    assert set(one_at_a_time(sub, gen)) == {"masses only", "inertias only", "lengths only", "all (the subject)"}
    with pytest.raises(InputError, match="use masses, inertias, lengths"):
        with_parts(sub, gen, {"colour"})
    with pytest.raises(InputError, match="not one family"):
        with_parts(sub, explorer.load_model("LaiUhlrich2022"), {"masses"})


def test_all_three_parts_are_the_subject(pair):
    sub, gen = pair
    p = random_postures(6, seed=11)
    a = compare_to_generic(with_parts(sub, gen, {"masses", "inertias", "lengths"}), gen, p)
    b = compare_to_generic(sub, gen, p)
    np.testing.assert_array_equal(a.subject_support, b.subject_support)
    none = compare_to_generic(with_parts(sub, gen, set()), gen, p)
    np.testing.assert_array_equal(none.subject_support, none.generic_support)


def test_body_factors(pair):
    sub, gen = pair
    f = body_factors(sub, gen, ["femur_r"])
    assert f["femur_r"][0] == pytest.approx(sub.bodies["femur_r"].mass / gen.bodies["femur_r"].mass)



def test_scaling_doc_is_current(tmp_path):
    out = tmp_path / "scaling.md"
    run_script("scaling_report.py", "--out", out)
    assert out.read_text() == (ROOT / "docs" / "scaling.md").read_text()
