"""The two actuator-net architectures: Hwangbo's history MLP and a small per-joint LSTM.

Both take raw physical inputs (position error in rad, velocity in rad/s) and return torque in
N m; the input and output scales are fixed buffers filled from the JSON, so training, evaluation
and the env runtime all run the same forward pass.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

ACTIVATIONS = {"softsign": nn.Softsign, "tanh": nn.Tanh, "elu": nn.ELU}


class ActuatorMLP(nn.Module):
    """Torque from the position errors and velocities at a few history offsets (Hwangbo 2019)."""

    def __init__(self, input_scale: Sequence[float], output_scale: float, hidden_sizes: Sequence[int] = (32, 32),
                 activation: str = "softsign"):
        super().__init__()
        if activation not in ACTIVATIONS:
            raise ValueError(f"unknown activation {activation!r}; known: {sorted(ACTIVATIONS)}")
        self.register_buffer("input_scale", torch.as_tensor(input_scale, dtype=torch.float32), persistent=False)
        self.register_buffer("output_scale", torch.tensor(float(output_scale)), persistent=False)
        layers: list[nn.Module] = []
        width = len(input_scale)
        for hidden in hidden_sizes:
            layers += [nn.Linear(width, hidden), ACTIVATIONS[activation]()]
            width = hidden
        layers.append(nn.Linear(width, 1))
        self.layers = nn.Sequential(*layers)

    def forward(self, inputs: torch.Tensor) -> torch.Tensor:
        """(..., inputs) physical units -> (...) torque in N m."""
        return self.layers(inputs / self.input_scale).squeeze(-1) * self.output_scale


class ActuatorLSTM(nn.Module):
    """Torque from the current position error and velocity, with memory in the LSTM state."""

    def __init__(self, input_scale: Sequence[float], output_scale: float, hidden_size: int = 8, num_layers: int = 2):
        super().__init__()
        self.register_buffer("input_scale", torch.as_tensor(input_scale, dtype=torch.float32), persistent=False)
        self.register_buffer("output_scale", torch.tensor(float(output_scale)), persistent=False)
        self.lstm = nn.LSTM(len(input_scale), hidden_size, num_layers)
        self.head = nn.Linear(hidden_size, 1)

    def forward(self, inputs: torch.Tensor, state: tuple[torch.Tensor, torch.Tensor] | None = None
                ) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
        """(time, batch, inputs) -> torque (time, batch) in N m and the final (h, c)."""
        features, state = self.lstm(inputs / self.input_scale, state)
        return self.head(features).squeeze(-1) * self.output_scale, state
