"""The only part of legged_catch that speaks Warp: a batched MuJoCo Warp simulation seen as torch."""

from legged_catch.sim.simulator import SimConfig, Simulator
from legged_catch.sim.contacts import ContactQuery

__all__ = ["SimConfig", "Simulator", "ContactQuery"]
