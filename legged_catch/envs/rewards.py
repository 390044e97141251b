"""Reward terms by name, and their weighted sum with per-episode logging.

Weights are per second and multiplied by the policy period, as in legged_gym, so they do not
change meaning with the control rate. Each term's episode sum is logged as ``Episode_Reward/<name>``.
A termination penalty is charged once per fall, after the positive clip (legged_gym's order), so
clipping cannot hide it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable

import torch

from legged_catch.named import Registry

if TYPE_CHECKING:
    from legged_catch.envs.legged_robot import LeggedRobot

RewardFn = Callable[["LeggedRobot"], torch.Tensor]
REWARDS: Registry[RewardFn] = Registry("reward term")
reward = REWARDS.register


class RewardManager:
    """Sums the non-zero-weight terms each step and keeps their per-episode sums."""

    def __init__(self, weights: dict[str, float], dt: float, num_envs: int, device: torch.device,
                 only_positive: bool, termination_penalty: float = 0.0):
        REWARDS.require(weights)
        if termination_penalty < 0.0:
            raise ValueError(f"termination_penalty is subtracted, so give it >= 0, got {termination_penalty}")
        self.weights = {k: float(w) * dt for k, w in weights.items() if w != 0.0}
        self.only_positive = only_positive
        self.termination_penalty = float(termination_penalty)
        names = list(self.weights) + (["termination"] if self.termination_penalty else [])
        self.episode_sums = {k: torch.zeros(num_envs, device=device) for k in names}

    def compute(self, env: "LeggedRobot", terminated: torch.Tensor) -> torch.Tensor:
        """This step's reward; ``terminated`` marks worlds whose episode ended by a fall."""
        total = torch.zeros(env.num_envs, device=env.device)
        for name, weight in self.weights.items():
            value = REWARDS[name](env) * weight
            total += value
            self.episode_sums[name] += value
        if self.only_positive:
            total = total.clamp(min=0.0)
        if self.termination_penalty:
            penalty = terminated.float() * -self.termination_penalty
            total += penalty
            self.episode_sums["termination"] += penalty
        return total

    def pop_episode_logs(self, env_ids: torch.Tensor, episode_length_s: float) -> dict[str, torch.Tensor]:
        """Mean per-second reward of each term over the finished episodes, then zero their sums."""
        logs = {}
        for name, sums in self.episode_sums.items():
            logs[f"Episode_Reward/{name}"] = torch.mean(sums[env_ids]) / episode_length_s
            sums[env_ids] = 0.0
        return logs


# -- terms shared by legged tasks (paper's penalties) -----------------------------------------
@reward("lin_vel_z")
def lin_vel_z(env: "LeggedRobot") -> torch.Tensor:
    return torch.square(env.base_lin_vel[:, 2])


@reward("ang_vel_xy")
def ang_vel_xy(env: "LeggedRobot") -> torch.Tensor:
    return torch.sum(torch.square(env.base_ang_vel[:, :2]), dim=1)


@reward("dof_vel")
def dof_vel(env: "LeggedRobot") -> torch.Tensor:
    return torch.sum(torch.square(env.dof_vel), dim=1)


@reward("dof_acc")
def dof_acc(env: "LeggedRobot") -> torch.Tensor:
    return torch.sum(torch.square((env.dof_vel - env.last_dof_vel) / env.dt), dim=1)


@reward("torques")
def torques(env: "LeggedRobot") -> torch.Tensor:
    return torch.sum(torch.square(env.torques), dim=1)


@reward("action_rate")
def action_rate(env: "LeggedRobot") -> torch.Tensor:
    return torch.sum(torch.square(env.last_actions - env.actions), dim=1)


@reward("orientation")
def orientation(env: "LeggedRobot") -> torch.Tensor:
    return torch.sum(torch.square(env.projected_gravity[:, :2]), dim=1)
