"""Each reward term against a hand computation (numpy + MuJoCo's own quaternion math)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import torch

from legged_catch.envs.rewards import REWARDS, RewardManager


def _rotate_inverse(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    neg = np.zeros(4)
    mujoco.mju_negQuat(neg, quat)
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, v, neg)
    return out


@pytest.fixture()
def constructed(fresh_flat_env):
    """A known, tilted, moving state in every world, with known actions, torques and last velocities."""
    env = fresh_flat_env
    g = torch.Generator().manual_seed(3)
    n, nq, nv = env.num_envs, env.mj_model.nq, env.mj_model.nv
    qpos = env.sim.qpos.clone()
    quat = torch.randn(n, 4, generator=g)
    qpos[:, 3:7] = quat / quat.norm(dim=1, keepdim=True)
    qpos[:, 7:] += 0.2 * torch.randn(n, nq - 7, generator=g)
    qvel = torch.randn(n, nv, generator=g)
    env.sim.set_state(torch.arange(n), qpos, qvel)
    env._refresh_state()
    env.actions = torch.randn(n, 12, generator=g)
    env.last_actions = torch.randn(n, 12, generator=g)
    env.torques = 30 * torch.randn(n, 12, generator=g)
    env.last_dof_vel = torch.randn(n, 12, generator=g)
    env.target_pos_w = env.base_pos + torch.randn(n, 3, generator=g) * 0.3
    return env, qpos.numpy().astype(np.float64), qvel.numpy().astype(np.float64)


def test_reward_terms_match_hand_computation(constructed):
    env, qpos, qvel = constructed
    acts, last = env.actions.numpy(), env.last_actions.numpy()
    tau, last_qd = env.torques.numpy(), env.last_dof_vel.numpy()
    # the paper task's terms (the throws task's are checked in test_throws.py)
    expected = {k: [] for k in ("tracking", "tracking_fine", "lin_vel_z", "ang_vel_xy", "dof_vel", "dof_acc",
                                "torques", "action_rate", "orientation")}
    for i in range(env.num_envs):
        quat = qpos[i, 3:7]
        v_b = _rotate_inverse(quat, qvel[i, 0:3])
        w_b = qvel[i, 3:6]
        g_b = _rotate_inverse(quat, np.array([0.0, 0.0, -1.0]))
        qd = qvel[i, 6:]
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, quat)
        net_w = qpos[i, 0:3] + rot.reshape(3, 3) @ np.array([0.0, 0.0, 0.5])
        target = env.target_pos_w[i].numpy()
        expected["tracking"].append(np.exp(-10.0 * np.sum((target - net_w) ** 2)))
        expected["tracking_fine"].append(np.exp(-100.0 * np.sum((target - net_w) ** 2)))
        expected["lin_vel_z"].append(v_b[2] ** 2)
        expected["ang_vel_xy"].append(w_b[0] ** 2 + w_b[1] ** 2)
        expected["dof_vel"].append(np.sum(qd ** 2))
        expected["dof_acc"].append(np.sum(((qd - last_qd[i]) / 0.02) ** 2))
        expected["torques"].append(np.sum(tau[i] ** 2))
        expected["action_rate"].append(np.sum((last[i] - acts[i]) ** 2))
        expected["orientation"].append(g_b[0] ** 2 + g_b[1] ** 2)
    for name, values in expected.items():
        got = REWARDS[name](env).numpy()
        np.testing.assert_allclose(got, np.array(values), rtol=2e-4, atol=1e-6, err_msg=name)


PAPER_WEIGHTS = {"tracking": 4.0, "lin_vel_z": -0.1, "ang_vel_xy": -0.05, "dof_vel": -3e-6, "dof_acc": -5e-7,
                 "torques": -2e-5, "action_rate": -0.03, "orientation": -0.2}


def test_default_weights_are_the_papers_times_the_policy_period(flat_env):
    assert flat_env.reward_manager.weights == pytest.approx({k: v * 0.02 for k, v in PAPER_WEIGHTS.items()})
    assert flat_env.reward_manager.termination_penalty == 0.0
    assert "termination" not in flat_env.reward_manager.episode_sums


def test_fall_penalty_is_charged_once_after_the_positive_clip(flat_env):
    """Clipping would hide a negative term; the fall penalty comes after it, and only where a world fell."""
    manager = RewardManager({"action_rate": -1.0}, 0.02, flat_env.num_envs, flat_env.device, True, 5.0)
    flat_env.actions, flat_env.last_actions = torch.ones(flat_env.num_envs, 12), torch.zeros(flat_env.num_envs, 12)
    fell = torch.zeros(flat_env.num_envs, dtype=torch.bool)
    fell[[1, 4]] = True
    reward = manager.compute(flat_env, fell)
    assert reward.tolist() == pytest.approx([-5.0 if i in (1, 4) else 0.0 for i in range(flat_env.num_envs)])
    logs = manager.pop_episode_logs(torch.tensor([1, 2]), 20.0)
    assert float(logs["Episode_Reward/termination"]) == pytest.approx(-5.0 / 2 / 20.0)


def test_negative_termination_penalty_is_refused():
    with pytest.raises(ValueError, match="termination_penalty"):
        RewardManager({}, 0.02, 2, torch.device("cpu"), True, -1.0)


def test_a_fall_in_the_env_is_penalised_and_a_time_out_is_not(fresh_flat_env, monkeypatch):
    env = fresh_flat_env  # with a fall penalty of 5
    monkeypatch.setattr(env, "reward_manager", RewardManager(env.cfg.rewards.scales, env.dt, env.num_envs, env.device,
                                                             True, termination_penalty=5.0))
    qpos = env.sim.qpos.clone()
    qpos[0, 2] = 0.15  # world 0: the knees in the ground -> termination by thigh contact
    env.sim.set_state(torch.arange(env.num_envs), qpos, torch.zeros_like(env.sim.qvel))
    env.episode_length_buf[1] = env.max_episode_length - 1  # world 1: times out on this step
    overflows_before = env.unhealthy_counts["overflow"]
    _, reward, dones, extras = env.step(torch.zeros(env.num_envs, 12))
    assert dones[0] and dones[1] and not extras["time_outs"][0] and extras["time_outs"][1]
    assert extras["falls"][0] and not extras["falls"][1:].any()  # the mask evaluations count
    assert env.unhealthy_counts["overflow"] == overflows_before
    assert reward[0] == pytest.approx(-5.0) and reward[1] >= 0.0
