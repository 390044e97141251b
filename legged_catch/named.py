"""Name -> object registries filled by decorators (observation terms, reward terms, actuators).

Configs refer to these pieces by name; a duplicate registration or an unknown name is an error
that lists the known names, so a typo in a config never selects a default silently.
"""

from __future__ import annotations

from typing import Callable, Generic, TypeVar

T = TypeVar("T")


class Registry(dict, Generic[T]):
    def __init__(self, kind: str):
        super().__init__()
        self.kind = kind

    def register(self, name: str) -> Callable[[T], T]:
        """Decorator that registers its target under ``name``."""

        def wrap(obj: T) -> T:
            if name in self:
                raise ValueError(f"{self.kind} {name!r} is registered twice")
            self[name] = obj
            return obj

        return wrap

    def require(self, names) -> None:
        """Raise KeyError naming every unknown entry of ``names``."""
        unknown = sorted(set(names) - set(self))
        if unknown:
            raise KeyError(f"unknown {self.kind}s {unknown}; known: {sorted(self)}")
