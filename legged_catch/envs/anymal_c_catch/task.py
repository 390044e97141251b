"""The catching task: put the net centre on a target point that jumps around it (paper Sec. IV-B).

Targets are drawn around the current net position in base-frame axes and then held fixed in the
world, so the robot must lean, crouch or step to reach them; the policy sees the target in the
base frame, which onboard is the predicted impact point.
"""

from __future__ import annotations

import mujoco
import numpy as np
import torch

from legged_catch.envs.anymal_c_catch.config import AnymalCCatchCfg
from legged_catch.envs.legged_robot import LeggedRobot
from legged_catch.envs.observations import observation
from legged_catch.envs.rewards import reward
from legged_catch.envs.torch_math import quat_rotate, quat_rotate_inverse


class AnymalCCatch(LeggedRobot):
    cfg: AnymalCCatchCfg

    def _init_buffers(self) -> None:
        super()._init_buffers()
        self.net_offset_b = torch.as_tensor(self._net_offset_in_base(), dtype=torch.float32,
                                            device=self.device).repeat(self.num_envs, 1)
        self.target_pos_w = torch.zeros(self.num_envs, 3, device=self.device)
        # Seconds until the ball reaches the target (inf: no ball in flight), as the runner reports it.
        self.time_to_impact_s = torch.full((self.num_envs,), torch.inf, device=self.device)
        self.impact_now = torch.zeros(self.num_envs, dtype=torch.bool, device=self.device)  # due this step
        self.targets_frozen = False  # evaluations that set targets by hand stop the task's own draws
        t = self.cfg.targets
        self._target_range = torch.tensor([t.range_x, t.range_y, t.range_z], device=self.device)

    def _net_offset_in_base(self) -> np.ndarray:
        """The net is rigid on the base: its centre's base-frame position, read from the model."""
        m = self.mj_model
        site = self._id(mujoco.mjtObj.mjOBJ_SITE, self.cfg.asset.net_site)
        d = mujoco.MjData(m)
        mujoco.mj_kinematics(m, d)
        rot = d.xmat[self.base_body].reshape(3, 3)
        return rot.T @ (d.site_xpos[site] - d.xpos[self.base_body])

    # -- quantities the evaluation reads ------------------------------------------------------
    @property
    def net_pos_w(self) -> torch.Tensor:
        return self.sim.qpos[:, 0:3] + quat_rotate(self.sim.qpos[:, 3:7], self.net_offset_b)

    @property
    def net_vel_w(self) -> torch.Tensor:
        """World velocity of the net centre (num_envs, 3): the base's plus its turn about the base."""
        turn_b = torch.cross(self.sim.qvel[:, 3:6], self.net_offset_b, dim=1)  # free-joint omega is body-frame
        return self.sim.qvel[:, 0:3] + quat_rotate(self.sim.qpos[:, 3:7], turn_b)

    @property
    def net_pos_b(self) -> torch.Tensor:
        """Net centre in the base frame (num_envs, 3)."""
        return self.net_offset_b

    @property
    def spawn_net_z_w(self) -> torch.Tensor:
        """World height of the net at this episode's spawn (num_envs,): the base starts upright at
        ``init_state.pos`` above its origin."""
        return self.env_origins[:, 2] + self.cfg.init_state.pos[2] + self.net_offset_b[:, 2]

    @property
    def target_pos_b(self) -> torch.Tensor:
        """Target net position in the base frame (num_envs, 3): the policy's impact-point input."""
        return quat_rotate_inverse(self.sim.qpos[:, 3:7], self.target_pos_w - self.sim.qpos[:, 0:3])

    # -- targets ------------------------------------------------------------------------------
    def sample_targets(self, env_ids: torch.Tensor) -> None:
        """New targets for ``env_ids``: uniform box around the current net position, base-frame axes.

        With ``targets.height_band`` the height is then clamped to the spawn height +- the band, so that
        repeated draws cannot walk the target out of the legs' reach.
        """
        if len(env_ids) == 0:
            return
        u = torch.rand(len(env_ids), 3, device=self.device, generator=self.gen)
        offset_b = (2.0 * u - 1.0) * self._target_range
        quat = self.sim.qpos[env_ids, 3:7]
        target = self.net_pos_w[env_ids] + quat_rotate(quat, offset_b)
        self.target_pos_w[env_ids] = self._within_height_band(env_ids, target)
        self.time_to_impact_s[env_ids] = self.cfg.targets.announced_time_to_impact_s

    def _within_height_band(self, env_ids: torch.Tensor, target_w: torch.Tensor) -> torch.Tensor:
        """``target_w`` with its height clamped to the spawn height +- ``targets.height_band`` (if set)."""
        band = self.cfg.targets.height_band
        if band is not None:
            spawn_z = self.spawn_net_z_w[env_ids]
            target_w[:, 2] = torch.clamp(target_w[:, 2], spawn_z - band, spawn_z + band)
        return target_w

    def set_targets_w(self, env_ids: torch.Tensor, targets_w: torch.Tensor,
                      time_to_impact_s: float | None = None) -> None:
        """Put the targets of ``env_ids`` at world points ``targets_w`` (len(env_ids), 3), as a latched
        impact point would, due in ``time_to_impact_s`` (default: the task's announced time; inf: no
        ball); the observations are refreshed, so the next action already sees them."""
        targets_w = torch.as_tensor(targets_w, dtype=torch.float32, device=self.device)
        if targets_w.shape != (len(env_ids), 3):
            raise ValueError(f"targets_w must have shape ({len(env_ids)}, 3), got {tuple(targets_w.shape)}")
        if not torch.isfinite(targets_w).all():
            raise ValueError("targets_w contain NaN or inf")
        if time_to_impact_s is None:
            time_to_impact_s = self.cfg.targets.announced_time_to_impact_s
        if not time_to_impact_s >= 0:
            raise ValueError(f"time_to_impact_s must be >= 0 (inf: no ball), got {time_to_impact_s}")
        self.target_pos_w[env_ids] = targets_w
        self.time_to_impact_s[env_ids] = time_to_impact_s
        self.obs = self._compute_observations()

    def _reset_task(self, env_ids: torch.Tensor) -> None:
        self.sample_targets(env_ids)

    def _post_physics_step_callback(self) -> None:
        super()._post_physics_step_callback()
        in_flight = self.time_to_impact_s > 0
        self.time_to_impact_s.sub_(self.dt).clamp_(min=0.0)  # in place: see LeggedRobot.step
        self.impact_now.copy_(in_flight & (self.time_to_impact_s <= 0))
        if not self.targets_frozen:
            self._update_targets()

    def _update_targets(self) -> None:
        """The paper's rule: every ``resample_interval_s`` each world draws a new target with ``resample_probability``."""
        t = self.cfg.targets
        every = int(round(t.resample_interval_s / self.dt))
        due = (self.episode_length_buf % every == 0) & (self.episode_length_buf > 0)
        lucky = torch.rand(self.num_envs, device=self.device, generator=self.gen) < t.resample_probability
        self.sample_targets((due & lucky).nonzero(as_tuple=False).flatten())


@observation("impact_point_b")
def impact_point_b(env: AnymalCCatch) -> torch.Tensor:
    return env.target_pos_b


@observation("time_to_impact")
def time_to_impact(env: AnymalCCatch) -> torch.Tensor:
    """Seconds to the impact (inf while no ball flies: give the term a clip range)."""
    return env.time_to_impact_s[:, None]


def _tracking_bell(env: AnymalCCatch, sigma: float) -> torch.Tensor:
    error = torch.sum(torch.square(env.target_pos_w - env.net_pos_w), dim=1)
    return torch.exp(-error / sigma)


@reward("tracking")
def tracking(env: AnymalCCatch) -> torch.Tensor:
    return _tracking_bell(env, env.cfg.rewards.tracking_sigma)


@reward("tracking_fine")
def tracking_fine(env: AnymalCCatch) -> torch.Tensor:
    return _tracking_bell(env, env.cfg.rewards.tracking_fine_sigma)
