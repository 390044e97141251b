"""The catching task as a catch is: wait still, a throw due at a deadline, hold, and again.

The paper's task (task.py) moves the target every 5 s on average and pays for tracking it at every
step, so most of its return is earned by holding still, and nothing says when the ball arrives. Here
each episode is a series of throws. While it waits the robot sees its own net as the target and no
ball (the runner's input before a latch); then a target is drawn around the net with a time to
impact of a few tenths of a second, which the policy observes; after the impact the target holds
for a while, then the next wait begins. The reward pays for the net at the target near and after
the deadline, a bonus inside the net's radius at the impact, and speed towards the target before it.
"""

from __future__ import annotations

from enum import IntEnum

import torch

from legged_catch.envs.anymal_c_catch.config import AnymalCCatchThrowsCfg
from legged_catch.envs.anymal_c_catch.task import AnymalCCatch
from legged_catch.envs.rewards import reward
from legged_catch.envs.torch_math import quat_rotate


class Phase(IntEnum):
    WAIT = 0   # no ball: the target is the net itself
    THROW = 1  # a ball in flight: the target is its impact point, due in time_to_impact_s
    HOLD = 2   # after the impact: keep the net where the ball came


class AnymalCCatchThrows(AnymalCCatch):
    cfg: AnymalCCatchThrowsCfg

    def _init_buffers(self) -> None:
        super()._init_buffers()
        self.phase = torch.full((self.num_envs,), int(Phase.WAIT), dtype=torch.long, device=self.device)
        self.phase_left_s = torch.zeros(self.num_envs, device=self.device)
        # The time to impact at which this throw's target is corrected (-1: never).
        self.correction_at_s = torch.full((self.num_envs,), -1.0, device=self.device)
        c = self.cfg.throws.correction_m
        self._correction_range = torch.tensor([0.0, c, 0.5 * c], device=self.device)

    def _uniform(self, n: int, bounds: list[float]) -> torch.Tensor:
        lo, hi = bounds
        return lo + (hi - lo) * torch.rand(n, device=self.device, generator=self.gen)

    def _start_wait(self, env_ids: torch.Tensor) -> None:
        self.phase[env_ids] = int(Phase.WAIT)
        self.phase_left_s[env_ids] = self._uniform(len(env_ids), self.cfg.throws.wait_s)
        self.target_pos_w[env_ids] = self.net_pos_w[env_ids]
        self.time_to_impact_s[env_ids] = torch.inf

    def _start_throw(self, env_ids: torch.Tensor) -> None:
        self.sample_targets(env_ids)
        self.phase[env_ids] = int(Phase.THROW)
        self.time_to_impact_s[env_ids] = self._uniform(len(env_ids), self.cfg.throws.time_to_impact_s)
        probability = self.cfg.throws.correction_probability
        if probability > 0:  # no draws otherwise: the default task's random stream stays as it was
            corrected = torch.rand(len(env_ids), device=self.device, generator=self.gen) < probability
            at_s = self._uniform(len(env_ids), self.cfg.throws.correction_at_s)
            self.correction_at_s[env_ids] = torch.where(corrected, at_s, torch.full_like(at_s, -1.0))

    def _correct_targets(self) -> None:
        """Move the targets whose correction is due, once, by a uniform offset in base-frame axes."""
        if not self.cfg.throws.correction_probability > 0:
            return  # none is due: skip the device sync of nonzero()
        due = ((self.phase == Phase.THROW) & (self.time_to_impact_s <= self.correction_at_s)).nonzero().flatten()
        if len(due) == 0:
            return
        u = torch.rand(len(due), 3, device=self.device, generator=self.gen)
        offset_w = quat_rotate(self.sim.qpos[due, 3:7], (2.0 * u - 1.0) * self._correction_range)
        self.target_pos_w[due] = self._within_height_band(due, self.target_pos_w[due] + offset_w)
        self.correction_at_s[due] = -1.0

    def _start_hold(self, env_ids: torch.Tensor) -> None:
        self.phase[env_ids] = int(Phase.HOLD)
        self.phase_left_s[env_ids] = self._uniform(len(env_ids), self.cfg.throws.hold_s)

    def _reset_task(self, env_ids: torch.Tensor) -> None:
        self._start_wait(env_ids)

    def _update_targets(self) -> None:
        """Advance each world's throw cycle; a waiting robot's target follows its own net."""
        self.phase_left_s -= self.dt
        hold_over = (self.phase == Phase.HOLD) & (self.phase_left_s <= 0)
        wait_over = (self.phase == Phase.WAIT) & (self.phase_left_s <= 0)
        self._start_hold(self.impact_now.nonzero(as_tuple=False).flatten())
        self._start_wait(hold_over.nonzero(as_tuple=False).flatten())
        self._start_throw(wait_over.nonzero(as_tuple=False).flatten())
        self._correct_targets()
        waiting = self.phase == Phase.WAIT
        self.target_pos_w[waiting] = self.net_pos_w[waiting]

    def set_targets_w(self, env_ids: torch.Tensor, targets_w: torch.Tensor,
                      time_to_impact_s: float | None = None) -> None:
        super().set_targets_w(env_ids, targets_w, time_to_impact_s)
        in_flight = bool(torch.isfinite(self.time_to_impact_s[env_ids]).all())
        self.correction_at_s[env_ids] = -1.0  # a point set by hand stays where it was put
        self.phase[env_ids] = int(Phase.THROW if in_flight else Phase.WAIT)


def _distance(env: AnymalCCatchThrows) -> torch.Tensor:
    return torch.linalg.norm(env.target_pos_w - env.net_pos_w, dim=1)


@reward("throw_tracking_wide")
def throw_tracking_wide(env: AnymalCCatchThrows) -> torch.Tensor:
    """A wide kernel while a ball flies and after: it pulls from far away, where exp(-10 d^2) is flat."""
    return (env.phase != Phase.WAIT) * (1.0 - torch.tanh(_distance(env) / env.cfg.rewards.tracking_wide_m))


@reward("throw_tracking_tight")
def throw_tracking_tight(env: AnymalCCatchThrows) -> torch.Tensor:
    """A tight kernel from just before the impact on: the net must be on the point, not 7 cm off."""
    r = env.cfg.rewards
    due = (env.phase == Phase.HOLD) | ((env.phase == Phase.THROW) & (env.time_to_impact_s <= r.tight_window_s))
    return due * (1.0 - torch.tanh(_distance(env) / r.tracking_tight_m))


@reward("catch_bonus")
def catch_bonus(env: AnymalCCatchThrows) -> torch.Tensor:
    """Once per throw, at the impact: 1 with the net on the point, 0 at the net's radius and beyond.

    Divided by dt, so that its weight is the bonus per catch, not per second."""
    inside = (1.0 - _distance(env) / env.cfg.rewards.catch_radius_m).clamp(min=0.0)
    return env.impact_now * inside / env.dt


@reward("throw_approach")
def throw_approach(env: AnymalCCatchThrows) -> torch.Tensor:
    """The net's speed towards the target before the impact, as a share of approach_speed_mps (-1..1)."""
    r = env.cfg.rewards
    to_target = env.target_pos_w - env.net_pos_w
    distance = torch.linalg.norm(to_target, dim=1)
    speed = torch.sum(env.net_vel_w * to_target, dim=1) / distance.clamp(min=1e-6)
    far = (env.phase == Phase.THROW) & (distance > r.tracking_tight_m)
    return far * (speed / r.approach_speed_mps).clamp(-1.0, 1.0)


@reward("wait_stance")
def wait_stance(env: AnymalCCatchThrows) -> torch.Tensor:
    """Back to the nominal stance between throws, ready for the next one (and a steady camera)."""
    deviation = torch.sum(torch.square(env.dof_pos - env.default_dof_pos), dim=1)
    return (env.phase == Phase.WAIT) * torch.exp(-deviation / env.cfg.rewards.stance_sigma)


@reward("wait_still")
def wait_still(env: AnymalCCatchThrows) -> torch.Tensor:
    """Base turning rate while waiting: the camera rides on the base and must see the ball come."""
    return (env.phase == Phase.WAIT) * torch.sum(torch.square(env.base_ang_vel), dim=1)
