#!/usr/bin/env python3
"""Throws seen from the catcher's own lunges: recordings for evaluate_vision.py --data.

The vision evaluation's robot sways in place; in the closed loop the catcher lunges while the ball is in the
air, and its camera moves with it. Here each throw is first run in the closed loop with the true impact point
(the sim-only truth estimator, nothing rendered), the base path of the robot's reach is logged, and the throw
is then simulated along that path (events, IMU, poses and ground truth, as simulate_throws.py writes them).
The truth latches at the first view, so these lunges start earlier than the frontend's: a hard case.

Example: PYTHONPATH=$PWD python scripts/simulate_lunge_throws.py --throws-per-bin 10 --seed 91 --out outputs/lunges
         PYTHONPATH=$PWD python scripts/evaluate_vision.py --data outputs/lunges
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from legged_catch.actuators import make_actuator
from legged_catch.eventsim.ego_motion import LoggedEgoMotion
from legged_catch.eventsim.simulator import SimulationConfig, simulate_throw
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.simrobot.bridge import BridgeConfig, LockstepBridge
from legged_catch.simrobot.catch_trial import (AIM_REGIONS, CATCHER_POLICY, ROBOT_MJCF, SPEED_BINS, TrialConfig, camera_config_for,
                                               run_trial)
from legged_catch.simrobot.in_process import in_process_runner
from legged_catch.simrobot.net_ring import NetRing
from legged_catch.simrobot.robot import MujocoRobot

# The live closed loop's rule (catch_trial.TrialConfig.live_background_flow_px): full frames of the static
# scene may move this far apart while the robot lunges.
LUNGE_BACKGROUND_FLOW_PX = 4.0


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, required=True, help="folder for the throw_<seed>.npz recordings")
    parser.add_argument("--throws-per-bin", type=int, default=10, help="throws per speed bin (bins as evaluate_catch.py's)")
    parser.add_argument("--seed", type=int, default=0, help="throw i of bin b has seed SEED * 10000 + 1000 b + i")
    parser.add_argument("--bins", nargs="+", choices=[label for label, _, _ in SPEED_BINS], default=[label for label, _, _ in SPEED_BINS],
                        help="speed bins to simulate (a bin's throws are the same whichever others run)")
    parser.add_argument("--aim", choices=sorted(AIM_REGIONS), default="lateral", help="aim region (evaluate_catch.py's --aim)")
    parser.add_argument("--policy", type=Path, default=CATCHER_POLICY, help="the catcher whose lunges the camera rides")
    args = parser.parse_args(argv)
    if args.throws_per_bin < 1:
        parser.error("--throws-per-bin must be >= 1")
    if args.seed < 0:
        parser.error("--seed must be >= 0")
    if not args.policy.is_file():
        parser.error(f"policy file not found: {args.policy}")
    return args


def main(argv: list[str] | None = None) -> list[Path]:
    args = parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    metadata = OnnxPolicy(args.policy).metadata
    robot = MujocoRobot(ROBOT_MJCF, metadata.joint_names, make_actuator("net", 1, metadata.num_joints, "cpu"))
    camera = camera_config_for(robot)
    endpoint, _, announce = in_process_runner(args.policy, ("--estimate-latency-ms", "10"), camera)
    bridge = LockstepBridge(robot, endpoint, metadata.control_dt, NetRing(metadata.net_offset_b), BridgeConfig(answer_timeout_s=5.0))
    sim = SimulationConfig(camera=camera, throw=AIM_REGIONS[args.aim])
    render = replace(sim, sampling=replace(sim.sampling, max_background_flow_px_per_sample=LUNGE_BACKGROUND_FLOW_PX))
    started, written = time.perf_counter(), []
    total, done = len(args.bins) * args.throws_per_bin, 0
    for b, (label, speed_range, _) in enumerate(SPEED_BINS):
        if label not in args.bins:
            continue
        for i in range(args.throws_per_bin):
            seed = args.seed * 10_000 + b * 1000 + i
            trial = run_trial(bridge, robot, np.asarray(metadata.default_joint_pos), sim, speed_range, seed, TrialConfig(), announce, "blind")
            times = np.asarray(trial.log.base_t_s) - trial.throw_offset_s  # on the throw's clock
            poses = np.asarray(trial.log.base_poses)
            recording, stats = simulate_throw(render, seed, aimed=trial.aimed, ego=LoggedEgoMotion(times, poses))
            path = recording.save(args.out / f"throw_{seed:06d}.npz")
            reach = float(np.linalg.norm(poses[:, :3, 3] - poses[0, :3, 3], axis=1).max())
            done += 1
            written.append(path)
            print(f"[{time.perf_counter() - started:6.0f} s] {done}/{total} bin {label:>4} seed {seed}: "
                  f"{trial.speed:5.2f} m/s, {'caught' if trial.caught else 'missed'} with the truth, base moved up to "
                  f"{reach:.2f} m, {stats.event_count / 1e6:.1f} M events -> {path}", flush=True)
    return written


if __name__ == "__main__":
    main()
