#!/usr/bin/env python3
"""How fast the policy puts the net on a target that jumps sideways: the reach a catch needs.

    python scripts/evaluate_reach.py --onnx resources/policies/anymal_c_catch/policy.onnx --device cpu
    python scripts/evaluate_reach.py --num_envs 1024 --lateral 0.1 0.3 0.5 --height 0.0 0.1

Each world stands holding a target on its net for --settle seconds; then the target jumps by one
offset (base frame: --lateral to the left and to the right, --height up) and is held for --hold
seconds. Prints, per offset, the mean net-to-target distance 0.25 / 0.4 / 0.5 / 1 s after the jump,
the share of worlds whose net is within the ring's 0.15 m radius by then, and the median time it
took. A thrown ball leaves the runner's latch about 0.3-0.4 s before its impact
(docs/experiments/latch.md), so the 0.4 s columns say which throws the policy can catch at best. Noise and randomisation stay
on as in training; pushes are off.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

from legged_catch.training.cli import add_policy_source_args, add_task_args, evaluation_env_and_policy
from legged_catch.training.reach import REACH_TIMES_S, step_response


def offsets_from(lateral: list[float], height: list[float]) -> list[tuple[float, float, float]]:
    """Each lateral distance to the left (+y) and to the right (-y), at each height (a zero lateral once)."""
    sideways = sorted({s * abs(y) for y in lateral for s in (1.0, -1.0)}, key=lambda y: (abs(y), -y))
    return [(0.0, y, z) for z, y in itertools.product(height, sideways)]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_task_args(p, num_envs=120, num_envs_help="parallel worlds, shared out over the offsets (default 120)")
    add_policy_source_args(p)
    p.add_argument("--lateral", type=float, nargs="+", default=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
                   help="sideways jumps of the target (m), each to the left and to the right")
    p.add_argument("--height", type=float, nargs="+", default=[0.0], help="upward offsets of the jumps (m)")
    p.add_argument("--settle", type=float, default=1.0, help="seconds on the net's own position first")
    p.add_argument("--hold", type=float, default=1.0, help="seconds after the jump")
    p.add_argument("--time_to_impact", type=float, default=0.15,
                   help="the jump is announced as an impact this many seconds ahead, to policies that observe the "
                        "time to impact (default 0.15: the shortest anymal_c_catch_throws trains, i.e. go now)")
    p.add_argument("--json", default=None)
    args = p.parse_args(argv)
    offsets = offsets_from(args.lateral, args.height)
    if args.num_envs < len(offsets):
        p.error(f"--num_envs {args.num_envs} is fewer than the {len(offsets)} offsets")
    if args.hold < max(REACH_TIMES_S):
        p.error(f"--hold must be at least {max(REACH_TIMES_S)} s, got {args.hold}")
    if not args.time_to_impact >= 0:
        p.error(f"--time_to_impact must be >= 0 s, got {args.time_to_impact}")
    env, policy, source, device = evaluation_env_and_policy(args, {"domain_rand": {"push_robots": False}})
    result = step_response(env, policy, offsets, args.settle, args.hold, time_to_impact_s=args.time_to_impact)
    result.update({"policy": source, "device": device, "task": args.task, "num_envs": args.num_envs})
    print(f"\npolicy {source} on {device}, {args.task}, {args.num_envs} envs, impact announced "
          f"{args.time_to_impact:g} s ahead; "
          f"{result['dropped_worlds']} worlds fell or restarted and are left out")
    times = [f"{t:g}" for t in REACH_TIMES_S]
    print(f"{'lateral':>8} {'up':>5} {'worlds':>6}" + "".join(f" {'d@' + t + 's':>8}" for t in times)
          + "".join(f" {'in@' + t + 's':>8}" for t in times) + f" {'median t':>9}")
    for row in result["offsets"]:
        _, y, z = row["offset_b_m"]
        median = row["median_time_to_radius_s"]
        print(f"{y:>+8.2f} {z:>+5.2f} {row['worlds']:>6}"
              + "".join(f" {row['mean_distance_m'][t]:>8.3f}" for t in times)
              + "".join(f" {row['within_radius_share'][t]:>8.0%}" for t in times)
              + (f" {median:>8.2f}s" if median is not None else f" {'never':>9}"))
    print(f"(d: mean distance in m; in: share within the net's {result['radius_m']:g} m radius; "
          f"median t: time to get within it)")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
