#!/usr/bin/env python3
"""Time one ``compute`` call of the net actuator against the PD actuator (same machine, same run).

    python scripts/benchmark_actuator.py --envs 4096 --joints 12 --device cpu

The net runs 4 times per policy step (decimation 4); compare its time with the env step's.
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from legged_catch.actuators import make_actuator


def time_compute(name: str, num_envs: int, num_joints: int, device: str, repeats: int) -> list[float]:
    """Wall time in ms of each of ``repeats`` compute calls, after a short warm-up."""
    actuator = make_actuator(name, num_envs, num_joints, device)
    generator = torch.Generator(device=device).manual_seed(0)
    q_target, q, qd = (torch.randn(num_envs, num_joints, device=device, generator=generator) * 0.3 for _ in range(3))
    synchronize = torch.cuda.synchronize if torch.device(device).type == "cuda" else (lambda: None)
    for _ in range(10):
        actuator.compute(q_target, q, qd)
    times = []
    for _ in range(repeats):
        synchronize()
        start = time.perf_counter()
        actuator.compute(q_target, q, qd)
        synchronize()
        times.append((time.perf_counter() - start) * 1e3)
    return times


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--envs", type=int, default=4096)
    parser.add_argument("--joints", type=int, default=12)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--threads", type=int, help="torch CPU threads (default: torch's choice)")
    args = parser.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    print(f"compute() for {args.envs} x {args.joints} joints on {args.device} (torch threads {torch.get_num_threads()})")
    print(f"{'actuator':<8} {'median ms':>10} {'p10 ms':>8} {'p90 ms':>8}")
    for name in ("pd", "net"):
        times = sorted(time_compute(name, args.envs, args.joints, args.device, args.repeats))
        print(f"{name:<8} {statistics.median(times):>10.3f} {times[len(times) // 10]:>8.3f} "
              f"{times[9 * len(times) // 10]:>8.3f}")


if __name__ == "__main__":
    main()
