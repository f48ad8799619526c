"""explorer.paths.distinct_poses: computing once per distinct pose gives the direct computation's numbers."""

import numpy as np
import pytest

import explorer
from explorer.dynamics.compiled_model import compiled_model
from explorer.paths import distinct_poses, kinematics, muscles


def _grid_coordinates(model, n=1500):
    cm = compiled_model(model)
    sk, ps, cols, sm, wrt = cm.skeleton, cm.paths, list(cm.columns), cm.sagittal, cm.moment_arm_coordinates
    p = explorer.momentum_transfer_grid()[::6][:n]
    angles, _ = explorer.dynamics.sagittal_model.coordinates_and_ankle_rates(sm, explorer.dynamics.posture.as_postures(p))
    q = kinematics.default_coordinates(sk, len(p))
    q[:, cols] = np.radians(angles)
    return sk, ps, kinematics.enforce_couplers(sk, q), wrt


def test_distinct_rows_groups_exactly_equal_rows():
    rng = np.random.default_rng(3)
    q = rng.choice([0.0, 0.1, 0.1 + 1e-15, -2.0], size=(400, 4))
    q[:, 2] = 7.0  # a column at one value throughout
    first, inverse = distinct_poses.distinct_rows(q, [0, 1, 2])
    assert np.array_equal(q[first][inverse][:, :3], q[:, :3])  # each row gathers back to itself
    assert len(first) == len({tuple(r) for r in q[:, :3]})  # one per distinct row, 0.1 and 0.1 + 1e-15 apart


@pytest.mark.parametrize("name", ["gait2354", "LaiUhlrich2022"])
def test_poses_lengths_and_moment_arms_equal_the_direct_computation(name):
    model = explorer.load_model(name)
    sk, ps, q, wrt = _grid_coordinates(model)
    direct = kinematics.forward_kinematics(sk, q)
    grouped = distinct_poses.forward_kinematics_distinct(sk, q)
    np.testing.assert_array_equal(grouped.transforms, direct.transforms)
    geom = muscles.muscle_geometry(sk, ps, kinematics.forward_kinematics(sk, q, wrt), q, wrt)
    lengths, arms = distinct_poses.lengths_and_moment_arms(sk, ps, q, wrt)
    np.testing.assert_allclose(lengths, geom.lengths, rtol=0, atol=1e-13)
    np.testing.assert_allclose(arms, geom.moment_arms, rtol=0, atol=1e-12)


def test_spanned_groups_cover_every_muscle_once_and_fall_back_for_few_postures(gait2354):
    sk, ps, q, _ = _grid_coordinates(gait2354)
    groups = distinct_poses.spanned_groups(sk, ps, q)
    members = sorted(m for ms, _, _ in groups for m in ms)
    assert members == list(range(len(ps.muscles))) and len(groups) > 1
    few = distinct_poses.spanned_groups(sk, ps, q[:10])
    assert len(few) == 1 and np.array_equal(few[0][1], np.arange(10))
