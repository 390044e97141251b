#!/usr/bin/env python3
"""Train the catching policy with rsl-rl PPO (legged_gym's train.py workflow).

    python scripts/train.py                                  # GPU if present, else a small CPU run
    python scripts/train.py --task anymal_c_catch --num_envs 4096 --max_iterations 300 --headless
    python scripts/train.py --resume --load_run -1           # continue the newest run

Logs, TensorBoard events, the resolved configs and checkpoints go to logs/<task>/<time>_<run>/.
Ctrl-C (or SIGTERM) saves a checkpoint before exiting; --resume continues iteration count and
optimizer state.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time

import torch

from legged_catch.registry import task_registry
from legged_catch.training.cli import add_checkpoint_args, add_task_args, default_device
from legged_catch.training.runner import make_runner
from legged_catch.training.runs import find_checkpoint, find_run, new_run_dir

CPU_DEFAULT_ENVS, CPU_DEFAULT_ITERATIONS = 16, 5


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_task_args(p)
    add_checkpoint_args(p)
    p.add_argument("--max_iterations", type=int, default=None, help="PPO iterations (default: the runner config's)")
    p.add_argument("--run_name", default="", help="suffix of the run folder")
    p.add_argument("--resume", action="store_true", help="resume from --load_run / --checkpoint")
    p.add_argument("--headless", action="store_true", help="accepted for legged_gym compatibility; training never renders")
    p.add_argument("--log_root", default=None, help="folder for runs (default: <repo>/logs)")
    p.add_argument("--save_interval", type=int, default=None, help="checkpoint every N iterations")
    return p.parse_args(argv)


def _raise_keyboard_interrupt(signum, frame):
    raise KeyboardInterrupt


def main(argv=None) -> int:
    args = parse_args(argv)
    device = args.device or default_device()
    on_cpu = device == "cpu"
    env_cfg, runner_cfg = task_registry.make_cfgs(args.task)
    env_cfg.env.num_envs = args.num_envs or (CPU_DEFAULT_ENVS if on_cpu else env_cfg.env.num_envs)
    iterations = args.max_iterations or (CPU_DEFAULT_ITERATIONS if on_cpu and not args.num_envs else runner_cfg.max_iterations)
    if args.seed is not None:
        env_cfg.seed = runner_cfg.seed = args.seed
    if args.save_interval:
        runner_cfg.save_interval = args.save_interval
    torch.manual_seed(runner_cfg.seed)

    from pathlib import Path
    log_root = Path(args.log_root) if args.log_root else None
    run_kw = {"root": log_root} if log_root else {}
    resume_from = None
    if args.resume:
        resume_from = find_checkpoint(find_run(args.task, args.load_run, **run_kw), args.checkpoint)
    log_dir = new_run_dir(args.task, args.run_name, **run_kw)
    log_dir.mkdir(parents=True, exist_ok=True)
    (log_dir / "env_cfg.json").write_text(json.dumps(env_cfg.to_dict(), indent=2))
    (log_dir / "runner_cfg.json").write_text(json.dumps(runner_cfg.to_dict(), indent=2))

    print(f"[train] task {args.task}, {env_cfg.env.num_envs} envs on {device}, {iterations} iterations -> {log_dir}")
    t0 = time.time()
    env = task_registry.make_env(args.task, env_cfg, device)
    print(f"[train] env ready in {time.time() - t0:.1f} s")
    runner = make_runner(env, runner_cfg, log_dir, device)
    if resume_from:
        runner.load(str(resume_from))
        print(f"[train] resumed from {resume_from} at iteration {runner.current_learning_iteration}")
        runner.current_learning_iteration += 1

    signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
    t1 = time.time()
    try:
        runner.learn(num_learning_iterations=iterations, init_at_random_ep_len=True)
    except KeyboardInterrupt:
        path = log_dir / f"model_{runner.current_learning_iteration}.pt"
        runner.save(str(path))
        print(f"\n[train] interrupted: saved {path}")
        return 130
    print(f"[train] done: {iterations} iterations in {time.time() - t1:.1f} s; health {env.unhealthy_counts}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
