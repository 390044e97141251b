"""Ideal PD drive with a torque limit: legged_gym's fallback when no actuator net is used."""

from __future__ import annotations

import torch

from legged_catch.actuators.base import Actuator, register_actuator


@register_actuator("pd")
class PDActuator(Actuator):
    """tau = kp (q* - q) - kd qd, clipped to +-torque_limit."""

    def __init__(self, num_envs: int, num_joints: int, device, kp: float = 80.0, kd: float = 2.0,
                 torque_limit: float = 80.0):
        super().__init__(num_envs, num_joints, device)
        if kp < 0 or kd < 0 or torque_limit <= 0:
            raise ValueError(f"PD gains must be >= 0 and the torque limit > 0 (got kp={kp}, kd={kd}, "
                             f"torque_limit={torque_limit})")
        self.kp, self.kd, self.torque_limit = kp, kd, torque_limit

    def compute(self, q_target: torch.Tensor, q: torch.Tensor, qd: torch.Tensor) -> torch.Tensor:
        tau = self.kp * (q_target - q) - self.kd * qd
        return tau.clamp(-self.torque_limit, self.torque_limit)
