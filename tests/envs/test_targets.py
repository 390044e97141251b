"""Targets: inside the paper's box around the net, resampled every 1 s with probability 0.2."""

from __future__ import annotations

import torch

from legged_catch.envs.torch_math import quat_rotate_inverse


def test_target_samples_stay_in_the_box(fresh_flat_env):
    env = fresh_flat_env
    ids = torch.arange(8)
    offsets = []
    for _ in range(200):
        env.sample_targets(ids)
        offsets.append(quat_rotate_inverse(env.base_quat, env.target_pos_w - env.net_pos_w))
    off = torch.cat(offsets)
    box = torch.tensor([0.30, 0.80, 0.15])
    assert (off.abs() <= box + 1e-5).all()
    # Uniform over the box: the extremes are reached and the mean is central.
    assert (off.abs().amax(dim=0) > 0.95 * box).all()
    assert (off.mean(dim=0).abs() < 0.1 * box).all()


def test_targets_resample_every_second_with_probability_one_fifth(fresh_flat_env):
    env = fresh_flat_env
    every = int(round(1.0 / env.dt))
    changes_on_time, changes_off_time, chances = 0, 0, 0
    last = env.target_pos_w.clone()
    for _ in range(6 * every):
        _, _, dones, _ = env.step(torch.zeros(8, 12))
        assert not dones.any()
        changed = (env.target_pos_w - last).norm(dim=1) > 1e-6
        last = env.target_pos_w.clone()
        if int(env.episode_length_buf[0]) % every == 0:
            changes_on_time += int(changed.sum())
            chances += 8
        else:
            changes_off_time += int(changed.sum())
    assert changes_off_time == 0
    rate = changes_on_time / chances
    # 48 Bernoulli(0.2) draws: mean 0.2, std 0.058; this band holds with > 99.9 % probability.
    assert 0.02 <= rate <= 0.42, rate
    assert changes_on_time > 0


def test_height_band_keeps_targets_near_the_spawn_height(fresh_flat_env):
    env = fresh_flat_env
    ids = torch.arange(8)
    assert torch.allclose(env.spawn_net_z_w, env.net_pos_w[:, 2])  # recorded at the reset
    # The robot crouched 0.1 m since the spawn: the paper's box alone spans 0.25 m below to 0.05 m above the
    # spawn height; the band clips the part below -0.05 m and leaves the rest.
    qpos = env.sim.qpos.clone()
    qpos[:, 2] -= 0.1
    env.sim.set_state(ids, qpos, env.sim.qvel.clone())
    band = 0.05
    env.cfg.targets.height_band = band
    try:
        heights = []
        for _ in range(100):
            env.sample_targets(ids)
            heights.append(env.target_pos_w[:, 2] - env.spawn_net_z_w)
    finally:
        env.cfg.targets.height_band = None
    h = torch.cat(heights)
    assert (h.abs() <= band + 1e-5).all()
    at_edge = (h + band).abs() < 1e-5
    assert 0.6 < at_edge.float().mean() < 0.95  # (0.25 - 0.05) / 0.3 of the box is clipped
    assert h.max() > 0.5 * band  # the unclipped part is still drawn
