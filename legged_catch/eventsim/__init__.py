"""Event-camera simulator: thrown balls seen by the robot's moving front camera, with ground truth.

Entry points: ``simulate_throw(SimulationConfig(), seed)`` -> (``Recording``, stats), and
``Recording.save`` / ``Recording.load`` for the npz file format (see ``recording``).
No torch or warp here: this runs next to the perception code on the robot PC.
"""

from legged_catch.eventsim.recording import Recording
from legged_catch.eventsim.simulator import SimulationConfig, simulate_throw

__all__ = ["Recording", "SimulationConfig", "simulate_throw"]
