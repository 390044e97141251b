"""Joint actuators: map joint position targets and joint state to torques, batched in torch.

Every actuator model implements :class:`Actuator`; the task picks one by name through
:data:`ACTUATORS` (``"pd"`` or ``"net"``), so a new model is one registry entry.
"""

from legged_catch.actuators.base import ACTUATORS, Actuator, make_actuator, register_actuator
from legged_catch.actuators import net as _net  # noqa: F401  (registers "net")
from legged_catch.actuators import pd as _pd  # noqa: F401  (registers "pd")

__all__ = ["ACTUATORS", "Actuator", "make_actuator", "register_actuator"]
