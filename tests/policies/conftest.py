"""Helpers shared by the shipped policies' tests (the tracker's and the catcher's)."""

from __future__ import annotations

from pathlib import Path

import torch

from legged_catch.registry import task_registry
from legged_catch.training.policies import load_checkpoint_policy, load_onnx_policy
from legged_catch.training.runs import find_checkpoint

SHIPPED_FILES = {"model.pt", "policy.onnx", "policy.json", "metrics.json", "learning_curve.png", "env_cfg.json"}


def reset_seeded(env) -> None:
    """Every world restarts, seeded: the test does not depend on what ran before."""
    torch.manual_seed(0)
    env.gen.manual_seed(0)
    env.reset_idx(torch.arange(env.num_envs))
    env._refresh_state()
    env.obs = env._compute_observations()


def assert_checkpoint_and_onnx_agree(env, task: str, folder: Path) -> None:
    """play.py / evaluate_tracking.py load the folder's model.pt; the robot runs policy.onnx: same actions."""
    _, runner_cfg = task_registry.make_cfgs(task)
    checkpoint = find_checkpoint(folder)
    assert checkpoint == folder / "model.pt"
    torch_policy = load_checkpoint_policy(env, runner_cfg, checkpoint, "cpu")
    obs = env.get_observations()["policy"]
    onnx_policy = load_onnx_policy(folder / "policy.onnx", obs.shape[1])
    with torch.no_grad():
        assert torch.max(torch.abs(torch_policy(obs) - onnx_policy(obs))).item() < 1e-5
