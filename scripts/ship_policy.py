#!/usr/bin/env python3
"""Package a trained run as the shipped policy: checkpoint, ONNX + metadata, metrics, learning curve.

    python scripts/train.py --num_envs 4096 --max_iterations 1000 --seed 1 --run_name shipped
    python scripts/ship_policy.py --load_run -1      # -> resources/policies/anymal_c_catch (named after --task)

Writes into --out: model.pt (the checkpoint), policy.onnx and policy.json (checked against torch
like export_onnx.py), metrics.json (the tracking evaluation of evaluate_tracking.py on --eval_envs
envs, plus iterations and training time from the TensorBoard events of the run and of the runs it was
resumed from; for a fine-tune of a shipped policy, that policy's record under fine_tuned_from, and the
training time of both) and learning_curve.png.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from legged_catch import RESOURCES_DIR
from legged_catch.registry import task_registry
from legged_catch.training.cli import add_checkpoint_args, default_device, step_progress
from legged_catch.training.curves import iterations_trained, load_run_scalars, plot
from legged_catch.training.export import ONNX_TOLERANCE, export_policy
from legged_catch.training.policies import actor_policy
from legged_catch.training.reach import step_response
from legged_catch.training.runner import make_runner
from legged_catch.training.runs import (LOG_ROOT, SHIPPED_CHECKPOINT, SHIPPED_METRICS, find_checkpoint, find_run,
                                        shipped_origin)
from legged_catch.training.tracking import evaluate


# The jumps a catch needs (issue 19): 0.5 and 0.6 m to either side, 0.1 m up and 0.2 m down, announced as an
# impact 0.15 s ahead (the shortest the throws task trains: as fast as it can) to policies that observe it.
REACH_OFFSETS_B = [(0.0, y, 0.0) for y in (0.5, -0.5, 0.6, -0.6)] + [(0.0, 0.0, 0.1), (0.0, 0.0, -0.2)]
REACH_TIME_TO_IMPACT_S = 0.15


def training_record(scalars: dict, origin: dict | None) -> dict:
    """Iterations and seconds of the whole training: a fine-tune adds its own to the shipped policy's.

    ``scalars``: ``load_run_scalars`` of the run; ``origin``: the metrics of the shipped policy it fine-tunes.
    """
    record = {}
    if scalars:
        record["training_iterations"] = iterations_trained(scalars)  # a fine-tune's iterations continue the count
    if "Train/mean_reward/time" in scalars:  # rsl-rl logs this series against seconds of training
        record["training_wall_time_s"] = float(max(scalars["Train/mean_reward/time"][0]))
    if origin is not None:
        record["fine_tuned_from"] = {key: origin.get(key) for key in
                                     ("run", "checkpoint", "task", "training_iterations", "training_wall_time_s")}
        if "training_wall_time_s" in record and origin.get("training_wall_time_s") is not None:
            record["training_wall_time_s"] += origin["training_wall_time_s"]
    return record


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="anymal_c_catch", choices=task_registry.names(), help="task the run trained on")
    p.add_argument("--eval_task", default=None, choices=task_registry.names(),
                   help="task whose targets the tracking evaluation draws (default: --task), observed as --task does")
    add_checkpoint_args(p)
    p.add_argument("--log_root", default=str(LOG_ROOT))
    p.add_argument("--out", default=None, help="folder to write (default: resources/policies/<task>)")
    p.add_argument("--device", default=None)
    p.add_argument("--eval_envs", type=int, default=1024,
                   help=f"worlds for the tracking and reach evaluations (at least {len(REACH_OFFSETS_B)})")
    args = p.parse_args(argv)
    if args.eval_envs < len(REACH_OFFSETS_B):
        p.error(f"--eval_envs must be at least {len(REACH_OFFSETS_B)}, one world per reach jump; got {args.eval_envs}")
    device = args.device or default_device()
    run = find_run(args.task, args.load_run, root=Path(args.log_root))
    ckpt = find_checkpoint(run, args.checkpoint)
    out = Path(args.out) if args.out else RESOURCES_DIR / "policies" / args.task
    out.mkdir(parents=True, exist_ok=True)

    eval_task = args.eval_task or args.task
    train_cfg, runner_cfg = task_registry.make_cfgs(args.task)
    # The eval task's targets, observed as the policy was trained to observe them.
    env_cfg, _ = task_registry.make_cfgs(eval_task, {"env": {"num_envs": args.eval_envs},
                                                     "domain_rand": {"push_robots": False},
                                                     "observations": {"policy": train_cfg.observations.policy}})
    env = task_registry.make_env(eval_task, env_cfg, device)
    runner = make_runner(env, runner_cfg, None, device)
    runner.load(str(ckpt), map_location=device)
    shutil.copy(ckpt, out / SHIPPED_CHECKPOINT)
    if (run / "env_cfg.json").is_file():  # the training config: what train.py --init_from and play read
        shutil.copy(run / "env_cfg.json", out / "env_cfg.json")
    onnx_path, diff = export_policy(runner, env, args.task, out)
    print(f"exported {onnx_path}: max abs difference onnxruntime vs torch {diff:.3e}")
    if diff >= ONNX_TOLERANCE:
        print("error: ONNX output differs from torch beyond tolerance", file=sys.stderr)
        return 1

    policy = actor_policy(runner, device)
    metrics = evaluate(env, policy, on_step=step_progress("ship_policy: tracking"))
    metrics.pop("mean_distance_trace_m")
    metrics["reach"] = step_response(env, policy, REACH_OFFSETS_B, time_to_impact_s=REACH_TIME_TO_IMPACT_S)
    metrics.update({"task": args.task, "eval_task": eval_task, "checkpoint": ckpt.name, "run": run.name,
                    "device": device, "onnx_max_abs_diff": diff})
    origin = shipped_origin(run)  # read before --out, which may be that very folder, is overwritten
    scalars = load_run_scalars(run)  # includes the runs this one was resumed from
    if scalars:
        plot(scalars, out / "learning_curve.png", f"{args.task}: {run.name}")
    metrics.update(training_record(scalars, origin))
    (out / SHIPPED_METRICS).write_text(json.dumps(metrics, indent=2))
    reach = ", ".join(f"{v:.3f} m after {d} s" for d, v in metrics["reach_mean_distance_m"].items())
    print(f"mean distance {metrics['mean_distance_m']:.4f} m, p95 {metrics['p95_distance_m']:.4f} m ({reach}), "
          f"fall rate {metrics['fall_rate']:.3f} -> {out}")
    for row in metrics["reach"]["offsets"]:
        median = row["median_time_to_radius_s"]
        print(f"reach {row['offset_b_m']}: median time to {metrics['reach']['radius_m']:g} m "
              f"{'never' if median is None else f'{median:.2f} s'} ({row['worlds']} worlds)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
