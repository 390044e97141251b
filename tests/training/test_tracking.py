"""The tracking evaluation says how often, when and on what the robot fell."""

from __future__ import annotations

import torch

from legged_catch.training.tracking import evaluate


def test_a_fall_is_counted_once_with_its_time_and_the_bodies_that_touched(fresh_flat_env):
    env = fresh_flat_env
    qpos = env.sim.qpos.clone()
    # World 0 kneels: shanks folded up, the knees (6 cm spheres on the thighs) 2-3 cm in the ground, the base
    # clear. (A base pushed into the ground makes too many contacts on some heightfield cells: that world
    # overflows and is reset as unhealthy, which is not a fall.)
    qpos[0, 2] = 0.21
    for i, name in enumerate(env.cfg.asset.joint_names):
        sign = 1.0 if name[1] == "F" else -1.0
        if name.endswith("HFE") or name.endswith("KFE"):
            qpos[0, env.qpos_idx[i]] = sign * (0.4 if name.endswith("HFE") else -2.6)
    env.sim.set_state(torch.arange(env.num_envs), qpos, torch.zeros_like(env.sim.qvel))
    overflows = env.unhealthy_counts["overflow"]
    result = evaluate(env, lambda obs: torch.zeros(obs.shape[0], env.num_actions), delay_s=0.1, seconds=0.2)
    assert env.unhealthy_counts["overflow"] == overflows
    assert result["fall_rate"] == 1 / env.num_envs
    assert set(result["falls_by_body"]) == set(env.cfg.asset.termination_bodies)
    assert result["falls_by_body"]["base"] == 0
    assert result["falls_by_body"]["LH_THIGH"] == result["falls_by_body"]["RH_THIGH"] == 1
    assert result["fall_times_s"] == [env.dt]  # the world restarts, and its later episode is not counted


def test_a_world_reset_as_non_finite_is_not_a_fall(fresh_flat_env):
    env = fresh_flat_env
    count = env.unhealthy_counts["nonfinite"]
    env.sim.qvel[3, 7] = float("nan")
    result = evaluate(env, lambda obs: torch.zeros(obs.shape[0], env.num_actions), delay_s=0.1, seconds=0.2)
    assert env.unhealthy_counts["nonfinite"] == count + 1  # it was reset, and the health count says so
    assert result["fall_rate"] == 0.0 and result["fall_times_s"] == []


def test_a_swaying_base_scores_a_higher_holding_angular_speed(fresh_flat_env, monkeypatch):
    env = fresh_flat_env
    monkeypatch.setattr(env.cfg.targets, "resample_probability", 0.0)  # one target, held from 1 s on
    still = evaluate(env, lambda obs: torch.zeros(obs.shape[0], env.num_actions), delay_s=1.0, seconds=2.0)
    env.reset_idx(torch.arange(env.num_envs))
    env._refresh_state()
    env.obs = env._compute_observations()
    steps = iter(range(10**6))
    hips = torch.zeros(env.num_actions)
    hips[::3] = 0.3  # the four HAA joints: the body rolls from side to side every 0.2 s

    def sway(obs):
        return (hips if next(steps) // 10 % 2 else -hips).expand(obs.shape[0], -1)

    swaying = evaluate(env, sway, delay_s=1.0, seconds=2.0)
    assert swaying["fall_rate"] == 0.0
    assert 0.0 <= still["holding_base_ang_speed_rad_s"] < 0.5 * swaying["holding_base_ang_speed_rad_s"]


def test_distances_are_split_by_the_target_height_above_the_spawn(fresh_flat_env, monkeypatch):
    env = fresh_flat_env
    monkeypatch.setattr(env.cfg.targets, "resample_probability", 0.0)
    env.target_pos_w[:] = env.net_pos_w  # on the net, then worlds 0-3 lift theirs out of reach
    env.target_pos_w[:4, 2] = env.spawn_net_z_w[:4] + 0.4
    result = evaluate(env, lambda obs: torch.zeros(obs.shape[0], env.num_actions), delay_s=0.2, seconds=0.4)
    bins = result["mean_distance_by_target_height_m"]
    assert bins["above 0.15"]["count"] == 4 and bins["within 0.15"]["count"] == 4
    assert bins["below -0.15"]["count"] == 0
    assert bins["above 0.15"]["mean_distance_m"] > bins["within 0.15"]["mean_distance_m"] + 0.3
    counts = sum(b["count"] for b in bins.values())
    assert counts == result["num_samples"]


def test_evaluation_reports_its_progress(fresh_flat_env, capsys):
    from legged_catch.training.cli import step_progress

    calls = []
    env = fresh_flat_env
    evaluate(env, lambda obs: torch.zeros(obs.shape[0], env.num_actions), delay_s=0.1, seconds=0.2,
             on_step=lambda step, steps: calls.append((step, steps)))
    steps = int(round(0.2 / env.dt))
    assert calls == [(k, steps) for k in range(1, steps + 1)]
    report = step_progress("eval", fraction=0.5)
    for k in range(1, 11):
        report(k, 10)
    assert capsys.readouterr().out.splitlines() == ["[eval] step 5/10", "[eval] step 10/10"]
