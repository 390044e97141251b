"""Config classes in legged_gym's style: nested classes with defaults that subclasses override.

A variant overrides a few attributes by subclassing. ``update`` applies user overrides given as
nested dicts (``{"env": {"num_envs": 8}}``) and rejects unknown keys and wrong types with an error
that names the key, so a typo never silently falls back to a default.
"""

from __future__ import annotations

import copy
from typing import Any


class ConfigNode:
    """Instantiating a config deep-copies class attributes and instantiates nested config classes."""

    def __init__(self) -> None:
        for name in dir(type(self)):
            if name.startswith("_"):
                continue
            value = getattr(type(self), name)
            if isinstance(value, type) and issubclass(value, ConfigNode):
                setattr(self, name, value())
            elif not callable(value) and not isinstance(value, (property, staticmethod, classmethod)):
                setattr(self, name, copy.deepcopy(value))

    def keys(self) -> list[str]:
        return [k for k in vars(self) if not k.startswith("_")]

    def update(self, overrides: dict[str, Any], path: str = "") -> "ConfigNode":
        """Apply nested-dict overrides in place; raises KeyError / TypeError naming the bad key."""
        if not isinstance(overrides, dict):
            raise TypeError(f"overrides for {path or 'config'} must be a dict, got {type(overrides).__name__}")
        for key, new in overrides.items():
            where = f"{path}.{key}" if path else key
            if key not in self.keys():
                raise KeyError(f"unknown config key {where!r}; valid keys here: {sorted(self.keys())}")
            old = getattr(self, key)
            if isinstance(old, ConfigNode):
                old.update(new, where)
            else:
                setattr(self, key, _checked(where, old, new))
        return self

    def assign(self, dotted: str, value: Any, path: str = "") -> "ConfigNode":
        """Set one value by its dotted path (``rewards.scales.catch_bonus``), for command-line variants.

        A path into a dict entry sets that entry and keeps the others; unknown config keys and wrong
        types are refused as in ``update``."""
        head, _, rest = dotted.partition(".")
        where = f"{path}.{head}" if path else head
        if head not in self.keys():
            raise KeyError(f"unknown config key {where!r}; valid keys here: {sorted(self.keys())}")
        old = getattr(self, head)
        if rest and isinstance(old, ConfigNode):
            old.assign(rest, value, where)
            return self
        if rest and isinstance(old, dict):
            new = copy.deepcopy(old)
            node = new
            *parents, leaf = rest.split(".")
            for part in parents:
                if not isinstance(node.get(part), dict):
                    raise KeyError(f"config key {where}.{rest} does not name an entry of a dict")
                node = node[part]
            node[leaf] = value
            value = new
        elif rest:
            raise KeyError(f"config key {where!r} is a {type(old).__name__}; it has no {rest!r}")
        return self.update({head: value}, path)

    def to_dict(self) -> dict[str, Any]:
        return {k: (v.to_dict() if isinstance(v, ConfigNode) else copy.deepcopy(v)) for k, v in vars(self).items()
                if not k.startswith("_")}


def _checked(where: str, old: Any, new: Any) -> Any:
    """Accept ``new`` if it has the type of the default ``old`` (ints for floats, lists for tuples)."""
    if old is None or new is None:
        return new
    if isinstance(old, bool) or isinstance(new, bool):
        ok = isinstance(old, bool) and isinstance(new, bool)
    elif isinstance(old, float):
        ok = isinstance(new, (int, float))
        new = float(new) if ok else new
    elif isinstance(old, (list, tuple)):
        ok = isinstance(new, (list, tuple))
        new = type(old)(new) if ok else new
    else:
        ok = isinstance(new, type(old))
    if not ok:
        raise TypeError(f"config key {where!r} expects {type(old).__name__}, got {type(new).__name__} ({new!r})")
    return new
