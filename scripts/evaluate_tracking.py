#!/usr/bin/env python3
"""How well the policy puts the net on target: distance 1 s after each target change, fall rate.

    python scripts/evaluate_tracking.py --num_envs 256 --device cuda:0      # newest run's checkpoint
    python scripts/evaluate_tracking.py --onnx resources/policies/anymal_c_catch/policy.onnx --num_envs 16

Every env runs one full episode (20 s) with observation noise, friction and mass randomisation
(pushes off unless --pushes). After each target change (and at the start) the net-to-target
distance is sampled --delay seconds later (and 0.25 / 0.5 s later: how fast the net gets there, which
catching needs). Fall rate = share of episodes ended by base or thigh
contact before the time-out; each fall's time and the bodies that touched down are listed too (the JSON's
falls_by_body, fall_times_s). Prints a table and optionally writes --json.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from legged_catch.training.cli import add_policy_source_args, add_task_args, evaluation_env_and_policy, step_progress
from legged_catch.training.tracking import evaluate


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_task_args(p, num_envs=64, num_envs_help="number of parallel worlds (default 64)")
    add_policy_source_args(p)
    p.add_argument("--delay", type=float, default=1.0, help="seconds after a target change to sample")
    p.add_argument("--seconds", type=float, default=None, help="evaluation length (default: one episode)")
    p.add_argument("--pushes", action="store_true", help="keep random pushes on")
    p.add_argument("--json", default=None)
    args = p.parse_args(argv)
    env, policy, source, device = evaluation_env_and_policy(args, {"domain_rand": {"push_robots": args.pushes}})
    result = evaluate(env, policy, args.delay, args.seconds, on_step=step_progress("evaluate_tracking"))
    result.update({"policy": source, "device": device, "task": args.task})
    print(f"\npolicy {source} on {device}, {args.task}, {args.num_envs} envs, {result['seconds']:.0f} s")
    reach = result["reach_mean_distance_m"]
    print(f"{'samples':>8} {'mean dist [m]':>14} {'p95 dist [m]':>13} {'fall rate':>10}"
          + "".join(f"  {'at ' + d + ' s [m]':>14}" for d in reach))
    print(f"{result['num_samples']:>8} {result['mean_distance_m']:>14.4f} {result['p95_distance_m']:>13.4f} "
          f"{result['fall_rate']:>10.3f}" + "".join(f"  {v:>14.4f}" for v in reach.values()))
    print(f"base angular speed while holding a target (from {args.delay:g} s after a change): "
          f"{result['holding_base_ang_speed_rad_s']:.3f} rad/s")
    heights = ", ".join(f"{name} m: {v['mean_distance_m']:.4f} m ({v['count']})"
                        for name, v in result["mean_distance_by_target_height_m"].items())
    print(f"mean distance by target height above the spawn height (samples): {heights}")
    falls = ", ".join(f"{body} {count}" for body, count in result["falls_by_body"].items() if count) or "none"
    print(f"falls by body that touched the ground: {falls}")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
