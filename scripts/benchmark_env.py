#!/usr/bin/env python3
"""Env throughput against raw MuJoCo Warp physics of the same model and number of worlds.

    python scripts/benchmark_env.py --num_envs 4096 16384 --device cuda:0
    python scripts/benchmark_env.py --num_envs 8 --device cpu --steps 20

For each world count it measures (1) policy steps/s of the task with random actions (decimation
physics steps each, actuator model, rewards, resets, observations) and (2) raw physics steps/s of
the task's own Simulator (captured graph only). The ratio env / (raw / decimation) says how much
the task adds around the physics. With several --actuators it also prints each model's share.
"""

from __future__ import annotations

import argparse
import json
import time

import torch

from legged_catch.registry import task_registry
from legged_catch.training.cli import default_device


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def time_env(env, steps: int, warmup: int) -> float:
    actions = torch.zeros(env.num_envs, env.num_actions, device=env.device)
    for i in range(warmup + steps):
        if i == warmup:
            _sync(env.device)
            t0 = time.perf_counter()
        actions.normal_()
        env.step(actions)
    _sync(env.device)
    return steps * env.num_envs / (time.perf_counter() - t0)


def time_physics(sim, steps: int, warmup: int) -> float:
    for i in range(warmup + steps):
        if i == warmup:
            _sync(sim.torch_device)
            t0 = time.perf_counter()
        sim.step()
    _sync(sim.torch_device)
    return steps * sim.num_worlds / (time.perf_counter() - t0)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="anymal_c_catch", choices=task_registry.names())
    p.add_argument("--num_envs", type=int, nargs="+", default=[16])
    p.add_argument("--device", default=None)
    p.add_argument("--steps", type=int, default=200, help="timed policy steps")
    p.add_argument("--warmup", type=int, default=20)
    p.add_argument("--actuators", nargs="+", default=["pd"], help="actuator models to time, e.g. pd net")
    p.add_argument("--json", default=None, help="write the results here")
    args = p.parse_args(argv)
    device = args.device or default_device()
    rows = []
    for n in args.num_envs:
        for actuator in args.actuators:
            env_cfg, _ = task_registry.make_cfgs(args.task, {"env": {"num_envs": n}, "control": {"actuator": actuator}})
            if actuator != "pd":
                env_cfg.control.actuator_params = {}
            t0 = time.perf_counter()
            env = task_registry.make_env(args.task, env_cfg, device)
            build_s = time.perf_counter() - t0
            env_sps = time_env(env, args.steps, args.warmup)
            raw_sps = time_physics(env.sim, args.steps * env.cfg.control.decimation, args.warmup)
            decimation = env.cfg.control.decimation
            rows.append({"num_envs": n, "actuator": actuator, "env_steps_per_s": env_sps,
                         "physics_steps_per_s": raw_sps, "decimation": decimation,
                         "env_over_physics_bound": env_sps / (raw_sps / decimation), "build_s": build_s,
                         "health": dict(env.unhealthy_counts)})
            print(f"[bench] {n} envs, {actuator}: env {env_sps:,.0f} steps/s, physics {raw_sps:,.0f} steps/s",
                  flush=True)
            del env
    print(f"\ndevice: {device} ({torch.cuda.get_device_name(0) if device.startswith('cuda') else 'cpu'}), task {args.task}")
    print(f"{'envs':>7} {'actuator':>8} {'env steps/s':>13} {'physics steps/s':>16} {'env/(phys/dec)':>15}")
    for r in rows:
        print(f"{r['num_envs']:>7} {r['actuator']:>8} {r['env_steps_per_s']:>13,.0f} {r['physics_steps_per_s']:>16,.0f} "
              f"{r['env_over_physics_bound']:>15.2f}")
    by_n = {}
    for r in rows:
        by_n.setdefault(r["num_envs"], {})[r["actuator"]] = r["env_steps_per_s"]
    for n, d in by_n.items():
        if "pd" in d:
            for name, sps in d.items():
                if name != "pd":
                    share = 1.0 - sps / d["pd"]
                    print(f"{n} envs: actuator '{name}' costs {100 * share:.1f} % of the env step (vs pd)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
