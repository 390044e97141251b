"""Builds the rsl-rl OnPolicyRunner for a registered task, single- or multi-process.

Under ``torchrun`` (WORLD_SIZE > 1) each process runs its own env on ``cuda:LOCAL_RANK`` and
rsl-rl averages gradients over NCCL. rsl-rl only knows NCCL on CUDA; ``Runner`` adds gloo on the
CPU so that multi-process training can be tested on machines without GPUs.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import torch
from rsl_rl.runners import OnPolicyRunner

from legged_catch.config import ConfigNode

# Keys of the runner config that are ours, not rsl-rl's.
_LOCAL_KEYS = ("max_iterations", "experiment_name")


@dataclass(frozen=True)
class ProcessGroup:
    """This process's place in a torchrun job (world_size 1 when not distributed)."""

    world_size: int = 1
    rank: int = 0
    local_rank: int = 0

    @classmethod
    def from_env(cls) -> "ProcessGroup":
        return cls(int(os.getenv("WORLD_SIZE", "1")), int(os.getenv("RANK", "0")), int(os.getenv("LOCAL_RANK", "0")))

    @property
    def distributed(self) -> bool:
        return self.world_size > 1

    @property
    def is_main(self) -> bool:
        return self.rank == 0


class Runner(OnPolicyRunner):
    """OnPolicyRunner that also runs distributed on the CPU (gloo)."""

    def _configure_multi_gpu(self) -> None:
        group = ProcessGroup.from_env()
        if not (group.distributed and str(self.device) == "cpu"):
            super()._configure_multi_gpu()
            return
        self.gpu_world_size, self.gpu_global_rank, self.gpu_local_rank = group.world_size, group.rank, group.local_rank
        self.is_distributed = True
        self.cfg["multi_gpu"] = {"global_rank": group.rank, "local_rank": group.local_rank,
                                 "world_size": group.world_size}
        if not torch.distributed.is_initialized():
            torch.distributed.init_process_group(backend="gloo", rank=group.rank, world_size=group.world_size)


def runner_dict(runner_cfg: ConfigNode) -> dict:
    cfg = runner_cfg.to_dict()
    for key in _LOCAL_KEYS:
        cfg.pop(key, None)
    return cfg


def make_runner(env, runner_cfg: ConfigNode, log_dir: Path | None, device: str) -> Runner:
    return Runner(env, runner_dict(runner_cfg), log_dir=str(log_dir) if log_dir else None, device=device)
