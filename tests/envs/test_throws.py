"""The repeated-throws task: its cycle, its time-to-impact observation and its reward terms (numpy reference)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from legged_catch.envs.anymal_c_catch.throws import Phase
from legged_catch.envs.rewards import REWARDS


@pytest.fixture()
def env(throws_env):
    throws_env.targets_frozen = False
    throws_env.reset_idx(torch.arange(throws_env.num_envs))
    throws_env._refresh_state()
    throws_env.obs = throws_env._compute_observations()
    return throws_env


def _term(env, name: str) -> slice:
    start = 0
    for term in env.obs_groups["policy"].terms:
        if term.name == name:
            return slice(start, start + term.size)
        start += term.size
    raise KeyError(name)


def test_each_world_cycles_wait_throw_hold_and_the_policy_sees_the_time_to_impact(env):
    """A waiting robot sees its own net and the clip (1 s: no ball); a throw counts down to the impact,
    where the catch is due exactly once; then the hold (0 s), then the next wait."""
    throws = env.cfg.throws
    tti, point = _term(env, "time_to_impact"), _term(env, "impact_point_b")
    seen = {p: 0 for p in Phase}
    impacts = torch.zeros(env.num_envs, dtype=torch.long)
    throws_started = torch.zeros(env.num_envs, dtype=torch.long)
    previous = env.phase.clone()
    for _ in range(int(round(6.0 / env.dt))):
        obs, _, dones, _ = env.step(torch.zeros(env.num_envs, env.num_actions))
        assert not dones.any()
        policy = obs["policy"]
        for p in Phase:
            seen[p] += int((env.phase == p).sum())
        waiting, throwing, holding = (env.phase == Phase.WAIT), (env.phase == Phase.THROW), (env.phase == Phase.HOLD)
        assert torch.allclose(policy[waiting, tti], torch.ones(int(waiting.sum()), 1))
        assert torch.allclose(policy[waiting, point], env.net_pos_b[waiting], atol=1e-5)
        assert (policy[throwing, tti] > 0).all() and (policy[throwing, tti] <= throws.time_to_impact_s[1] + 1e-6).all()
        assert (policy[holding, tti] == 0).all()
        # Allowed moves only: wait -> throw -> hold -> wait.
        moved = previous != env.phase
        allowed = {(Phase.WAIT, Phase.THROW), (Phase.THROW, Phase.HOLD), (Phase.HOLD, Phase.WAIT)}
        for i in moved.nonzero().flatten().tolist():
            assert (int(previous[i]), int(env.phase[i])) in allowed
        throws_started += (moved & throwing).long()
        impacts += env.impact_now.long()
        assert torch.equal(env.impact_now, moved & holding)
        previous = env.phase.clone()
    assert all(count > 0 for count in seen.values())
    # Every throw that started ended in exactly one impact, but the last one may still be in flight.
    assert ((throws_started - impacts) >= 0).all() and ((throws_started - impacts) <= 1).all()
    assert int(impacts.sum()) >= env.num_envs  # 6 s hold several 1.2-3.3 s cycles


def test_throw_targets_stay_in_the_box_and_fixed_in_the_world(env):
    target_at_start = {}
    box = torch.tensor([env.cfg.targets.range_x, env.cfg.targets.range_y, env.cfg.targets.range_z])
    previous = env.phase.clone()
    for _ in range(int(round(4.0 / env.dt))):
        env.step(torch.zeros(env.num_envs, env.num_actions))
        started = (previous == Phase.WAIT) & (env.phase == Phase.THROW)
        for i in started.nonzero().flatten().tolist():
            # drawn around the net of the step it started (base-frame axes; near upright here)
            offset = env.target_pos_w[i] - env.net_pos_w[i]
            assert (offset.abs() <= box * 1.05 + 0.02).all(), offset
            target_at_start[i] = env.target_pos_w[i].clone()
        for i, target in list(target_at_start.items()):
            if env.phase[i] == Phase.WAIT:
                del target_at_start[i]
            else:
                assert torch.equal(env.target_pos_w[i], target)
        previous = env.phase.clone()


def test_a_correction_moves_a_throws_target_once_late_in_the_flight(env):
    """With correction_probability 1 every throw's target moves once, by at most correction_m sideways
    (half of it up or down, none in depth), when its time to impact is within correction_at_s."""
    throws = env.cfg.throws
    saved = throws.correction_probability
    throws.correction_probability = 1.0
    try:
        first_target, moves = {}, {}
        previous = env.phase.clone()
        for _ in range(int(round(4.0 / env.dt))):
            before = env.target_pos_w.clone()
            env.step(torch.zeros(env.num_envs, env.num_actions))
            started = (previous == Phase.WAIT) & (env.phase == Phase.THROW)
            for i in started.nonzero().flatten().tolist():
                first_target[i], moves[i] = env.target_pos_w[i].clone(), 0
            for i in list(first_target):
                if env.phase[i] == Phase.WAIT:
                    del first_target[i]
                    continue
                if env.phase[i] == Phase.THROW and not started[i] and not torch.equal(env.target_pos_w[i], before[i]):
                    moves[i] += 1
                    assert moves[i] == 1, "a target moved twice in one throw"
                    assert float(env.time_to_impact_s[i]) <= throws.correction_at_s[1] + 1e-6
                    offset = env.target_pos_w[i] - before[i]
                    assert abs(float(offset[0])) < 0.03  # near upright: base x is world x
                    assert abs(float(offset[1])) <= throws.correction_m * 1.05 + 0.02
                    assert abs(float(offset[2])) <= 0.5 * throws.correction_m * 1.05 + 0.02
            previous = env.phase.clone()
        assert sum(moves.values()) >= env.num_envs // 2
    finally:
        throws.correction_probability = saved


def _numpy_reference(env) -> dict[str, np.ndarray]:
    """The reward terms from the env's raw state, written again in numpy."""
    r = env.cfg.rewards
    target, net = env.target_pos_w.numpy().astype(np.float64), env.net_pos_w.numpy().astype(np.float64)
    d = np.linalg.norm(target - net, axis=1)
    phase, tti = env.phase.numpy(), env.time_to_impact_s.numpy()
    # Net velocity: base linear velocity plus the base's turn about the base origin (free joint: omega in body frame).
    qpos, qvel = env.sim.qpos.numpy().astype(np.float64), env.sim.qvel.numpy().astype(np.float64)
    net_vel = np.zeros_like(net)
    for i in range(env.num_envs):
        w, x, y, z = qpos[i, 3:7]
        rot = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
        net_vel[i] = qvel[i, 0:3] + rot @ np.cross(qvel[i, 3:6], env.net_offset_b[i].numpy())
    towards = np.sum(net_vel * (target - net), axis=1) / np.maximum(d, 1e-6)
    q_dev = np.sum((env.dof_pos - env.default_dof_pos).numpy().astype(np.float64) ** 2, axis=1)
    omega = np.sum(env.base_ang_vel.numpy().astype(np.float64) ** 2, axis=1)
    tight_due = (phase == Phase.HOLD) | ((phase == Phase.THROW) & (tti <= r.tight_window_s))
    return {
        "throw_tracking_wide": (phase != Phase.WAIT) * (1 - np.tanh(d / r.tracking_wide_m)),
        "throw_tracking_tight": tight_due * (1 - np.tanh(d / r.tracking_tight_m)),
        "catch_bonus": env.impact_now.numpy() * np.clip(1 - d / r.catch_radius_m, 0, None) / env.dt,
        "throw_approach": ((phase == Phase.THROW) & (d > r.tracking_tight_m))
                          * np.clip(towards / r.approach_speed_mps, -1, 1),
        "wait_stance": (phase == Phase.WAIT) * np.exp(-q_dev / r.stance_sigma),
        "wait_still": (phase == Phase.WAIT) * omega,
    }


def test_reward_terms_match_a_numpy_reference_in_every_phase(env):
    gen = torch.Generator().manual_seed(0)
    checked = {name: 0 for name in _numpy_reference(env)}
    for _ in range(int(round(5.0 / env.dt))):
        env.step(0.5 * torch.randn(env.num_envs, env.num_actions, generator=gen))
        reference = _numpy_reference(env)
        for name, expected in reference.items():
            got = REWARDS[name](env).numpy()
            np.testing.assert_allclose(got, expected, rtol=1e-4, atol=1e-4, err_msg=name)
            # (random actions never catch: for the bonus, count the impacts it was checked at)
            checked[name] += int(env.impact_now.sum()) if name == "catch_bonus" else int(np.count_nonzero(expected))
    assert all(count > 0 for count in checked.values()), checked  # every term was checked where it counts


def test_a_catch_at_the_impact_earns_the_bonus_once(env):
    """Targets put on the net with an impact 0.1 s ahead: the bonus is paid at the impact step only."""
    everyone = torch.arange(env.num_envs)
    env.targets_frozen = True
    env.set_targets_w(everyone, env.net_pos_w, time_to_impact_s=0.1)
    assert (env.phase == Phase.THROW).all()
    bonuses = []
    for _ in range(10):
        env.step(torch.zeros(env.num_envs, env.num_actions))
        bonuses.append(REWARDS["catch_bonus"](env) * env.dt)
    paid = torch.stack(bonuses)
    due_step = int(round(0.1 / env.dt)) - 1
    assert (paid[due_step] > 0.3).all()  # the robot stood (settling from the reset): the net within 10 cm
    paid[due_step] = 0
    assert (paid == 0).all()


def test_an_announced_time_to_impact_must_be_non_negative(env):
    with pytest.raises(ValueError, match="time_to_impact_s must be >= 0"):
        env.set_targets_w(torch.arange(2), env.net_pos_w[:2], time_to_impact_s=-0.1)
