"""Partial resets leave other worlds alone; overflowing or non-finite worlds are caught and reset."""

from __future__ import annotations

import mujoco_warp as mjw
import pytest
import torch


def test_resetting_a_subset_leaves_the_other_worlds_untouched(fresh_flat_env):
    env = fresh_flat_env
    actions = 0.3 * torch.randn(8, 12, generator=torch.Generator().manual_seed(0))
    for _ in range(10):
        env.step(actions)
    before_q, before_v = env.sim.qpos.clone(), env.sim.qvel.clone()
    targets_before = env.target_pos_w.clone()
    reset = torch.tensor([1, 5])
    keep = torch.tensor([0, 2, 3, 4, 6, 7])
    env.reset_idx(reset)
    assert torch.equal(env.sim.qpos[keep], before_q[keep]) and torch.equal(env.sim.qvel[keep], before_v[keep])
    assert torch.equal(env.target_pos_w[keep], targets_before[keep])
    assert not torch.equal(env.sim.qpos[reset], before_q[reset])
    assert (env.episode_length_buf[reset] == 0).all() and (env.episode_length_buf[keep] == 10).all()


def test_physics_of_untouched_worlds_is_unchanged_by_a_neighbour_reset(fresh_flat_env):
    """Worlds are independent: a reset of world 1 mid-run does not change the trajectory of world 0."""
    env = fresh_flat_env
    actions = 0.3 * torch.randn(8, 12, generator=torch.Generator().manual_seed(1))
    start_q, start_v = env.sim.qpos.clone(), env.sim.qvel.clone()
    for _ in range(5):
        env.step(actions)
    reference = env.sim.qpos[0].clone()
    env.sim.set_state(torch.arange(8), start_q, start_v)
    env.actuator.reset(torch.arange(8))
    for k in range(5):
        if k == 2:
            env.reset_idx(torch.tensor([1]))
        env.step(actions)
    torch.testing.assert_close(env.sim.qpos[0], reference, rtol=0, atol=1e-5)


def test_env_steps_under_inference_mode_and_resets_outside(fresh_flat_env):
    env = fresh_flat_env
    with torch.inference_mode():
        for _ in range(3):
            env.step(torch.full((env.num_envs, env.num_actions), 0.1))
    env.reset_idx(torch.arange(env.num_envs))  # evaluations run under inference_mode; training resets later
    assert torch.all(env.actions == 0.0) and torch.all(env.last_actions == 0.0)
    env.step(torch.zeros(env.num_envs, env.num_actions))


def test_nonfinite_world_is_detected_counted_and_reset(fresh_flat_env):
    env = fresh_flat_env
    count = env.unhealthy_counts["nonfinite"]
    env.sim.qvel[3, 7] = float("nan")
    obs, rew, dones, extras = env.step(torch.zeros(8, 12))
    assert env.unhealthy_counts["nonfinite"] == count + 1
    assert dones[3] and not extras["time_outs"][3] and rew[3] == 0
    assert torch.isfinite(env.sim.qpos).all() and torch.isfinite(obs["policy"]).all()
    assert dones.sum() == 1


def test_buffer_overflow_world_is_detected_and_reset(fresh_flat_env):
    env = fresh_flat_env
    count = env.unhealthy_counts["overflow"]
    env.sim.overflow[6] = int(mjw.OverflowType.NARROWPHASE)  # as the collision kernels would flag it
    _, rew, dones, _ = env.step(torch.zeros(8, 12))
    assert env.unhealthy_counts["overflow"] == count + 1 and dones[6] and rew[6] == 0
    assert env.sim.overflow[6] == 0


def test_a_real_constraint_overflow_is_caught():
    """With room for only 2 constraint rows, standing on 4 feet overflows njmax in every world."""
    from legged_catch import make_env
    from tests.conftest import quiet_overrides

    env = make_env("anymal_c_catch", 4, "cpu", sim={"njmax": 2}, **quiet_overrides())
    for _ in range(25):  # the feet start a few cm above the ground
        env.step(torch.zeros(4, 12))
    assert env.unhealthy_counts["overflow"] >= 4
    assert torch.isfinite(env.sim.qpos).all()


@pytest.mark.parametrize("kwargs, error, words", [
    ({"env": {"bogus": 1}}, KeyError, "env.bogus"),
    ({"terrain": {"roughness": "high"}}, TypeError, "terrain.roughness"),
    ({"nonsense": {}}, KeyError, "nonsense"),
    ({"control": {"actuator": "hydraulic"}}, ValueError, "hydraulic"),
])
def test_bad_overrides_raise_clear_errors(kwargs, error, words):
    from legged_catch import make_env

    with pytest.raises(error, match=words):
        make_env("anymal_c_catch", 4, "cpu", **kwargs)


@pytest.mark.parametrize("num_envs, device, error, words", [
    (0, "cpu", ValueError, "num_envs"),
    (2.5, "cpu", ValueError, "num_envs"),
    (4, "tpu", ValueError, "device"),
    (4, "cuda:7", ValueError, "cuda"),
    (4, "cuda:abc", ValueError, "cuda:N"),
])
def test_bad_env_arguments_raise_clear_errors(num_envs, device, error, words):
    from legged_catch import make_env

    with pytest.raises(error, match=words):
        make_env("anymal_c_catch", num_envs, device)


def test_unknown_task_names_the_registered_ones():
    from legged_catch import make_env

    with pytest.raises(KeyError, match="anymal_c_catch_flat"):
        make_env("anymal_b_walk", 4, "cpu")
