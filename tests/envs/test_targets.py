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
