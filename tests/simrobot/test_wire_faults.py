"""A faulty wire between the sim robot and the runner: lost and late datagrams, the stance, never a NaN."""

from __future__ import annotations

import numpy as np
import pytest

from legged_catch.actuators import make_actuator
from legged_catch.onboard.linear_policy import write_linear_policy
from legged_catch.onboard.messages import TargetFlags
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.policy_metadata import PolicyMetadata
from legged_catch.onboard.runner import OnboardRunner
from legged_catch.onboard.estimators import NullEstimator
from legged_catch.onboard.transport import FaultyLink, WireFaults
from legged_catch.simrobot.bridge import BridgeConfig, LockstepBridge
from legged_catch.simrobot.in_process import InProcessEndpoint
from legged_catch.simrobot.net_ring import NetRing
from legged_catch.simrobot.robot import MujocoRobot
from tests.simrobot.conftest import MJCF

METADATA = PolicyMetadata()


def _loop(tmp_path, faults: WireFaults, bias: float = 0.0):
    """Robot, in-process runner and bridge; the policy leans every joint by ``bias`` (actions, unclamped)."""
    policy = write_linear_policy(tmp_path / "lean.onnx", METADATA, bias=np.full(12, bias))
    runner = OnboardRunner(OnnxPolicy(policy), NullEstimator())
    robot = MujocoRobot(MJCF, METADATA.joint_names, make_actuator("pd", 1, 12, "cpu"))
    robot.reset(np.asarray(METADATA.default_joint_pos), time_s=0.0)
    bridge = LockstepBridge(robot, InProcessEndpoint(runner), METADATA.control_dt, NetRing(METADATA.net_offset_b),
                            BridgeConfig(faults=faults))
    return runner, robot, bridge


def _within_limits(targets) -> bool:
    targets = np.asarray(targets)
    return bool(np.all(np.isfinite(targets)) and np.all(targets >= np.asarray(METADATA.joint_pos_lower) - 1e-6)
                and np.all(targets <= np.asarray(METADATA.joint_pos_upper) + 1e-6))


def test_a_wire_that_loses_everything_leaves_the_robot_in_its_stance(tmp_path):
    runner, robot, bridge = _loop(tmp_path, WireFaults(drop=1.0), bias=50.0)
    log = bridge.run(0.5)
    assert sum(runner.received.values()) == 0 and log.lost_to_runner > 0 and log.missed_answers == 0
    np.testing.assert_allclose(log.applied_targets, np.tile(METADATA.default_joint_pos, (log.control_steps, 1)))
    assert log.non_finite_commands == 0 and not log.fell


def test_lost_and_late_datagrams_still_give_finite_targets_within_the_joint_limits(tmp_path):
    runner, robot, bridge = _loop(tmp_path, WireFaults(drop=0.3, jitter_s=0.005, seed=3), bias=50.0)
    log = bridge.run(1.0)
    assert log.lost_to_runner > 0 and log.lost_from_runner > 0 and log.missed_answers == 0
    assert log.non_finite_commands == 0 and all(_within_limits(t) for t in log.applied_targets)
    # The leaning policy's targets (far outside the limits before the runner's clamp) did reach the robot.
    assert any(np.allclose(t, METADATA.joint_pos_upper, atol=1e-6) for t in log.applied_targets)


def test_odometry_lost_for_longer_than_the_watchdog_allows_holds_the_stance(tmp_path):
    runner, robot, bridge = _loop(tmp_path, WireFaults(drop=0.8, seed=0), bias=50.0)
    log = bridge.run(3.0)
    # With 80 % of the poses lost, odometry is at times older than 50 ms at a policy step: the runner answers
    # with the stance (4 times with this seed), and one of those answers got through to the robot.
    assert runner.holds["pose_stale"] > 0 and log.held_stance_steps > 0
    assert log.non_finite_commands == 0 and all(_within_limits(t) for t in log.applied_targets)


def test_jitter_delays_an_answer_by_robot_time_not_wall_time(tmp_path):
    runner, robot, bridge = _loop(tmp_path, WireFaults(jitter_s=0.012, seed=1), bias=0.3)
    log = bridge.run(0.4)
    assert log.lost_to_runner == log.lost_from_runner == log.missed_answers == 0
    # The last state may still be on the wire when the run ends; every delivered one was answered.
    assert log.control_steps == 20 and runner.received["RobotState"] >= 19
    assert runner.drops.counts["out_of_order"] > 0  # late odometry overtaken by newer samples is dropped
    # A state and its answer each take up to 12 ms: the first control step still applies the reset's stance, the
    # later ones the policy's lean, which comes back as answers take effect (one per delivered state).
    assert np.allclose(log.applied_targets[0], METADATA.default_joint_pos)
    assert not np.allclose(log.applied_targets[-1], METADATA.default_joint_pos)
    assert len(log.net_targets_b) >= 18 and log.last_flags == TargetFlags.NONE


def test_a_faulty_link_loses_its_share_and_delays_within_the_jitter():
    link = FaultyLink(WireFaults(drop=0.1, jitter_s=0.005), np.random.default_rng(0))
    fates = [link.delay_us() for _ in range(20_000)]
    delays = np.array([fate for fate in fates if fate is not None])
    assert abs((len(fates) - len(delays)) / len(fates) - 0.1) < 0.01
    assert delays.min() >= 0 and delays.max() <= 5000 and abs(delays.mean() - 2500) < 100
    assert FaultyLink(WireFaults(), np.random.default_rng(0)).delay_us() == 0


@pytest.mark.parametrize("faults, message", [(dict(drop=1.5), "drop must be a share"),
                                             (dict(jitter_s=-0.001), "jitter must be a non-negative time")])
def test_bad_faults_are_refused(faults, message):
    with pytest.raises(ValueError, match=message):
        WireFaults(**faults)


def test_a_rehearsal_is_not_retraced_over_a_faulty_wire(tmp_path):
    runner, robot, bridge = _loop(tmp_path, WireFaults(drop=0.1))
    with pytest.raises(ValueError, match="faulty wire"):
        bridge.run(0.1, rehearsal=bridge.run(0.1))
