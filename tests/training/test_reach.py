"""The step response: the target jumps by set offsets and is held; how soon is the net there."""

from __future__ import annotations

import pytest
import torch

from legged_catch.envs.torch_math import quat_rotate
from legged_catch.training.reach import step_response


def _impact_point_slice(env) -> slice:
    start = 0
    for term in env.obs_groups["policy"].layout():
        if term["name"] == "impact_point_b":
            return slice(start, start + term["size"])
        start += term["size"]
    raise AssertionError("the policy observation has no impact_point_b term")


def test_set_targets_reaches_the_next_observation(fresh_flat_env):
    env = fresh_flat_env
    ids = torch.arange(env.num_envs)
    target = env.net_pos_w + quat_rotate(env.base_quat, torch.tensor([[0.0, 0.3, 0.0]]).expand(env.num_envs, 3))
    env.set_targets_w(ids, target)
    seen = env.get_observations()["policy"][:, _impact_point_slice(env)]
    assert torch.allclose(seen, env.target_pos_b, atol=1e-5)  # flat_env: no noise, scale 1
    assert torch.allclose(env.target_pos_b - env.net_pos_b, torch.tensor([0.0, 0.3, 0.0]).expand(env.num_envs, 3), atol=1e-4)


@pytest.mark.parametrize("targets, message", [(torch.zeros(3, 3), "shape"), (torch.full((8, 3), float("nan")), "NaN")])
def test_set_targets_refuses_bad_input(fresh_flat_env, targets, message):
    with pytest.raises(ValueError, match=message):
        fresh_flat_env.set_targets_w(torch.arange(8), targets)


def test_a_robot_that_stands_still_reaches_only_the_jump_inside_the_net(fresh_flat_env):
    env = fresh_flat_env
    probability = env.cfg.targets.resample_probability
    stand = lambda obs: torch.zeros(obs.shape[0], env.num_actions)
    result = step_response(env, stand, [(0.0, 0.1, 0.0), (0.0, -0.4, 0.0)], settle_s=0.2, hold_s=0.5,
                           times_s=(0.25, 0.5))
    assert env.cfg.targets.resample_probability == probability  # restored
    near, far = result["offsets"]
    assert result["dropped_worlds"] == 0 and near["worlds"] == far["worlds"] == 4
    assert near["mean_distance_m"]["0.5"] == pytest.approx(0.1, abs=0.02)
    assert far["mean_distance_m"]["0.5"] == pytest.approx(0.4, abs=0.02)
    assert near["within_radius_share"] == {"0.25": 1.0, "0.5": 1.0} and near["median_time_to_radius_s"] <= 0.05
    assert far["within_radius_share"] == {"0.25": 0.0, "0.5": 0.0} and far["median_time_to_radius_s"] is None


@pytest.mark.parametrize("offsets, message", [([0.0, 0.1, 0.0], "shape"), ([(0.0, float("nan"), 0.0)], "NaN"),
                                              ([(0.0, 0.1 * i, 0.0) for i in range(9)], "at least as many worlds")])
def test_step_response_refuses_bad_offsets(fresh_flat_env, offsets, message):
    with pytest.raises(ValueError, match=message):
        step_response(fresh_flat_env, lambda obs: obs, offsets)


def test_reach_times_must_lie_within_the_hold(fresh_flat_env):
    with pytest.raises(ValueError, match="times_s <= hold_s"):
        step_response(fresh_flat_env, lambda obs: obs, [(0.0, 0.1, 0.0)], hold_s=0.5, times_s=(1.0,))
