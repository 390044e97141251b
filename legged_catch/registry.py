"""Task registry: a name maps to (task class, env config class, runner config class, purpose).

It holds the tasks a user picks; experiment recipes are config overrides of these
(``train.py --cfg``), kept with their numbers in docs/experiments/.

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
    purpose: str  # one line for --help


class TaskRegistry:
    def __init__(self) -> None:
        self._tasks: dict[str, TaskSpec] = {}

    def register(self, name: str, task_class: type, env_cfg: type[ConfigNode], runner_cfg: type[ConfigNode],
                 purpose: str) -> None:
        if name in self._tasks:
            raise ValueError(f"task {name!r} is registered twice")
        self._tasks[name] = TaskSpec(task_class, env_cfg, runner_cfg, purpose)

    def names(self) -> list[str]:
        return sorted(self._tasks)

    def describe(self) -> str:
        """One line per task: its name and purpose (for --help)."""
        return "; ".join(f"{name}: {self._tasks[name].purpose}" for name in self.names())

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
    from legged_catch.envs.anymal_c_catch import (AnymalCCatch, AnymalCCatchCfg, AnymalCCatchFlatCfg,
                                                  AnymalCCatchPPOCfg, AnymalCCatchThrows, AnymalCCatchThrowsCfg)

    task_registry.register("anymal_c_catch", AnymalCCatch, AnymalCCatchCfg, AnymalCCatchPPOCfg,
                           "the paper's task and reward on rough ground (targets moved every 5 s on average)")
    task_registry.register("anymal_c_catch_flat", AnymalCCatch, AnymalCCatchFlatCfg, AnymalCCatchPPOCfg,
                           "the paper's task on flat ground (quicker to train and to watch)")
    task_registry.register("anymal_c_catch_throws", AnymalCCatchThrows, AnymalCCatchThrowsCfg, AnymalCCatchPPOCfg,
                           "repeated throws with a deadline and the time to impact observed (the agile policy)")


_register_builtin_tasks()


def make_env(task: str, num_envs: int, device: str = "cpu", **overrides: Any):
    """Build a registered task with ``num_envs`` worlds on ``device`` ("cpu" or "cuda:N")."""
    if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
        raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
    env_overrides = dict(overrides.pop("env", {}))
    env_overrides["num_envs"] = num_envs
    env_cfg, _ = task_registry.make_cfgs(task, {"env": env_overrides, **overrides})
    return task_registry.make_env(task, env_cfg, device)
