"""The tracking evaluation says how often, when and on what the robot fell."""

from __future__ import annotations

import torch

from legged_catch.training.tracking import evaluate


def test_a_fall_is_counted_once_with_its_time_and_the_bodies_that_touched(fresh_flat_env):
    env = fresh_flat_env
    qpos = env.sim.qpos.clone()
    qpos[0, 2] = 0.05  # world 0: the base box (0.1 m half-height) and the thighs deep in the ground
    env.sim.set_state(torch.arange(env.num_envs), qpos, torch.zeros_like(env.sim.qvel))
    result = evaluate(env, lambda obs: torch.zeros(obs.shape[0], env.num_actions), delay_s=0.1, seconds=0.2)
    assert result["fall_rate"] == 1 / env.num_envs
    assert set(result["falls_by_body"]) == set(env.cfg.asset.termination_bodies)
    assert result["falls_by_body"]["base"] == 1
    assert result["fall_times_s"] == [env.dt]  # the world restarts, and its later episode is not counted
