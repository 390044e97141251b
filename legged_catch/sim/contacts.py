"""Which worlds have a given set of geoms touching the ground, from MuJoCo Warp's contact list.

Contacts of all worlds share one buffer of ``naconmax`` entries, of which the first ``nacon`` are
valid; each names its two geoms and its world.  Read it only after a physics step: a masked
``reset_data`` leaves it stale (we never call that; see ``Simulator.set_state``).
"""

from __future__ import annotations

import torch

from legged_catch.sim.simulator import Simulator


class ContactQuery:
    """Per-world flags for contacts between ``ground_geom`` and groups of robot geoms."""

    def __init__(self, sim: Simulator, ground_geom: int, groups: dict[str, list[list[int]]]):
        """``groups`` maps a name to a list of bodies' geom-id lists, e.g. {"feet": [[g_lf], [g_lh], ...]}."""
        self.sim = sim
        self.ground_geom = ground_geom
        ngeom = sim.mj_model.ngeom
        self._contact_index = torch.arange(sim.contact_geom.shape[0], device=sim.torch_device)
        self._slot: dict[str, torch.Tensor] = {}
        self._count: dict[str, int] = {}
        for name, members in groups.items():
            slot = torch.full((ngeom,), -1, dtype=torch.long, device=sim.torch_device)
            for k, geom_ids in enumerate(members):
                slot[torch.as_tensor(geom_ids, dtype=torch.long)] = k
            self._slot[name], self._count[name] = slot, len(members)

    def touching(self, name: str) -> torch.Tensor:
        """Bool (num_worlds, members) - member k of group ``name`` touches the ground in that world."""
        sim = self.sim
        n = self._count[name]
        out = torch.zeros(sim.num_worlds * n + 1, dtype=torch.bool, device=sim.torch_device)
        valid = self._contact_index < sim.nacon[0]
        g0, g1 = sim.contact_geom[:, 0].long(), sim.contact_geom[:, 1].long()
        other = torch.where(g0 == self.ground_geom, g1, torch.where(g1 == self.ground_geom, g0, -1))
        slot = torch.where(other >= 0, self._slot[name][other.clamp(min=0)], -1)
        hit = valid & (slot >= 0) & (sim.contact_dist <= 0.0)
        index = torch.where(hit, sim.contact_worldid.long() * n + slot, sim.num_worlds * n)
        out[index] = True
        return out[:-1].view(sim.num_worlds, n)
