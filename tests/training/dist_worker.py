"""torchrun target for the multi-process test: trains via scripts/train.py's train() and dumps the policy."""

from __future__ import annotations

import sys
from pathlib import Path

import torch

from tests.scripts.conftest import load_script
from legged_catch.training.runner import ProcessGroup

if __name__ == "__main__":
    out = Path(sys.argv[1])
    train = load_script("train")
    runner = train.train(train.parse_args(sys.argv[2:]))
    rank = ProcessGroup.from_env().rank
    torch.save(runner.alg.get_policy().state_dict(), out / f"policy_rank{rank}.pt")
    torch.distributed.destroy_process_group()
