"""Two processes (gloo on the CPU) train a tiny env and end with identical policy weights."""

from __future__ import annotations

import os
import subprocess
import sys

import torch

from legged_catch import ROOT_DIR


def test_two_process_training_keeps_policies_identical(tmp_path):
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2",
           str(ROOT_DIR / "tests" / "training" / "dist_worker.py"), str(tmp_path),
           "--num_envs", "4", "--max_iterations", "2", "--device", "cpu", "--log_root", str(tmp_path / "logs"),
           "--run_name", "dist"]
    env = {**os.environ, "PYTHONPATH": str(ROOT_DIR), "OMP_NUM_THREADS": "1"}
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=400, cwd=ROOT_DIR)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    a = torch.load(tmp_path / "policy_rank0.pt")
    b = torch.load(tmp_path / "policy_rank1.pt")
    assert a.keys() == b.keys()
    # The ranks step differently seeded envs, so only synchronised updates keep the weights equal.
    for key in a:
        assert torch.equal(a[key], b[key]), key
    runs = list((tmp_path / "logs" / "anymal_c_catch").glob("*_dist"))
    assert len(runs) == 1 and (runs[0] / "model_1.pt").is_file()  # only rank 0 writes the run folder
