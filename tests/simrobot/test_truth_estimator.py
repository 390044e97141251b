"""The sim-only perfect estimator and the in-process runner endpoint it runs behind."""

from __future__ import annotations

import numpy as np
import pytest

from legged_catch import RESOURCES_DIR
from legged_catch.actuators import make_actuator
from legged_catch.eventsim.camera import CameraConfig
from legged_catch.eventsim.ground_truth import impact_on_plane
from legged_catch.eventsim.simulator import SimulationConfig
from legged_catch.eventsim.throw import BallisticThrow, ThrowConfig, aim_velocity
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.runner import OnboardRunner, RunnerConfig
from legged_catch.simrobot.bridge import LockstepBridge
from legged_catch.simrobot.catch_trial import camera_config_for, run_trial
from legged_catch.simrobot.in_process import InProcessEndpoint
from legged_catch.simrobot.net_ring import NetRing
from legged_catch.simrobot.robot import MujocoRobot
from legged_catch.simrobot.truth_estimator import TruthEstimator
from tests.simrobot.conftest import MJCF

SHIPPED = RESOURCES_DIR / "policies/anymal_c_catch/policy.onnx"


def _throw_at_the_net(base: np.ndarray) -> BallisticThrow:
    """Released 0.1 s in from 4 m in front of the base, through the point 0.3 m to its left at net height."""
    target = base[:3, 3] + (0.0, 0.3, 0.5)
    release = target + (4.0, 0.0, 0.3)
    return BallisticThrow(0.1, release, aim_velocity(release, target, 9.0), np.array([0.0, 0.0, 1.0]), 0.0)


def test_the_truth_is_told_from_the_first_view_to_the_crossing():
    camera = CameraConfig()
    standing = np.eye(4)
    standing[:3, 3] = (1.0, 2.0, 0.6)
    throw = _throw_at_the_net(standing)
    estimator = TruthEstimator(camera)
    estimator.announce(throw)
    assert estimator.update(50_000).impact_point_base is None  # no pose yet
    looking_away = standing @ camera.T_base_camera @ np.diag([-1.0, 1.0, -1.0, 1.0])  # turned round about y
    estimator.push_pose(50_000, looking_away, standing)
    assert estimator.update(150_000).impact_point_base is None  # in flight, but not in view
    estimator.push_pose(150_000, standing @ camera.T_base_camera, standing)
    first, second = estimator.update(150_000), estimator.update(160_000)
    crossing_s, crossing_w = impact_on_plane(throw, standing)
    np.testing.assert_allclose(first.impact_point_base, crossing_w[0] - standing[:3, 3], atol=1e-9)
    assert first.impact_point_base[1] == pytest.approx(0.3, abs=0.01)
    assert first.time_to_impact_s == pytest.approx(crossing_s[0] - 0.15)
    assert len(second.detections) == len(first.detections) + 1  # every update counts as a new detection
    moved = standing.copy()
    moved[1, 3] += 0.2  # the base stepped 0.2 m to the left: the point is 0.2 m less to its left
    estimator.push_pose(170_000, moved @ camera.T_base_camera, moved)
    assert estimator.update(170_000).impact_point_base[1] == pytest.approx(first.impact_point_base[1] - 0.2)
    assert estimator.update(int(crossing_s[0] * 1e6) + 1000).impact_point_base is None  # the ball has crossed
    estimator.reset()
    assert estimator.update(180_000).impact_point_base is None


def _truth_trial(events: str):
    policy = OnnxPolicy(SHIPPED)
    metadata = policy.metadata
    robot = MujocoRobot(MJCF, metadata.joint_names, make_actuator("net", 1, metadata.num_joints, "cpu"))
    robot.reset(np.asarray(metadata.default_joint_pos), time_s=0.0)
    config = SimulationConfig(camera=camera_config_for(robot), throw=ThrowConfig(deviation_max=0.15))
    estimator = TruthEstimator(config.camera)
    runner = OnboardRunner(policy, estimator, RunnerConfig(estimate_latency_s=0.01))
    bridge = LockstepBridge(robot, InProcessEndpoint(runner), metadata.control_dt, NetRing(metadata.net_offset_b))
    result = run_trial(bridge, robot, np.asarray(metadata.default_joint_pos), config, (6.0, 7.0), seed=3,
                       announce=estimator.announce, events=events)
    return result, runner


def test_the_shipped_policy_catches_a_slow_central_throw_when_perception_is_perfect():
    result, runner = _truth_trial("live")
    assert result.log.missed_answers == 0 and runner.drops.total == 0 and not result.log.fell
    assert runner.received["EventBatch"] > 0
    assert result.latched_target_error_m < 0.03  # latched the truth (the standing base sways by millimetres)
    assert result.rehearsal_deviation_deg is None  # live events: nothing rehearsed
    assert result.caught, f"crossed {result.crossing_distance_m:.3f} m from the net centre"
    # The truth ignores events: without rendering them the throw runs exactly the same.
    blind, blind_runner = _truth_trial("blind")
    assert blind_runner.received["EventBatch"] == 0
    assert blind.crossing_distance_m == result.crossing_distance_m and blind.log.latch_t_us == result.log.latch_t_us
