"""Policies as plain callables obs(N, D) -> actions(N, A): from an rsl-rl checkpoint or an ONNX file."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np
import torch

Policy = Callable[[torch.Tensor], torch.Tensor]


def actor_policy(runner, device: str) -> Policy:
    """The runner's deterministic actor on concatenated policy observations (what ONNX exports)."""
    return runner.alg.get_policy().as_onnx(verbose=False).to(device).eval()


def load_checkpoint_policy(env, runner_cfg, checkpoint: Path, device: str) -> Policy:
    """Deterministic actor of a checkpoint, called on the policy observation group."""
    from legged_catch.training.runner import make_runner

    runner = make_runner(env, runner_cfg, None, device)
    runner.load(str(checkpoint), map_location=device)
    return actor_policy(runner, device)


def load_onnx_policy(path: Path, obs_size: int) -> Policy:
    """ONNX Runtime session with input "obs" (1, obs_size), batched over worlds row by row."""
    import onnxruntime as ort

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"ONNX policy not found: {path}")
    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    shape = session.get_inputs()[0].shape
    if shape[-1] != obs_size:
        raise ValueError(f"{path} expects observations of size {shape[-1]}, the env gives {obs_size}")

    def policy(obs: torch.Tensor) -> torch.Tensor:
        x = obs.detach().cpu().numpy().astype(np.float32)
        out = np.concatenate([session.run(None, {"obs": row[None]})[0] for row in x])
        return torch.as_tensor(out, device=obs.device)

    return policy
