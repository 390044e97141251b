"""legged_catch: train, export and run an event-based catching policy for ANYmal C.

The package root stays light: importing ``legged_catch.perception`` or ``legged_catch.onboard``
must not pull in torch or warp (they run on the robot PC), so the simulation entry points are
imported lazily.
"""

from __future__ import annotations

from pathlib import Path

ROOT_DIR = Path(__file__).resolve().parent.parent
RESOURCES_DIR = ROOT_DIR / "resources"

__all__ = ["ROOT_DIR", "RESOURCES_DIR", "make_env", "task_registry"]


def __getattr__(name: str):
    if name in ("make_env", "task_registry"):
        from legged_catch import registry

        return getattr(registry, name)
    raise AttributeError(f"module 'legged_catch' has no attribute {name!r}")
