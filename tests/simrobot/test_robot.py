"""The sim robot can be put back into a saved state: the closed loop rehearses the wait for a throw."""

from __future__ import annotations

import numpy as np

from legged_catch.actuators import make_actuator
from legged_catch.onboard.policy_metadata import PolicyMetadata
from legged_catch.simrobot.robot import MujocoRobot
from tests.simrobot.conftest import MJCF


def test_a_restored_robot_repeats_its_steps_exactly_with_the_clock_moved_on():
    metadata = PolicyMetadata()
    robot = MujocoRobot(MJCF, metadata.joint_names, make_actuator("net", 1, 12, "cpu"))  # the net has a history
    robot.reset(np.asarray(metadata.default_joint_pos), time_s=0.0)
    rng = np.random.default_rng(0)
    targets = np.asarray(metadata.default_joint_pos) + 0.1 * rng.standard_normal((140, 12))
    for target in targets[:40]:
        robot.targets = target
        robot.step()
    snapshot = robot.snapshot()

    def path() -> np.ndarray:
        poses = []
        for target in targets[40:]:
            robot.targets = target
            robot.step()
            poses.append(robot.T_world_base)
        return np.array(poses)

    first = path()
    end_s = robot.data.time
    robot.restore(snapshot, time_s=end_s + 1.0)
    assert robot.data.time == end_s + 1.0
    np.testing.assert_array_equal(path(), first)
    assert np.ptp(first[:, :3, 3], axis=0).max() > 1e-3  # the robot did move: the test is not trivial
