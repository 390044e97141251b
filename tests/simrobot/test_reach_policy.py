"""The linear reach stand-in: its kinematics keep the feet planted, and it moves the net to the target."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pytest

from legged_catch.onboard.net_target import NetTargetConfig
from legged_catch.onboard.policy_metadata import PolicyMetadata
from legged_catch.onboard.runner import RunnerConfig
from legged_catch.onboard.target_strategies import TARGET_STRATEGIES
from legged_catch.simrobot.reach_policy import base_shift_jacobian, write_reach_policy
from tests.simrobot.conftest import closed_loop


def _feet_in_world(model, metadata, base_shift, joint_offsets):
    data = mujoco.MjData(model)
    data.qpos[:3] = base_shift
    data.qpos[3:7] = [1, 0, 0, 0]
    for name, q in zip(metadata.joint_names, np.asarray(metadata.default_joint_pos) + joint_offsets):
        data.qpos[model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)]] = q
    mujoco.mj_kinematics(model, data)
    return np.array([data.site_xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{leg}_FOOT")]
                     for leg in ("LF", "LH", "RF", "RH")])


def test_base_shift_keeps_the_feet_planted(mjcf_model):
    metadata = PolicyMetadata()
    shift = base_shift_jacobian(mjcf_model, metadata)
    still = _feet_in_world(mjcf_model, metadata, np.zeros(3), np.zeros(12))
    delta = np.array([0.01, -0.015, 0.005])
    moved = _feet_in_world(mjcf_model, metadata, delta, shift @ delta)
    unmoved_joints = _feet_in_world(mjcf_model, metadata, delta, np.zeros(12))
    assert np.abs(moved - still).max() < 1e-3 < 0.01 < np.abs(unmoved_joints - still).max()


@dataclass
class FixedTarget:
    impact_point_base: np.ndarray | None
    time_to_impact_s: float | None = 1.0


class ConstantEstimator:
    """Reports the same impact point, due ``impact_after_s`` after ``from_us``, from ``from_us`` on:
    the runner latches it once the impact is inside its latch window."""

    def __init__(self, point_b, from_us: int, impact_after_s: float = 0.6):
        self.point_b, self.from_us = np.asarray(point_b, float), from_us
        self.impact_us = from_us + int(impact_after_s * 1e6)

    def push_events(self, *args): pass
    def push_imu(self, *args): pass
    def push_pose(self, *args): pass
    def reset(self): pass

    def update(self, t_us):
        if t_us < self.from_us:
            return FixedTarget(None, None)
        return FixedTarget(self.point_b, (self.impact_us - t_us) * 1e-6)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_reach_policy_moves_the_net_toward_a_latched_target(tmp_path, mjcf_model, side):
    """The stand-in sways about the target (a linear law on a PD-driven body): judged on its mean."""
    metadata = PolicyMetadata()
    policy = write_reach_policy(tmp_path / "reach.onnx", mjcf_model, metadata)
    # latch: the point stays where it latched (refine would re-latch the same base-frame point as the body moves)
    latch = RunnerConfig(target=TARGET_STRATEGIES["latch"].configure(NetTargetConfig()))
    with closed_loop(policy, ConstantEstimator([0.0, side * 0.08, 0.45], from_us=500_000), config=latch) as (runner, robot, bridge):
        bridge.run(0.5)  # settle: no target yet, the reach policy stands
        net_site = mujoco.mj_name2id(robot.model, mujoco.mjtObj.mjOBJ_SITE, "net_center")
        start = robot.data.site_xpos[net_site].copy()
        bridge.run(0.25)  # the impact is 0.6 s away: the runner latches 0.4 s before it
        assert runner.target.latched
        moved, missed, fell = [], 0, False
        for _ in range(10):
            log = bridge.run(0.1)
            missed, fell = missed + log.missed_answers, fell or log.fell
            moved.append(robot.data.site_xpos[net_site] - start)
    mean = np.mean(moved, axis=0)
    assert missed == 0 and not fell
    assert 0.04 < side * mean[1] < 0.12 and mean[2] < 0.0  # toward the target (sideways, down), about on it
