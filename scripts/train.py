#!/usr/bin/env python3
"""Train the catching policy with rsl-rl PPO (legged_gym's train.py workflow).

    python scripts/train.py                                  # GPU if present, else a small CPU run
    python scripts/train.py --task anymal_c_catch --num_envs 4096 --max_iterations 300 --headless
    python scripts/train.py --resume --load_run -1           # continue the newest run
    python scripts/train.py --max_minutes 10                 # stop after 10 minutes of training
    python scripts/train.py --cfg rewards.scales.catch_bonus=6 --cfg throws.hold_s=[0.2,0.6]   # a variant
    python scripts/train.py --task anymal_c_catch_throws --init_from resources/policies/anymal_c_catch
                                                             # start from another task's policy (weights only)
    torchrun --nproc_per_node=2 scripts/train.py --num_envs 4096   # 2 GPUs, 4096 envs each

Logs, TensorBoard events, the resolved configs and checkpoints go to logs/<task>/<time>_<run>/
(written by rank 0 only). Ctrl-C (or SIGTERM) saves a checkpoint before exiting; so does the end of
--max_minutes (counted from the first iteration: model compile excluded) and of --max_wall_minutes (counted
from the start, compile included: for calls with a hard time limit). --resume continues
iteration count and optimizer state (on every rank). --init_from copies only the weights, term by term
(legged_catch/training/warm_start.py), so a task with more observation terms starts from a trained one.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path

import torch

from legged_catch.registry import task_registry
from legged_catch.training.cli import add_checkpoint_args, add_task_args, cfg_assignment, default_device
from legged_catch.training.runner import ProcessGroup, Runner, make_runner
from legged_catch.training.runs import find_checkpoint, find_run, new_run_dir, record_resume
from legged_catch.training.warm_start import warm_start

CPU_DEFAULT_ENVS, CPU_DEFAULT_ITERATIONS = 16, 5
LAUNCHED = time.time()  # --max_wall_minutes counts from here: the env build and compile included


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_task_args(p, num_envs_help="parallel worlds per process (default: the task's 4096 on a GPU, 16 on the CPU)")
    add_checkpoint_args(p)
    p.add_argument("--max_iterations", type=int, default=None,
                   help=f"PPO iterations (default: the runner config's; {CPU_DEFAULT_ITERATIONS} for the CPU default)")
    p.add_argument("--run_name", default="", help="suffix of the run folder")
    p.add_argument("--resume", action="store_true", help="resume from --load_run / --checkpoint")
    p.add_argument("--init_from", default=None, metavar="RUN",
                   help="start from the weights of this run or shipped policy folder (its --checkpoint), matched "
                        "by observation term; optimizer and iteration start fresh (not with --resume)")
    p.add_argument("--headless", action="store_true", help="accepted for legged_gym compatibility; training never renders")
    p.add_argument("--log_root", default=None, help="folder for runs (default: <repo>/logs)")
    p.add_argument("--save_interval", type=int, default=None, help="checkpoint every N iterations")
    p.add_argument("--max_minutes", type=float, default=None,
                   help="stop after this many minutes of training (compile excluded), saving a checkpoint")
    p.add_argument("--max_wall_minutes", type=float, default=None,
                   help="stop training this many minutes after the script started, env build and compile included (for calls "
                        "with a hard time limit: what follows the training still gets its time)")
    p.add_argument("--cfg", type=cfg_assignment, action="append", default=[], metavar="KEY.PATH=JSON",
                   help="override one env config value, e.g. rewards.scales.catch_bonus=6 (repeatable; "
                        "recorded in the run's env_cfg.json)")
    p.add_argument("--runner_cfg", type=cfg_assignment, action="append", default=[], metavar="KEY.PATH=JSON",
                   help="override one PPO runner config value, e.g. algorithm.entropy_coef=0.001 (repeatable; "
                        "recorded in runner_cfg.json)")
    args = p.parse_args(argv)
    if args.resume and args.init_from:
        p.error("--resume continues a run of this task; --init_from starts a new one from weights: give one")
    if args.init_from and not Path(args.init_from).is_dir():
        p.error(f"--init_from {args.init_from}: no such folder")
    for flag in ("max_minutes", "max_wall_minutes"):
        if getattr(args, flag) is not None and getattr(args, flag) <= 0:
            p.error(f"--{flag} must be > 0, got {getattr(args, flag)}")
    env_cfg, runner_cfg = task_registry.make_cfgs(args.task)
    for flag, cfg, assignments in (("--cfg", env_cfg, args.cfg), ("--runner_cfg", runner_cfg, args.runner_cfg)):
        for key, value in assignments:
            try:
                cfg.assign(key, value)
            except (KeyError, TypeError) as err:
                p.error(f"{flag} {key}: {err.args[0]}")
    return args


class TimeBudgetReached(Exception):
    """Raised by the --max_minutes alarm inside the learning loop."""


def _raise_keyboard_interrupt(signum, frame):
    raise KeyboardInterrupt


def _raise_time_budget_reached(signum, frame):
    raise TimeBudgetReached


def flush_logs(runner: Runner) -> None:
    """Write out the events of the last iterations: rsl-rl's ``stop_logging_writer`` stops only its
    W&B / Neptune writers, while TensorBoard's ``SummaryWriter`` keeps up to 10 events or 120 s queued."""
    writer = runner.logger.writer
    if writer is not None and hasattr(writer, "flush"):
        writer.flush()


def training_budget_s(args: argparse.Namespace, elapsed_s: float) -> float | None:
    """Seconds of training left by --max_minutes (from now) and --max_wall_minutes (from launch, ``elapsed_s``
    ago); None without either. At least a moment, so that a late start still saves a checkpoint."""
    limits = [args.max_minutes * 60.0] if args.max_minutes is not None else []
    if args.max_wall_minutes is not None:
        limits.append(args.max_wall_minutes * 60.0 - elapsed_s)
    return max(min(limits), 0.001) if limits else None


def train(args: argparse.Namespace) -> Runner:
    """Build env and runner from ``args``, learn, and return the runner (checkpoints on rank 0)."""
    group = ProcessGroup.from_env()
    if (args.max_minutes is not None or args.max_wall_minutes is not None) and group.distributed:
        raise SystemExit("error: --max_minutes and --max_wall_minutes are for single-process runs "
                         "(ranks would stop at different iterations)")
    device = args.device or (f"cuda:{group.local_rank}" if group.distributed and torch.cuda.is_available()
                             else default_device())
    on_cpu = device == "cpu"
    env_cfg, runner_cfg = task_registry.make_cfgs(args.task)
    for key, value in args.cfg:
        env_cfg.assign(key, value)
    for key, value in args.runner_cfg:
        runner_cfg.assign(key, value)
    env_cfg.env.num_envs = args.num_envs or (CPU_DEFAULT_ENVS if on_cpu else env_cfg.env.num_envs)
    small_default = on_cpu and not args.num_envs
    iterations = args.max_iterations or (CPU_DEFAULT_ITERATIONS if small_default else runner_cfg.max_iterations)
    if args.seed is not None:
        env_cfg.seed = runner_cfg.seed = args.seed
    env_cfg.seed += group.rank  # each process explores differently; the policy weights stay in sync
    if args.save_interval:
        runner_cfg.save_interval = args.save_interval
    torch.manual_seed(runner_cfg.seed)

    run_kw = {"root": Path(args.log_root)} if args.log_root else {}
    resume_from = find_checkpoint(find_run(args.task, args.load_run, **run_kw), args.checkpoint) if args.resume else None
    init_from = find_checkpoint(Path(args.init_from), args.checkpoint) if args.init_from else None
    log_dir = new_run_dir(args.task, args.run_name, **run_kw) if group.is_main else None
    if log_dir:
        log_dir.mkdir(parents=True, exist_ok=True)
        (log_dir / "env_cfg.json").write_text(json.dumps(env_cfg.to_dict(), indent=2))
        (log_dir / "runner_cfg.json").write_text(json.dumps(runner_cfg.to_dict(), indent=2))
        if resume_from or init_from:
            record_resume(log_dir, resume_from or init_from)
        print(f"[train] task {args.task}, {env_cfg.env.num_envs} envs x {group.world_size} process(es) on {device}, "
              f"{iterations} iterations -> {log_dir}")
    t0 = time.time()
    env = task_registry.make_env(args.task, env_cfg, device)
    runner = make_runner(env, runner_cfg, log_dir, device)
    if group.is_main:
        print(f"[train] env and runner ready in {time.time() - t0:.1f} s")
    if resume_from:
        runner.load(str(resume_from), map_location=device)
        runner.current_learning_iteration += 1
        if group.is_main:
            print(f"[train] resumed from {resume_from}; continuing at iteration {runner.current_learning_iteration}")
    if init_from:
        warm_start(runner, env, init_from)
        if group.is_main:
            print(f"[train] weights from {init_from} (matched by observation term); optimizer fresh")

    signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
    budget_s = training_budget_s(args, time.time() - LAUNCHED)
    if budget_s is not None:
        signal.signal(signal.SIGALRM, _raise_time_budget_reached)
        signal.setitimer(signal.ITIMER_REAL, budget_s)
    t1 = time.time()
    try:
        runner.learn(num_learning_iterations=iterations, init_at_random_ep_len=True)
    except (KeyboardInterrupt, TimeBudgetReached) as stop:
        if log_dir:
            path = log_dir / f"model_{runner.current_learning_iteration}.pt"
            runner.save(str(path))
            runner.logger.stop_logging_writer()
            why = "time budget reached" if isinstance(stop, TimeBudgetReached) else "interrupted"
            print(f"\n[train] {why} after {time.time() - t1:.1f} s of training: saved {path}")
        if isinstance(stop, KeyboardInterrupt):
            raise
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        flush_logs(runner)
    if group.is_main:
        print(f"[train] done: iteration {runner.current_learning_iteration} after {time.time() - t1:.1f} s of training; "
              f"sim health {env.unhealthy_counts}")
    return runner


def main(argv=None) -> int:
    try:
        train(parse_args(argv))
    except KeyboardInterrupt:
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
