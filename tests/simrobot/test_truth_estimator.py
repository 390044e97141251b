"""The sim-only perfect estimator and the in-process runner endpoint it runs behind."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from legged_catch import RESOURCES_DIR
from legged_catch.actuators import make_actuator
from legged_catch.eventsim.simulator import SimulationConfig
from legged_catch.eventsim.throw import ThrowConfig
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.runner import OnboardRunner
from legged_catch.simrobot import truth_estimator
from legged_catch.simrobot.bridge import LockstepBridge
from legged_catch.simrobot.catch_trial import camera_config_for, run_trial
from legged_catch.simrobot.in_process import InProcessEndpoint
from legged_catch.simrobot.net_ring import NetRing
from legged_catch.simrobot.robot import MujocoRobot
from legged_catch.simrobot.truth_estimator import TruthEstimator
from tests.simrobot.conftest import MJCF

SHIPPED = RESOURCES_DIR / "policies/anymal_c_catch/policy.onnx"


def test_the_truth_is_told_from_the_first_view_to_the_crossing(monkeypatch):
    monkeypatch.setattr(truth_estimator, "first_ball_view_us", lambda recording, offset_us: offset_us + 200_000)
    recording = SimpleNamespace(crossing_point_base=np.array([0.1, 0.3, 0.5]), crossing_t_us=np.int64(500_000))
    standing = np.eye(4)
    standing[:3, 3] = (1.0, 2.0, 0.6)
    estimator = TruthEstimator()
    estimator.announce(recording, 1_000_000, standing)
    assert estimator.update(1_150_000).impact_point_base is None  # no pose yet
    estimator.push_pose(1_150_000, standing, standing)
    assert estimator.update(1_150_000).impact_point_base is None  # not in view yet
    moved = standing.copy()
    moved[1, 3] += 0.2  # the base stepped 0.2 m to the left: the point is 0.2 m less to its left
    estimator.push_pose(1_300_000, moved, moved)
    first, second = estimator.update(1_300_000), estimator.update(1_310_000)
    assert np.allclose(first.impact_point_base, [0.1, 0.1, 0.5]) and first.time_to_impact_s == 0.2
    assert len(second.detections) == len(first.detections) + 1  # every update counts as a new detection
    assert estimator.update(1_500_000).impact_point_base is None  # the ball has crossed
    estimator.reset()
    assert estimator.update(1_400_000).impact_point_base is None


def test_the_shipped_policy_catches_a_slow_central_throw_when_perception_is_perfect():
    estimator = TruthEstimator()
    policy = OnnxPolicy(SHIPPED)
    metadata = policy.metadata
    runner = OnboardRunner(policy, estimator)
    robot = MujocoRobot(MJCF, metadata.joint_names, make_actuator("net", 1, metadata.num_joints, "cpu"))
    robot.reset(np.asarray(metadata.default_joint_pos), time_s=0.0)
    bridge = LockstepBridge(robot, InProcessEndpoint(runner), metadata.control_dt, NetRing(metadata.net_offset_b))
    config = SimulationConfig(camera=camera_config_for(robot), throw=ThrowConfig(deviation_max=0.15))
    result = run_trial(bridge, robot, np.asarray(metadata.default_joint_pos), config, (6.0, 7.0), seed=3,
                       announce=estimator.announce)
    assert result.log.missed_answers == 0 and runner.drops.total == 0 and not result.log.fell
    assert result.latched_target_error_m < 0.03  # latched the truth (the standing base sways by millimetres)
    assert result.caught, f"crossed {result.crossing_distance_m:.3f} m from the net centre"
