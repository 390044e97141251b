"""Shapes, finiteness, standing, termination and the rsl-rl VecEnv contract."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import torch


def test_observation_and_step_shapes_are_finite(rough_env):
    env = rough_env
    obs = env.get_observations()
    assert obs["policy"].shape == (8, 48)
    assert obs["critic"].shape == (8, 48 + 1 + 1 + 4)
    for _ in range(5):
        obs, rew, dones, extras = env.step(torch.randn(8, 12))
    assert rew.shape == (8,) and dones.shape == (8,) and extras["time_outs"].shape == (8,)
    assert torch.isfinite(obs["policy"]).all() and torch.isfinite(obs["critic"]).all() and torch.isfinite(rew).all()
    assert env.net_pos_b.shape == (8, 3) and env.target_pos_b.shape == (8, 3)


def test_policy_layout_follows_the_paper_order(rough_env):
    layout = rough_env.obs_groups["policy"].layout()
    assert [t["name"] for t in layout] == ["impact_point_b", "projected_gravity", "base_lin_vel", "base_ang_vel",
                                          "dof_pos", "dof_vel", "actions"]
    assert [t["size"] for t in layout] == [3, 3, 3, 3, 12, 12, 12]
    scales = {t["name"]: t["scale"] for t in layout}
    assert scales["base_lin_vel"] == 2.0 and scales["base_ang_vel"] == 0.25 and scales["dof_vel"] == 0.05


def test_robot_stands_for_two_seconds_under_zero_actions(fresh_flat_env):
    env = fresh_flat_env
    steps = int(round(2.0 / env.dt))
    for _ in range(steps):
        _, _, dones, _ = env.step(torch.zeros(8, 12))
        assert not dones.any()
    assert (env.base_pos[:, 2] > 0.42).all(), env.base_pos[:, 2]
    assert (env.projected_gravity[:, 2] < -0.99).all()
    assert env.base_lin_vel.norm(dim=1).max() < 0.05
    assert env.foot_contacts.all()


def test_base_dropped_on_the_ground_terminates(fresh_flat_env):
    env = fresh_flat_env
    qpos = env.sim.qpos[:2].clone()
    # Upside down, 0.25 m above the ground: the base lands on its back.
    qpos[:, 3:7] = torch.tensor([0.0, 1.0, 0.0, 0.0])
    qpos[:, 2] = 0.25
    env.sim.set_state(torch.tensor([0, 1]), qpos, torch.zeros(2, env.mj_model.nv))
    terminated = torch.zeros(8, dtype=torch.bool)
    for _ in range(25):
        _, _, dones, extras = env.step(torch.zeros(8, 12))
        terminated |= dones & ~extras["time_outs"]
    assert terminated[:2].all()
    assert not terminated[2:].any()


def test_time_out_is_reported_at_the_episode_length(fresh_flat_env):
    env = fresh_flat_env
    env.episode_length_buf[:] = env.max_episode_length - 1
    _, _, dones, extras = env.step(torch.zeros(8, 12))
    assert dones.all() and extras["time_outs"].all()
    assert (env.episode_length_buf == 0).all()
    assert env.max_episode_length == math.ceil(20.0 / 0.02)


def test_model_facts_match_the_reference():
    from legged_catch import RESOURCES_DIR

    m = mujoco.MjModel.from_xml_path(str(RESOURCES_DIR / "robots/anymal_c/anymal_c.xml"))
    assert 51.0 < m.body_mass.sum() < 54.0
    names = [m.actuator(i).name for i in range(m.nu)]
    assert names == [f"{leg}_{j}" for leg in ("LF", "LH", "RF", "RH") for j in ("HAA", "HFE", "KFE")]
    assert np.allclose(m.joint("LF_HAA").range, [-0.72, 0.49]) and np.allclose(m.joint("RF_HAA").range, [-0.49, 0.72])
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    base = d.body("base").xpos
    assert np.allclose(d.site("net_center").xpos - base, [0, 0, 0.5])
    assert np.allclose(d.site("LF_FOOT").xpos - base, [0.4478, 0.3012, -0.6005], atol=1e-4)
    assert np.allclose(d.site("RH_FOOT").xpos - base, [-0.4478, -0.3012, -0.6005], atol=1e-4)
    # The knee's collision sphere is the URDF's knee drive: centred 0.07 m inboard of the KFE joint.
    for leg, side in (("LF", 1), ("LH", 1), ("RF", -1), ("RH", -1)):
        knee, joint = d.geom(f"{leg}_THIGH_knee").xpos, d.body(f"{leg}_SHANK").xpos
        assert np.allclose(knee - joint, [0.0, -side * 0.07, 0.0], atol=1e-6), leg
    # Only the robot's collision geoms touch the ground; the net touches nothing.
    for g in range(m.ngeom):
        body = m.body(m.geom_bodyid[g]).name
        if body == "NET":
            assert m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0


def test_anymal_c_runs_the_shipped_actuator_net_by_default(flat_env):
    from legged_catch.actuators.net import NetActuator

    assert isinstance(flat_env.actuator, NetActuator)
    assert flat_env.cfg.control.actuator == "net"


def test_a_seeded_rollout_repeats_whatever_torchs_global_generator_does(rough_env):
    """Noise, resets and randomisation draw from the env's own generators: evaluations repeat."""
    import copy

    env = rough_env
    gen_state, rng = env.gen.get_state(), copy.deepcopy(env._rng)

    def rollout(global_seed: int) -> torch.Tensor:
        env.gen.set_state(gen_state)
        env._rng = copy.deepcopy(rng)
        torch.manual_seed(global_seed)
        env.reset_idx(torch.arange(env.num_envs))
        env._refresh_state()
        policy_obs = []
        for _ in range(10):
            obs, *_ = env.step(torch.zeros(env.num_envs, env.num_actions))
            policy_obs.append(obs["policy"].clone())
        return torch.stack(policy_obs)

    assert torch.equal(rollout(1), rollout(2))
