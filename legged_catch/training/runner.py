"""Builds the rsl-rl OnPolicyRunner for a registered task from its runner config class."""

from __future__ import annotations

from pathlib import Path

from rsl_rl.runners import OnPolicyRunner

from legged_catch.config import ConfigNode

# Keys of the runner config that are ours, not rsl-rl's.
_LOCAL_KEYS = ("max_iterations", "experiment_name")


def runner_dict(runner_cfg: ConfigNode) -> dict:
    cfg = runner_cfg.to_dict()
    for key in _LOCAL_KEYS:
        cfg.pop(key, None)
    return cfg


def make_runner(env, runner_cfg: ConfigNode, log_dir: Path | None, device: str) -> OnPolicyRunner:
    return OnPolicyRunner(env, runner_dict(runner_cfg), log_dir=str(log_dir) if log_dir else None, device=device)
