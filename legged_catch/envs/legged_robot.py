"""Generic legged-robot task on MuJoCo Warp, in legged_gym's shape, as an rsl-rl VecEnv.

The step is: actions -> joint targets -> (actuator torques -> physics) x decimation -> state ->
terminations and health -> rewards -> resets -> observations.  Tasks subclass it and add their
commands and terms through the hooks ``_post_physics_step_callback`` and ``_reset_task``.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from legged_catch import ROOT_DIR
from legged_catch.actuators import make_actuator
from legged_catch.envs.domain_rand import DomainRandomizer
from legged_catch.envs.legged_robot_cfg import LeggedRobotCfg
from legged_catch.envs.observations import OBSERVATIONS, ObservationGroup, ObsTerm
from legged_catch.envs.rewards import RewardManager
from legged_catch.envs.torch_math import quat_rotate_inverse
from legged_catch.sim import ContactQuery, SimConfig, Simulator
from legged_catch.terrain import Terrain


class LeggedRobot(VecEnv):
    def __init__(self, cfg: LeggedRobotCfg, device: str):
        self.cfg = cfg
        if cfg.env.num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {cfg.env.num_envs}")
        self.num_envs = cfg.env.num_envs
        self.dt = cfg.sim.dt * cfg.control.decimation
        self.max_episode_length_s = cfg.env.episode_length_s
        self.max_episode_length = int(np.ceil(self.max_episode_length_s / self.dt))
        self._build_sim(device)
        self.device = self.sim.torch_device
        self.gen = torch.Generator(device=self.device).manual_seed(cfg.seed)
        self._rng = np.random.default_rng(cfg.seed)
        self._resolve_indices()
        self._init_buffers()
        self.actuator = make_actuator(cfg.control.actuator, self.num_envs, self.num_actions, self.device,
                                      **cfg.control.actuator_params)
        self.domain = DomainRandomizer(cfg.domain_rand, self.sim, self.base_body, self.gen)
        self.reward_manager = RewardManager(cfg.rewards.scales, self.dt, self.num_envs, self.device,
                                            cfg.rewards.only_positive_rewards, cfg.rewards.termination_penalty)
        self.reset_idx(torch.arange(self.num_envs, device=self.device))
        self._refresh_state()
        self.obs_groups = self._build_observation_groups()
        self.obs = self._compute_observations()

    # -- construction --------------------------------------------------------------------------
    def _build_sim(self, device: str) -> None:
        path = Path(self.cfg.asset.file)
        path = path if path.is_absolute() else ROOT_DIR / path
        if not path.is_file():
            raise FileNotFoundError(f"robot model not found: {path}")
        spec = mujoco.MjSpec.from_file(str(path))
        self.terrain = Terrain(self.cfg.terrain)
        self.terrain.apply_to_spec(spec, geom_name=self.cfg.asset.ground_geom)
        self.mj_model = spec.compile()
        self.mj_model.opt.timestep = self.cfg.sim.dt
        self.sim = Simulator(self.mj_model, self.cfg.env.num_envs, device,
                             SimConfig(nconmax=self.cfg.sim.nconmax, njmax=self.cfg.sim.njmax))

    def _id(self, kind: mujoco.mjtObj, name: str) -> int:
        i = mujoco.mj_name2id(self.mj_model, kind, name)
        if i < 0:
            raise KeyError(f"{kind.name[6:].lower()} {name!r} not found in {self.cfg.asset.file}")
        return i

    def _resolve_indices(self) -> None:
        m, a = self.mj_model, self.cfg.asset
        self.base_body = self._id(mujoco.mjtObj.mjOBJ_BODY, a.base_body)
        if m.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE or m.jnt_bodyid[0] != self.base_body:
            raise ValueError("the model's first joint must be the base's free joint")
        self.joint_names = list(a.joint_names)
        self.num_actions = len(self.joint_names)
        joints = [self._id(mujoco.mjtObj.mjOBJ_JOINT, n) for n in self.joint_names]
        actuated = [int(m.actuator_trnid[k, 0]) for k in range(m.nu)]
        if actuated != joints:
            raise ValueError("the model's actuators must drive asset.joint_names in that order")
        dev = self.sim.torch_device
        self.qpos_idx = torch.as_tensor(m.jnt_qposadr[joints], device=dev)
        self.qvel_idx = torch.as_tensor(m.jnt_dofadr[joints], device=dev)
        self.dof_pos_limits = torch.as_tensor(m.jnt_range[joints], dtype=torch.float32, device=dev)
        geoms_of = lambda body: [g for g in range(m.ngeom) if m.geom_bodyid[g] == body and m.geom_contype[g]]
        term_bodies = [self._id(mujoco.mjtObj.mjOBJ_BODY, b) for b in a.termination_bodies]
        self.contacts = ContactQuery(self.sim, self._id(mujoco.mjtObj.mjOBJ_GEOM, a.ground_geom), {
            "termination": [geoms_of(b) for b in term_bodies],
            "feet": [[self._id(mujoco.mjtObj.mjOBJ_GEOM, g)] for g in a.foot_geoms],
        })

    def _init_buffers(self) -> None:
        n, na, dev = self.num_envs, self.num_actions, self.sim.torch_device
        z = lambda *s: torch.zeros(*s, device=dev)
        angles = self.cfg.init_state.default_joint_angles
        missing = [j for j in self.joint_names if j not in angles]
        if missing:
            raise KeyError(f"init_state.default_joint_angles lacks {missing}")
        self.default_dof_pos = torch.tensor([angles[j] for j in self.joint_names], device=dev).repeat(n, 1)
        self.actions, self.last_actions, self.torques = z(n, na), z(n, na), z(n, na)
        self.last_dof_vel = z(n, na)
        self.env_origins = z(n, 3)
        self.episode_length_buf = torch.zeros(n, dtype=torch.long, device=dev)
        self.reset_buf = torch.ones(n, dtype=torch.bool, device=dev)
        self.termination_contacts = torch.zeros(n, len(self.cfg.asset.termination_bodies), dtype=torch.bool, device=dev)
        self.time_out_buf = torch.zeros(n, dtype=torch.bool, device=dev)
        self.common_step_counter = 0
        self.gravity_vec = torch.tensor([0.0, 0.0, -1.0], device=dev).repeat(n, 1)
        self.unhealthy_counts = {"overflow": 0, "nonfinite": 0, "solver_limit": 0}
        self.extras: dict = {}

    def _build_observation_groups(self) -> dict[str, ObservationGroup]:
        o, nz = self.cfg.observations, self.cfg.noise
        OBSERVATIONS.require(o.policy + o.critic_extra)

        def term(name: str, noisy: bool) -> ObsTerm:
            size = OBSERVATIONS[name](self).shape[1]
            noise = nz.scales.get(name, 0.0) * nz.noise_level if noisy else 0.0
            bounds = o.clips.get(name)
            return ObsTerm(name, size, float(o.scales.get(name, 1.0)), float(noise), o.offsets.get(name),
                           None if bounds is None else (float(bounds[0]), float(bounds[1])))
        clip = self.cfg.env.clip_observations
        policy = ObservationGroup([term(t, nz.add_noise) for t in o.policy], nz.add_noise, clip)
        critic = ObservationGroup([term(t, False) for t in o.policy + o.critic_extra], False, clip)
        return {"policy": policy, "critic": critic}

    # -- VecEnv ----------------------------------------------------------------------------------
    def get_observations(self) -> TensorDict:
        return self.obs

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        if actions.shape != (self.num_envs, self.num_actions):
            raise ValueError(f"actions must have shape {(self.num_envs, self.num_actions)}, got {tuple(actions.shape)}")
        clip = self.cfg.env.clip_actions
        # Buffers that resets write into are updated in place, so stepping under torch.inference_mode
        # (rsl-rl's rollouts, evaluations) leaves them normal tensors that a later reset may modify.
        self.actions.copy_(torch.clamp(actions.to(self.device), -clip, clip))
        targets = self.default_dof_pos + self.cfg.control.action_scale * self.actions
        for _ in range(self.cfg.control.decimation):
            q, qd = self.sim.qpos[:, self.qpos_idx], self.sim.qvel[:, self.qvel_idx]
            self.torques = self.actuator.compute(targets, q, qd)
            self.sim.ctrl[:] = self.torques
            self.sim.step()
        rew = self._post_physics_step()
        return self.obs, rew, self.reset_buf.clone(), self.extras

    # -- step internals --------------------------------------------------------------------------
    def _refresh_state(self) -> None:
        qpos, qvel = self.sim.qpos, self.sim.qvel
        self.base_pos = qpos[:, 0:3]
        self.base_quat = qpos[:, 3:7]
        self.base_lin_vel = quat_rotate_inverse(self.base_quat, qvel[:, 0:3])
        self.base_ang_vel = qvel[:, 3:6].clone()  # free-joint angular velocity is in the body frame
        self.projected_gravity = quat_rotate_inverse(self.base_quat, self.gravity_vec)
        self.dof_pos = qpos[:, self.qpos_idx]
        self.dof_vel = qvel[:, self.qvel_idx]
        self.foot_contacts = self.contacts.touching("feet")

    def _post_physics_step(self) -> torch.Tensor:
        self.episode_length_buf += 1
        self.common_step_counter += 1
        self._refresh_state()
        self._post_physics_step_callback()
        self._check_termination()
        unhealthy = self._check_health()
        fell = self.reset_buf & ~self.time_out_buf & ~unhealthy
        rew = self.reward_manager.compute(self, fell)
        rew = torch.where(unhealthy, torch.zeros_like(rew), rew)
        # "falls": ended by a termination contact (not a time-out, not an unhealthy world's reset)
        self.extras = {"time_outs": self.time_out_buf.clone(), "falls": fell.clone(), "log": {}}
        env_ids = self.reset_buf.nonzero(as_tuple=False).flatten()
        if len(env_ids):
            self.reset_idx(env_ids)
            self._refresh_state()
        self.obs = self._compute_observations()
        self.last_actions.copy_(self.actions)
        self.last_dof_vel.copy_(self.dof_vel)
        return rew

    def _check_termination(self) -> None:
        # Kept per body (asset.termination_bodies order) so that evaluations can say what touched down.
        self.termination_contacts = self.contacts.touching("termination")
        self.reset_buf = self.termination_contacts.any(dim=1)
        self.time_out_buf = self.episode_length_buf >= self.max_episode_length
        self.reset_buf |= self.time_out_buf

    def _check_health(self) -> torch.Tensor:
        """Worlds that overflowed or went non-finite: counted, zero reward, reset (never trained on)."""
        overflowed, nonfinite, solver_limit = self.sim.health()
        unhealthy = overflowed | nonfinite
        n_over, n_nan, n_limit = torch.stack([overflowed.sum(), nonfinite.sum(), solver_limit.sum()]).tolist()
        self.unhealthy_counts["overflow"] += n_over
        self.unhealthy_counts["nonfinite"] += n_nan
        self.unhealthy_counts["solver_limit"] += n_limit
        if n_over + n_nan and self.cfg.health.reset_unhealthy:
            self.reset_buf |= unhealthy
            self.time_out_buf &= ~unhealthy
        return unhealthy

    def _compute_observations(self) -> TensorDict:
        obs = {name: group.compute(self) for name, group in self.obs_groups.items()}
        return TensorDict(obs, batch_size=[self.num_envs], device=self.device)

    # -- resets ------------------------------------------------------------------------------------
    def reset_idx(self, env_ids: torch.Tensor) -> None:
        if len(env_ids) == 0:
            return
        self.domain.randomize(env_ids)
        origins = self.terrain.sample_origins(len(env_ids), self._rng)
        self.env_origins[env_ids] = torch.as_tensor(origins, dtype=torch.float32, device=self.device)
        qpos, qvel = self._initial_state(env_ids)
        self.sim.set_state(env_ids, qpos, qvel)
        self.actuator.reset(env_ids)
        self.actions[env_ids] = 0.0
        self.last_actions[env_ids] = 0.0
        self.last_dof_vel[env_ids] = 0.0
        logs = self.reward_manager.pop_episode_logs(env_ids, self.max_episode_length_s)
        logs.update({f"Health/{k}_worlds": float(v) for k, v in self.unhealthy_counts.items()})
        self.extras.setdefault("log", {}).update(logs)
        self.episode_length_buf[env_ids] = 0
        self._reset_task(env_ids)

    def _initial_state(self, env_ids: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Nominal stance with scaled joint angles and a small random base velocity, on the terrain."""
        n, init = len(env_ids), self.cfg.init_state
        u = lambda *s: torch.rand(*s, device=self.device, generator=self.gen)
        qpos = torch.zeros(n, self.mj_model.nq, device=self.device)
        qvel = torch.zeros(n, self.mj_model.nv, device=self.device)
        qpos[:, 0:3] = self.env_origins[env_ids] + torch.tensor(init.pos, device=self.device)
        qpos[:, 3] = 1.0
        lo, hi = init.joint_pos_scale_range
        qpos[:, self.qpos_idx] = self.default_dof_pos[env_ids] * (lo + (hi - lo) * u(n, self.num_actions))
        qvel[:, 0:6] = init.base_vel_range * (2.0 * u(n, 6) - 1.0)
        return qpos, qvel

    # -- task hooks ---------------------------------------------------------------------------------
    def _post_physics_step_callback(self) -> None:
        if self.cfg.domain_rand.push_robots:
            every = int(np.ceil(self.cfg.domain_rand.push_interval_s / self.dt))
            if self.common_step_counter % every == 0:
                self.domain.push(torch.arange(self.num_envs, device=self.device))

    def _reset_task(self, env_ids: torch.Tensor) -> None:
        """Resample task commands of restarting worlds (none in the base task)."""
