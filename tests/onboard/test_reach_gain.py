"""The reach gain: near the target the policy is asked for a point beyond it, sideways only, bounded;
the robot is still told the true target."""

from __future__ import annotations

import numpy as np
import pytest

from legged_catch.onboard.net_target import NetTargetConfig
from legged_catch.onboard.observation import ObservationBuilder
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.reach_gain import ReachGainConfig, commanded_target_b
from legged_catch.onboard.runner import OnboardRunner, RunnerConfig
from tests.onboard.test_runner import ScriptedEstimator, run_steps
from tests.onboard.test_time_to_impact import Recording

NET = np.array([0.5, 0.0, 0.6])


def test_near_the_target_the_sideways_error_is_multiplied_and_the_height_kept():
    target = NET + [0.1, -0.2, -0.1]
    asked = commanded_target_b(target, NET, ReachGainConfig(gain=2.0, within_m=0.35))
    np.testing.assert_allclose(asked, NET + [0.2, -0.4, -0.1])


def test_far_targets_gain_one_and_the_nominal_net_are_left_as_they_are():
    far = NET + [0.0, 0.5, 0.0]
    assert np.array_equal(commanded_target_b(far, NET, ReachGainConfig(gain=3.0, within_m=0.35)), far)
    near = NET + [0.0, 0.2, 0.0]
    assert np.array_equal(commanded_target_b(near, NET, ReachGainConfig()), near)
    assert np.array_equal(commanded_target_b(NET, NET, ReachGainConfig(gain=3.0)), NET)


def test_the_asked_point_stays_within_max_offset_of_the_net():
    asked = commanded_target_b(NET + [0.0, 0.3, 0.0], NET, ReachGainConfig(gain=5.0, within_m=0.35, max_offset_m=0.9))
    np.testing.assert_allclose(asked, NET + [0.0, 0.9, 0.0])


@pytest.mark.parametrize("kwargs", [{"gain": 0.5}, {"gain": float("nan")}, {"within_m": 0.0}, {"max_offset_m": -1.0}])
def test_bad_settings_are_refused(kwargs):
    with pytest.raises(ValueError, match="reach gain|within_m"):
        ReachGainConfig(**kwargs)


def test_the_policy_sees_the_asked_point_and_the_robot_the_true_target(policy_path, metadata):
    policy = Recording(OnnxPolicy(policy_path))
    config = RunnerConfig(target=NetTargetConfig(stable_latch_within_s=None),
                          reach_gain=ReachGainConfig(gain=2.0, within_m=1.0))
    runner = OnboardRunner(policy, ScriptedEstimator(ball_from_us=200_000), config)
    answers = run_steps(runner, metadata, 400_000)
    net = np.asarray(metadata.net_offset_b)
    true_target = np.array([0.0, 0.3, 0.6])  # the scripted impact point, base frame (the base stands still)
    at = ObservationBuilder(metadata).slice_of("impact_point_b")
    latched = [(a, obs) for a, obs in zip(answers, policy.seen) if runner.target.latch_t_us <= a.t_us]
    assert latched
    for answer, obs in latched:
        np.testing.assert_allclose(answer.net_target_b, true_target, atol=1e-6)
        expected = commanded_target_b(true_target, net, config.reach_gain)
        np.testing.assert_allclose(obs[0, at], expected, atol=1e-6)
    assert not np.allclose(expected, true_target)  # the gain did act
