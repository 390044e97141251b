"""Actuator-net drive: torques of ANYmal's series-elastic drives from a trained net, batched in torch.

The net (trained by ``python -m actuator_net.train``) maps the position error q* - q and the
velocity qd of each joint, over a short history, to the joint torque. All joints of all worlds
run as one batch per physics substep; the history lives in a pre-allocated ring buffer per world
and joint, which ``reset`` zeroes for restarting worlds (zero history = at rest on target).
"""

from __future__ import annotations

from pathlib import Path

import torch

from actuator_net.artifact import DEFAULT_WEIGHTS, ActuatorNetFileError, load_net
from actuator_net.history import history_weights
from legged_catch.actuators.base import Actuator, register_actuator


@register_actuator("net")
class NetActuator(Actuator):
    """Hwangbo-style MLP over input history, or an LSTM with per-joint state.

    ``sim_dt`` must equal the sample time the net was trained at: the history offsets are in
    samples of that rate.
    """

    def __init__(self, num_envs: int, num_joints: int, device: str | torch.device,
                 weights: str | Path = DEFAULT_WEIGHTS, sim_dt: float = 0.005):
        super().__init__(num_envs, num_joints, device)
        model, self.spec, _ = load_net(weights)
        if abs(self.spec.sample_dt_s - sim_dt) > 1e-9:
            raise ActuatorNetFileError(f"actuator net {weights} was trained at dt {self.spec.sample_dt_s} s but "
                                       f"the simulation steps at {sim_dt} s; retrain it at the simulation rate")
        self.model = model.to(self.device)
        # "cuda" names no index; tensors report "cuda:0". Compare inputs with the resolved device.
        self._tensor_device = torch.empty(0, device=self.device).device
        shape = (num_envs, num_joints)
        if self.spec.architecture == "mlp":
            weights_by_lag = torch.as_tensor(history_weights(self.spec.history_offsets_s, sim_dt), dtype=torch.float32)
            length = weights_by_lag.shape[1]
            # For each position of the newest sample, the weights over the physical ring slots.
            lag_of_slot = [[(newest - slot) % length for slot in range(length)] for newest in range(length)]
            self._slot_weights = weights_by_lag[:, lag_of_slot].permute(1, 0, 2).contiguous().to(self.device)
            self._history = torch.zeros((length, *shape, 2), device=self.device)
            self._newest = 0
        else:
            lstm = self.model.lstm
            state_shape = (lstm.num_layers, num_envs * num_joints, lstm.hidden_size)
            self._state = (torch.zeros(state_shape, device=self.device), torch.zeros(state_shape, device=self.device))

    def _check(self, name: str, value: torch.Tensor) -> None:
        if value.shape != (self.num_envs, self.num_joints):
            raise ValueError(f"{name} must have shape ({self.num_envs}, {self.num_joints}), got {tuple(value.shape)}")
        if value.device != self._tensor_device:
            raise ValueError(f"{name} is on {value.device} but the actuator net runs on {self._tensor_device}")

    def compute(self, q_target: torch.Tensor, q: torch.Tensor, qd: torch.Tensor) -> torch.Tensor:
        for name, value in (("q_target", q_target), ("q", q), ("qd", qd)):
            self._check(name, value)
        with torch.no_grad():
            if self.spec.architecture == "mlp":
                self._newest = (self._newest + 1) % self._history.shape[0]
                newest = self._history[self._newest]
                newest[..., 0].copy_(q_target - q)
                newest[..., 1].copy_(qd)
                inputs = torch.einsum("os,sejc->ejco", self._slot_weights[self._newest], self._history)
                return self.model(inputs.reshape(self.num_envs, self.num_joints, -1))
            inputs = torch.stack((q_target - q, qd), dim=-1).to(torch.float32).reshape(1, -1, 2)
            torque, self._state = self.model(inputs, self._state)
            return torque.reshape(self.num_envs, self.num_joints)

    def reset(self, env_ids: torch.Tensor) -> None:
        with torch.no_grad():
            if self.spec.architecture == "mlp":
                self._history[:, env_ids] = 0.0
                return
            for state in self._state:
                state.view(state.shape[0], self.num_envs, self.num_joints, -1)[:, env_ids] = 0.0
