"""Command-line flags shared by train / play / export / evaluate (legged_gym's names)."""

from __future__ import annotations

import argparse

import torch

from legged_catch.registry import task_registry


def default_device() -> str:
    return "cuda:0" if torch.cuda.is_available() else "cpu"


def add_task_args(parser: argparse.ArgumentParser, num_envs: int | None = None,
                  num_envs_help: str = "number of parallel worlds (default: the task's, or a small CPU default)") -> None:
    parser.add_argument("--task", default="anymal_c_catch", choices=task_registry.names(), help="registered task")
    parser.add_argument("--num_envs", type=int, default=num_envs, help=num_envs_help)
    parser.add_argument("--device", default=None, help="cpu or cuda:N (default: cuda:0 if available, else cpu)")
    parser.add_argument("--seed", type=int, default=None, help="random seed (default: the config's)")


def add_checkpoint_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--load_run", default="-1", help="run folder name or path under logs/<task>/ (-1: newest)")
    parser.add_argument("--checkpoint", type=int, default=-1, help="checkpoint iteration (-1: latest)")
