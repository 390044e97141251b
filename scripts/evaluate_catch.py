"""Closed-loop catch evaluation (paper Table I): sim robot <-> UDP <-> onboard runner process.

For each speed bin, N throws from about 4 m aimed within 0.6 m of the net; a catch is the ball's
centre passing through the net ring. Prints the success rates next to the paper's, the latency
from the ball first in view to the latched target, and the runner's step timings.

    PYTHONPATH=$PWD python scripts/evaluate_catch.py --throws-per-bin 5 --seed 0 --json outputs/catch.json
"""

from __future__ import annotations

import argparse
import contextlib
import json
import signal
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

from legged_catch import RESOURCES_DIR, ROOT_DIR
from legged_catch.actuators import make_actuator
from legged_catch.eventsim.simulator import SimulationConfig
from legged_catch.eventsim.throw import ThrowConfig
from legged_catch.onboard.__main__ import parse_args as parse_onboard_args
from legged_catch.onboard.__main__ import runner_config
from legged_catch.onboard.linear_policy import write_linear_policy
from legged_catch.onboard.net_target import parse_optional_seconds
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.policy_metadata import PolicyMetadata
from legged_catch.onboard.runner import OnboardRunner
from legged_catch.onboard.transport import UdpAddress, UdpEndpoint
from legged_catch.simrobot.bridge import LockstepBridge
from legged_catch.simrobot.catch_trial import SPEED_BINS, TrialConfig, camera_config_for, pitch_camera, run_trial
from legged_catch.simrobot.in_process import InProcessEndpoint
from legged_catch.simrobot.net_ring import NetRing
from legged_catch.simrobot.reach_policy import write_reach_policy
from legged_catch.simrobot.robot import MujocoRobot
from legged_catch.simrobot.runner_process import RunnerProcess
from legged_catch.simrobot.truth_estimator import TruthEstimator

# Paper Table I: catch success by throw speed (22 throws in all, within 0.6 m of the net).
TRAINED_POLICY = RESOURCES_DIR / "policies/anymal_c_catch/policy.onnx"
MJCF = RESOURCES_DIR / "robots/anymal_c/anymal_c.xml"
NET_RADIUS = NetRing().radius


AIM_REGIONS = {"disk": ThrowConfig(), "lateral": ThrowConfig(vertical_max=0.15)}


def _latch_window(text: str) -> str:
    """The runner's --stable-latch-within-s value, checked here by the runner's own parser and passed on as
    written ('none' must reach the runner: None here means the flag is left unset)."""
    parse_optional_seconds(text)
    return text


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy", type=Path, default=TRAINED_POLICY,
                        help="policy.onnx (default: the shipped policy; if it is absent, the --stand-in)")
    parser.add_argument("--stand-in", choices=("reach", "stand"), default="reach",
                        help="policy used while the trained one is missing: a linear body-shift controller "
                             "(legged_catch.simrobot.reach_policy) or zero actions")
    parser.add_argument("--throws-per-bin", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, help="write the per-bin results here")
    parser.add_argument("--aim", choices=tuple(AIM_REGIONS), default="disk",
                        help="aim points: the whole 0.6 m disk around the net (the issue's definition), or "
                             "its band within +-0.15 m of the net's height (the paper's sideways working range)")
    parser.add_argument("--refine-while-latched", choices=("on", "off"), default=None,
                        help="the runner's refine_while_latched (a latched target follows a median that settles "
                             "again; default: the runner's)")
    parser.add_argument("--preview-before-latch", choices=("on", "off"), default=None,
                        help="the runner's preview: a settled median not yet latched is already the target "
                             "(default: the runner's)")
    parser.add_argument("--stable-latch-within-s", type=_latch_window, default=None,
                        help="the runner's latch window in seconds, or 'none' (default: the runner's; docs/latch.md)")
    parser.add_argument("--commit-time-to-impact-s", type=float, default=None,
                        help="the runner's latest latch before the predicted impact, seconds (default: the runner's)")
    parser.add_argument("--estimator", choices=("frontend", "none", "truth"), default="frontend",
                        help="the runner's impact estimator (none: the net target stays nominal; truth: the true "
                             "crossing point from the ball's first view on, with the runner in this process: what "
                             "the policy catches with perfect perception)")
    parser.add_argument("--actuator", choices=("pd", "net"), default="net",
                        help="joint drive model of the sim robot: the shipped actuator net, or the PD law")
    parser.add_argument("--mjcf", type=Path, default=MJCF)
    parser.add_argument("--camera-pitch-up-deg", type=float,
                        help="pitch the event camera up by this much (default: the MJCF's mount)")
    return parser.parse_args()


def stand_in_policy(kind: str, mjcf: Path, directory: Path) -> Path:
    """A contract-following ONNX for runs before the trained policy exists."""
    if kind == "stand":
        return write_linear_policy(directory / "stand_policy.onnx", PolicyMetadata())
    return write_reach_policy(directory / "reach_policy.onnx", mujoco.MjModel.from_xml_path(str(mjcf)), PolicyMetadata())


def summarise(results: list, paper: float) -> dict:
    caught = sum(r.caught for r in results)
    latencies = [r.first_ball_view_to_latch_ms for r in results if r.first_ball_view_to_latch_ms is not None]
    errors = [r.latched_target_error_m for r in results if r.latched_target_error_m is not None]
    return {"throws": len(results), "caught": caught, "success_rate": caught / len(results) if results else None,
            "paper_success_rate": paper, "latched": len(latencies),
            "latched_within_net_radius": sum(e < NET_RADIUS for e in errors),
            "latched_target_error_m_median": float(np.median(errors)) if errors else None,
            "latency_first_view_to_latch_ms_median": float(np.median(latencies)) if latencies else None,
            "missed_answers": sum(r.log.missed_answers for r in results),
            "fell": sum(r.log.fell for r in results),
            "rehearsal_deviation_deg_max": max((r.rehearsal_deviation_deg for r in results), default=None),
            "rehearsal_deviation_m_max": max((r.rehearsal_deviation_m for r in results), default=None),
            "rehearsal_command_gap_rad_max": max((r.rehearsal_command_gap_rad for r in results), default=None),
            "throws_detail": [{"speed": r.speed, "aim_deviation_m": r.aim_deviation_m,
                               "aim_lateral_m": r.aim_offset_yz_m[0], "aim_vertical_m": r.aim_offset_yz_m[1],
                               "caught": r.caught,
                               "crossing_distance_m": r.crossing_distance_m,
                               "first_view_to_latch_ms": r.first_ball_view_to_latch_ms,
                               "latched_target_error_m": r.latched_target_error_m, "fell": r.log.fell,
                               "started_latched": r.started_latched,
                               "rehearsal_deviation_deg": r.rehearsal_deviation_deg,
                               "rehearsal_deviation_m": r.rehearsal_deviation_m,
                               "rehearsal_command_gap_rad": r.rehearsal_command_gap_rad}
                              for r in results]}


def _fmt(value, pattern: str) -> str:
    return "-" if value is None else pattern.format(value)


def _exit_on_sigterm(signum, frame) -> None:
    raise SystemExit(f"stopped by signal {signum}")  # unwinds the context managers: the runner stops too


def in_process_runner(policy_path: Path, flags: tuple[str, ...]):
    """The runner core in this process with the sim-only truth estimator, set up by the runner's own flags;
    returns the bridge's endpoint, the runner and the per-throw announce hook."""
    estimator = TruthEstimator()
    runner = OnboardRunner(OnnxPolicy(policy_path), estimator,
                           runner_config(parse_onboard_args(["--policy", str(policy_path), *flags])))
    return InProcessEndpoint(runner), runner, estimator.announce


def runner_stats(runner) -> dict | None:
    """Drops, holds and timings of the runner (read back from its process, or asked in this one)."""
    return runner.stats() if isinstance(runner, OnboardRunner) else runner.stats


def runner_args(args: argparse.Namespace) -> tuple[str, ...]:
    """The onboard runner's latch flags this evaluation sets (the rest keep the runner's defaults)."""
    flags = []
    for flag, value in (("--refine-while-latched", args.refine_while_latched),
                        ("--preview-before-latch", args.preview_before_latch),
                        ("--stable-latch-within-s", args.stable_latch_within_s),
                        ("--commit-time-to-impact-s", args.commit_time_to_impact_s)):
        if value is not None:
            flags += [flag, str(value)]
    return tuple(flags)


def main() -> int:
    args = parse_args()
    signal.signal(signal.SIGTERM, _exit_on_sigterm)
    if args.throws_per_bin < 1:
        sys.exit("error: --throws-per-bin must be >= 1")
    stand_in = not args.policy.is_file()
    if stand_in and args.policy != TRAINED_POLICY:
        sys.exit(f"error: policy file not found: {args.policy}")
    policy_path = stand_in_policy(args.stand_in, args.mjcf, ROOT_DIR / "outputs") if stand_in else args.policy
    if stand_in:
        print(f"NOTE: {TRAINED_POLICY} is not there yet; using the {args.stand_in!r} stand-in policy "
              f"({policy_path}), not a trained catching policy.")
    metadata = OnnxPolicy(policy_path).metadata
    try:
        actuator = make_actuator(args.actuator, 1, metadata.num_joints, "cpu")
    except (ImportError, ValueError, TypeError) as err:
        sys.exit(f"error: the {args.actuator!r} actuator model is not available here: {err}")
    robot = MujocoRobot(args.mjcf, metadata.joint_names, actuator)
    if args.camera_pitch_up_deg is not None:
        pitch_camera(robot, args.camera_pitch_up_deg)
    sim_config = SimulationConfig(camera=camera_config_for(robot), throw=AIM_REGIONS[args.aim])
    bins, started, runner_flags = [], time.perf_counter(), runner_args(args)
    with contextlib.ExitStack() as stack:
        if args.estimator == "truth":
            endpoint, runner, announce = in_process_runner(policy_path, runner_flags)
        else:
            endpoint = stack.enter_context(UdpEndpoint(UdpAddress("127.0.0.1", 0)))
            runner = stack.enter_context(RunnerProcess(policy_path, endpoint.address,
                                                       ("--estimator", args.estimator, *runner_flags)))
            endpoint.peer, announce = runner.address, None
        bridge = LockstepBridge(robot, endpoint, metadata.control_dt, NetRing(metadata.net_offset_b))
        for b, (label, speed_range, paper) in enumerate(SPEED_BINS):
            results = []
            for i in range(args.throws_per_bin):
                seed = args.seed * 10_000 + b * 1000 + i
                result = run_trial(bridge, robot, np.asarray(metadata.default_joint_pos), sim_config, speed_range, seed,
                                   TrialConfig(), announce)
                results.append(result)
                print(f"[{time.perf_counter() - started:7.1f} s] bin {label:>4} throw {i + 1}/{args.throws_per_bin}: "
                      f"{result.speed:5.2f} m/s, aim {result.aim_deviation_m:.2f} m, "
                      f"{'CAUGHT' if result.caught else 'missed'} (crossed {_fmt(result.crossing_distance_m, '{:.2f}')} m "
                      f"from the net centre), view->latch {_fmt(result.first_ball_view_to_latch_ms, '{:.0f}')} ms, "
                      f"latched target error {_fmt(result.latched_target_error_m, '{:.2f}')} m"
                      f"{', robot fell' if result.log.fell else ''}"
                      f"{' (WARNING: started with a latch left from before)' if result.started_latched else ''}",
                      flush=True)
            bins.append({"bin": label, "speed_range": list(speed_range), **summarise(results, paper)})
    report = {"policy": str(policy_path), "stand_in_policy": args.stand_in if stand_in else None,
              "estimator": args.estimator, "actuator": args.actuator, "camera_pitch_up_deg": sim_config.camera.pitch_up_deg,
              "seed": args.seed, "aim": args.aim, "runner_args": list(runner_flags),
              "throws_per_bin": args.throws_per_bin,
              "bins": bins, "runner": runner_stats(runner), "wall_s": time.perf_counter() - started}
    print(f"\n{'speed':>6} {'throws':>6} {'caught':>6} {'success':>8} {'paper':>6} {'latched':>7} "
          f"{'err<0.15m':>9} {'med err':>8} {'view->latch':>11} {'fell':>4}")
    for row in bins:
        print(f"{row['bin']:>6} {row['throws']:>6} {row['caught']:>6} {row['success_rate']:>8.0%} "
              f"{row['paper_success_rate']:>6.0%} {row['latched']:>7} {row['latched_within_net_radius']:>9} "
              f"{_fmt(row['latched_target_error_m_median'], '{:.2f} m'):>8} "
              f"{_fmt(row['latency_first_view_to_latch_ms_median'], '{:.0f} ms'):>11} {row['fell']:>4}")
    strayed_deg = max(row['rehearsal_deviation_deg_max'] for row in bins)
    print("before the latch the robot retraced its rehearsed path (the events were rendered along it) within "
          f"{strayed_deg:.3f} deg and {100 * max(row['rehearsal_deviation_m_max'] for row in bins):.2f} cm; at the latch "
          f"the runner's answers were within {max(row['rehearsal_command_gap_rad_max'] for row in bins):.3f} rad of "
          "the rehearsed targets")
    if strayed_deg > 0.1:
        print("WARNING: the robot moved before the latch (e.g. --preview-before-latch), so from then on the events "
              "were not those of its camera's path: perception in those throws is not judged fairly")
    stats = report["runner"]
    if stats:
        for name, timing in stats["timing"].items():
            if timing.get("count"):
                print(f"runner {name:>15}: mean {timing['mean_ms']:.2f} ms, p99 {timing['p99_ms']:.2f} ms, "
                      f"max {timing['max_ms']:.2f} ms over {timing['count']} calls")
        print(f"runner drops: {stats['dropped'] or 'none'}; stance holds: {stats['held_stance'] or 'none'}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=2))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
