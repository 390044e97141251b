"""Rehearsing the wait for a throw: the robot retraces the rehearsed path until the runner acts on the ball."""

from __future__ import annotations

import numpy as np

from legged_catch.actuators import make_actuator
from legged_catch.onboard.messages import JointTargets, RobotState, TargetFlags, encode
from legged_catch.onboard.policy_metadata import PolicyMetadata
from legged_catch.simrobot.bridge import LockstepBridge
from legged_catch.simrobot.catch_trial import rehearse_standing
from legged_catch.simrobot.robot import MujocoRobot
from tests.simrobot.conftest import MJCF

METADATA = PolicyMetadata()
NOMINAL = np.asarray(METADATA.net_offset_b, dtype=np.float32)


class SwayingRunner:
    """Answers each state with a stance that sways with its own step count (a runner's memory: a rewound
    robot meets a runner that has moved on); from ``latch_at`` answers on it reports a latch and leans."""

    def __init__(self, latch_at_t_us: int | None = None):
        self.latch_at_t_us, self.answers, self._seq, self._pending = latch_at_t_us, 0, 0, []

    def send(self, message) -> None:
        if not isinstance(message, RobotState):
            return
        self.answers += 1
        targets = np.asarray(METADATA.default_joint_pos, dtype=np.float32) + 0.15 * np.sin(0.3 * self.answers)
        latched = self.latch_at_t_us is not None and message.t_us >= self.latch_at_t_us
        flags = TargetFlags.TARGET_LATCHED if latched else TargetFlags.NONE
        net = NOMINAL + np.float32(0.2) if latched else NOMINAL
        self._seq += 1
        self._pending.append(encode(JointTargets(message.t_us, targets - 0.3 * latched, net, flags), self._seq))

    def receive(self, timeout_s: float) -> list[bytes]:
        out, self._pending = self._pending, []
        return out


def _robot() -> MujocoRobot:
    robot = MujocoRobot(MJCF, METADATA.joint_names, make_actuator("pd", 1, 12, "cpu"))
    robot.reset(np.asarray(METADATA.default_joint_pos), time_s=0.0)
    return robot


def test_the_run_retraces_the_rehearsal_until_the_latch_then_the_runner_drives():
    robot = _robot()
    runner = SwayingRunner()
    bridge = LockstepBridge(robot, runner, METADATA.control_dt)
    bridge.run(0.2)
    ego, rehearsal = rehearse_standing(bridge, robot, 0.4, gap_s=1.0)
    start_s = robot.data.time
    runner.latch_at_t_us = int(round((start_s + 0.2) * 1e6))
    run = bridge.run(0.4, rehearsal=rehearsal)

    times, poses = np.array(run.base_t_s), np.array(run.base_poses)
    before = times < start_s + 0.2 - 1e-9
    np.testing.assert_allclose(poses[before], ego.T_world_base(times[before] - start_s), atol=1e-9)
    # States go out every 20 ms; the ninth is the last before the latch (the tenth, at +0.2 s, is latched).
    assert run.replayed_steps == 9 and run.replay_gap_rad > 0  # the runner's answers differed: not applied
    np.testing.assert_allclose(run.applied_targets[:9], rehearsal.applied_targets[:9])
    leaning = np.asarray(METADATA.default_joint_pos) - 0.3
    assert np.all(np.abs(run.applied_targets[9] - leaning) <= 0.15 + 1e-6)  # from the latch on: the runner's
    assert np.abs(poses[~before][-1] - ego.T_world_base(times[~before][-1:] - start_s)[0]).max() > 1e-3


def test_a_rehearsal_with_a_missed_answer_is_not_replayed():
    robot = _robot()
    runner = SwayingRunner()
    bridge = LockstepBridge(robot, runner, METADATA.control_dt)
    ego, rehearsal = rehearse_standing(bridge, robot, 0.1, gap_s=1.0)
    rehearsal.missed_answers = 1
    run = bridge.run(0.1, rehearsal=rehearsal)
    assert run.replayed_steps == 0 and run.control_steps == 5
