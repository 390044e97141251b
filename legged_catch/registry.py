"""Task registry: a name maps to (task class, env config class, runner config class).

``make_env("anymal_c_catch", num_envs=8, device="cpu", terrain={"kind": "flat"})`` builds a task
with nested-dict overrides; unknown keys and wrong types are errors that name the key.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from legged_catch.config import ConfigNode


@dataclass(frozen=True)
class TaskSpec:
    task_class: type
    env_cfg: type[ConfigNode]
    runner_cfg: type[ConfigNode]


class TaskRegistry:
    def __init__(self) -> None:
        self._tasks: dict[str, TaskSpec] = {}

    def register(self, name: str, task_class: type, env_cfg: type[ConfigNode], runner_cfg: type[ConfigNode]) -> None:
        if name in self._tasks:
            raise ValueError(f"task {name!r} is registered twice")
        self._tasks[name] = TaskSpec(task_class, env_cfg, runner_cfg)

    def names(self) -> list[str]:
        return sorted(self._tasks)

    def get(self, name: str) -> TaskSpec:
        if name not in self._tasks:
            raise KeyError(f"unknown task {name!r}; registered tasks: {self.names()}")
        return self._tasks[name]

    def make_cfgs(self, name: str, overrides: dict[str, Any] | None = None) -> tuple[ConfigNode, ConfigNode]:
        spec = self.get(name)
        env_cfg = spec.env_cfg()
        env_cfg.update(overrides or {})
        return env_cfg, spec.runner_cfg()

    def make_env(self, name: str, env_cfg: ConfigNode, device: str):
        return self.get(name).task_class(env_cfg, device)


task_registry = TaskRegistry()


def _register_builtin_tasks() -> None:
    from legged_catch.envs.anymal_c_catch import (AnymalCCatch, AnymalCCatchThrows, AnymalCCatchThrowsCfg, AnymalCCatchAgileCfg, AnymalCCatchCautiousCfg,
                                                  AnymalCCatchCfg, AnymalCCatchFlatCfg, AnymalCCatchPPOCfg,
                                                  AnymalCCatchQuickCfg, AnymalCCatchSharpCfg, AnymalCCatchSteadyPPOCfg,
                                                  AnymalCCatchWithinReachCfg)

    task_registry.register("anymal_c_catch", AnymalCCatch, AnymalCCatchCfg, AnymalCCatchPPOCfg)
    task_registry.register("anymal_c_catch_flat", AnymalCCatch, AnymalCCatchFlatCfg, AnymalCCatchPPOCfg)
    task_registry.register("anymal_c_catch_sharp", AnymalCCatch, AnymalCCatchSharpCfg, AnymalCCatchPPOCfg)
    task_registry.register("anymal_c_catch_agile", AnymalCCatch, AnymalCCatchAgileCfg, AnymalCCatchPPOCfg)
    task_registry.register("anymal_c_catch_cautious", AnymalCCatch, AnymalCCatchCautiousCfg, AnymalCCatchPPOCfg)
    task_registry.register("anymal_c_catch_within_reach", AnymalCCatch, AnymalCCatchWithinReachCfg,
                           AnymalCCatchPPOCfg)
    task_registry.register("anymal_c_catch_quick", AnymalCCatch, AnymalCCatchQuickCfg, AnymalCCatchPPOCfg)
    task_registry.register("anymal_c_catch_steady", AnymalCCatch, AnymalCCatchCfg, AnymalCCatchSteadyPPOCfg)
    task_registry.register("anymal_c_catch_throws", AnymalCCatchThrows, AnymalCCatchThrowsCfg, AnymalCCatchPPOCfg)


_register_builtin_tasks()


def make_env(task: str, num_envs: int, device: str = "cpu", **overrides: Any):
    """Build a registered task with ``num_envs`` worlds on ``device`` ("cpu" or "cuda:N")."""
    if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
        raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
    env_overrides = dict(overrides.pop("env", {}))
    env_overrides["num_envs"] = num_envs
    env_cfg, _ = task_registry.make_cfgs(task, {"env": env_overrides, **overrides})
    return task_registry.make_env(task, env_cfg, device)
