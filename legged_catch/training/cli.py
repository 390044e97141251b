"""Command-line flags shared by train / play / export / evaluate (legged_gym's names)."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch

from legged_catch.onboard.policy_metadata import load_metadata
from legged_catch.registry import task_registry
from legged_catch.training.policies import Policy, load_checkpoint_policy, load_onnx_policy
from legged_catch.training.runs import LOG_ROOT, find_checkpoint, find_run


def default_device() -> str:
    return "cuda:0" if torch.cuda.is_available() else "cpu"


def step_progress(label: str, fraction: float = 0.1) -> Callable[[int, int], None]:
    """A callback ``(step, steps)`` that prints a line at every ``fraction`` of the steps (long evaluations)."""
    def report(step: int, steps: int) -> None:
        if step == steps or step % max(1, int(steps * fraction)) == 0:
            print(f"[{label}] step {step}/{steps}", flush=True)
    return report


def add_task_args(parser: argparse.ArgumentParser, num_envs: int | None = None,
                  num_envs_help: str = "number of parallel worlds (default: the task's, or a small CPU default)") -> None:
    parser.add_argument("--task", default="anymal_c_catch", choices=task_registry.names(),
                        help=f"registered task ({task_registry.describe()})")
    parser.add_argument("--num_envs", type=int, default=num_envs, help=num_envs_help)
    parser.add_argument("--device", default=None, help="cpu or cuda:N (default: cuda:0 if available, else cpu)")
    parser.add_argument("--seed", type=int, default=None, help="random seed (default: the config's)")


def cfg_assignment(text: str) -> tuple[str, Any]:
    """``--cfg rewards.scales.catch_bonus=6`` as (dotted key, value); the value is JSON (a bare word is a
    string). ``ConfigNode.assign`` then refuses unknown keys and wrong types, naming the key."""
    key, sep, raw = text.partition("=")
    if not sep or not key or any(not part for part in key.split(".")):
        raise argparse.ArgumentTypeError(f"expected KEY.PATH=VALUE, got {text!r}")
    try:
        return key, json.loads(raw)
    except json.JSONDecodeError:
        return key, raw


def add_checkpoint_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--load_run", default="-1", help="run folder name or path under logs/<task>/ (-1: newest)")
    parser.add_argument("--checkpoint", type=int, default=-1, help="checkpoint iteration (-1: latest)")


def add_policy_source_args(parser: argparse.ArgumentParser) -> None:
    """Which policy an evaluation runs: a run's checkpoint (legged_gym's flags) or an ONNX file."""
    add_checkpoint_args(parser)
    parser.add_argument("--log_root", default=str(LOG_ROOT))
    parser.add_argument("--onnx", default=None, help="evaluate this ONNX policy instead of a checkpoint")


def evaluation_env_and_policy(args: argparse.Namespace, overrides: dict) -> tuple[object, Policy, str, str]:
    """The env of ``args.task`` (config ``overrides``, plus ``--num_envs`` and ``--seed``) and the policy the
    flags name; returns (env, policy, where the policy came from, device)."""
    device = args.device or default_device()
    overrides = {**overrides, "env": {**overrides.get("env", {}), "num_envs": args.num_envs}}
    if args.seed is not None:
        overrides["seed"] = args.seed
    if args.onnx:  # the env computes what the policy was trained to observe, whichever task draws the targets
        overrides["observations"] = {"policy": [term.name for term in load_metadata(args.onnx).observation]}
    env_cfg, runner_cfg = task_registry.make_cfgs(args.task, overrides)
    env = task_registry.make_env(args.task, env_cfg, device)
    if args.onnx:
        return env, load_onnx_policy(Path(args.onnx), env.obs_groups["policy"].size), args.onnx, device
    checkpoint = find_checkpoint(find_run(args.task, args.load_run, root=Path(args.log_root)), args.checkpoint)
    return env, load_checkpoint_policy(env, runner_cfg, checkpoint, device), str(checkpoint), device
