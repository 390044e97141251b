"""The actuator interface the task talks to, and the registry that names the models."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, Callable

import torch

from legged_catch.named import Registry


class Actuator(ABC):
    """Batched joint drive: torques for (num_envs, num_joints) from targets and joint state.

    ``compute`` is called once per physics substep; models with memory (history buffers) keep it
    per world and clear it in ``reset`` for the worlds that restart.
    """

    def __init__(self, num_envs: int, num_joints: int, device: str | torch.device):
        self.num_envs = num_envs
        self.num_joints = num_joints
        self.device = torch.device(device)

    @abstractmethod
    def compute(self, q_target: torch.Tensor, q: torch.Tensor, qd: torch.Tensor) -> torch.Tensor:
        """Return joint torques (num_envs, num_joints) in N m."""

    def reset(self, env_ids: torch.Tensor) -> None:
        """Forget the history of the worlds in ``env_ids`` (stateless models need nothing)."""


ActuatorFactory = Callable[..., Actuator]
ACTUATORS: Registry[ActuatorFactory] = Registry("actuator")
register_actuator = ACTUATORS.register  # class decorator: selectable by name in the task config


def make_actuator(name: str, num_envs: int, num_joints: int, device: str | torch.device, **params: Any) -> Actuator:
    """Build the actuator model registered as ``name`` with its config ``params``."""
    if name not in ACTUATORS:
        raise ValueError(f"unknown actuator {name!r}; known: {sorted(ACTUATORS)}")
    return ACTUATORS[name](num_envs=num_envs, num_joints=num_joints, device=device, **params)
