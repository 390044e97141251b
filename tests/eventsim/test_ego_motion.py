"""Logged base poses as the simulator's ego motion: interpolation, holding at the ends, bad logs refused."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from legged_catch.eventsim.ego_motion import LoggedEgoMotion


def _log() -> tuple[np.ndarray, np.ndarray]:
    poses = np.tile(np.eye(4), (2, 1, 1))
    poses[1, :3, :3] = Rotation.from_euler("z", 10, degrees=True).as_matrix()
    poses[1, :3, 3] = [1.0, -0.5, 0.2]
    return np.array([0.0, 1.0]), poses


def test_between_samples_positions_are_linear_and_rotations_slerped():
    ego = LoggedEgoMotion(*_log())
    middle = ego.T_world_base(np.array([0.25]))[0]
    np.testing.assert_allclose(middle[:3, 3], [0.25, -0.125, 0.05])
    assert Rotation.from_matrix(middle[:3, :3]).as_euler("zyx", degrees=True)[0] == pytest.approx(2.5)


def test_outside_the_log_the_pose_holds():
    times, poses = _log()
    held = LoggedEgoMotion(times, poses).T_world_base(np.array([-3.0, 7.0]))
    np.testing.assert_allclose(held, poses, atol=1e-12)


@pytest.mark.parametrize("change, message", [
    (lambda t, p: (t[:1], p[:1]), "at least 2"),
    (lambda t, p: (t, p[:, :3]), "shape"),
    (lambda t, p: (t[::-1], p), "increase"),
    (lambda t, p: (t, np.where(np.eye(4, dtype=bool), np.nan, p)), "NaN"),
])
def test_a_bad_log_is_refused_by_name(change, message):
    with pytest.raises(ValueError, match=message):
        LoggedEgoMotion(*change(*_log()))
