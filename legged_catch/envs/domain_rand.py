"""Domain randomisation: per-world friction and added base mass (on the model), pushes (on the state)."""

from __future__ import annotations

import torch

from legged_catch.sim import Simulator


class DomainRandomizer:
    """Draws and applies the per-world physical parameters; keeps them for the critic."""

    def __init__(self, cfg, sim: Simulator, base_body: int, generator: torch.Generator):
        self.cfg, self.sim, self.base_body, self.gen = cfg, sim, base_body, generator
        n, dev = sim.num_worlds, sim.torch_device
        self.friction = torch.ones(n, device=dev)
        self.added_mass = torch.zeros(n, device=dev)
        self._nominal_base_mass = float(sim.field("body_mass")[0, base_body])

    def _uniform(self, n: int, low: float, high: float) -> torch.Tensor:
        return low + (high - low) * torch.rand(n, device=self.sim.torch_device, generator=self.gen)

    def randomize(self, env_ids: torch.Tensor) -> None:
        """Draw new friction and base mass for ``env_ids`` and write them into the batched model."""
        n = len(env_ids)
        if self.cfg.randomize_friction:
            self.friction[env_ids] = self._uniform(n, *self.cfg.friction_range)
            # Contact friction is the max of the two geoms': give every geom of the world the value.
            self.sim.field("geom_friction")[env_ids, :, 0] = self.friction[env_ids, None]
        if self.cfg.randomize_base_mass:
            self.added_mass[env_ids] = self._uniform(n, *self.cfg.added_mass_range)
            self.sim.field("body_mass")[env_ids, self.base_body] = self._nominal_base_mass + self.added_mass[env_ids]

    def push(self, env_ids: torch.Tensor) -> None:
        """Kick the base: set its horizontal velocity to U(-v, v), as legged_gym does."""
        if len(env_ids) == 0:
            return
        v = self.cfg.max_push_vel_xy
        self.sim.qvel[env_ids, 0:2] = self._uniform(2 * len(env_ids), -v, v).view(-1, 2)
