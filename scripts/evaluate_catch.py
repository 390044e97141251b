"""Closed-loop catch evaluation (paper Table I): sim robot <-> UDP <-> onboard runner process.

For each speed bin, N throws from about 4 m aimed within 0.6 m of the net; a catch is the ball's
centre passing through the net ring. The robot's camera renders its events live from the poses the
robot goes through (``--events rehearsed``: along a rehearsed wait, for A/B runs), the runner acts
on each estimate only after the frontend's compute time (``--latency-ms``), and the wire may lose
or delay datagrams (``--drop``, ``--jitter-ms``). Prints the success rates next to the paper's, the
latency from the ball first in view to the latched target, and the runner's step timings.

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

from legged_catch import ROOT_DIR
from legged_catch.actuators import make_actuator
from legged_catch.eventsim.simulator import SimulationConfig
from legged_catch.onboard.__main__ import parse_args as parse_onboard_args
from legged_catch.onboard.__main__ import parse_positive_int, parse_positive_metres, parse_rate_hz, parse_reach_gain
from legged_catch.onboard.estimate_delay import MEASURED, parse_latency_ms
from legged_catch.onboard.linear_policy import write_linear_policy
from legged_catch.onboard.net_target import parse_optional_seconds
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.policy_metadata import PolicyMetadata
from legged_catch.onboard.runner import OnboardRunner
from legged_catch.onboard.target_strategies import TARGET_STRATEGIES
from legged_catch.onboard.transport import UdpAddress, UdpEndpoint, WireFaults
from legged_catch.simrobot.bridge import BridgeConfig, LockstepBridge
from legged_catch.simrobot.catch_trial import (AIM_REGIONS, CATCHER_POLICY, EVENT_MODES, ROBOT_MJCF, SPEED_BINS, TrialConfig,
                                               camera_config_for, pitch_camera, run_trial)
from legged_catch.simrobot.in_process import in_process_runner
from legged_catch.simrobot.net_ring import NetRing
from legged_catch.simrobot.reach_policy import write_reach_policy
from legged_catch.simrobot.robot import MujocoRobot
from legged_catch.simrobot.runner_process import RunnerProcess

# Paper Table I: catch success by throw speed (22 throws in all, within 0.6 m of the net).
TRAINED_POLICY, MJCF = CATCHER_POLICY, ROBOT_MJCF
NET_RADIUS = NetRing().radius

BOTH_AIMS = "both"
# Answers lost on a faulty wire need no wait; one that does not come in this long (wall clock) is missed.
ANSWER_TIMEOUT_S = 5.0
# The runner's wall-clock watchdog (its stance after --state-timeout-s without a state) is for a robot in real time.
# The lock-step sim robot is silent for longer whenever it renders (about 0.2 s of wall time per control step while
# the robot lunges); the stance the watchdog then sends is stale and not applied, but the runner would forget its
# previous action for the next policy step. Stale input in robot time still gives the stance (the odometry check).
LOCKSTEP_STATE_TIMEOUT_S = 3600.0


def _checked_by(parser):
    """A value that the runner's own parser checks here and that is passed on to the runner as written
    (e.g. 'none' must reach the runner: None here means the flag is left unset)."""
    def check(text: str) -> str:
        parser(text)
        return text
    return check


def _bounded(low: float, high: float, expected: str):
    """An argparse type: a number in [low, high], else an error that says what was expected."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = float("nan")
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
        return value
    return parse


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy", type=Path, default=TRAINED_POLICY,
                        help="policy.onnx (default: the shipped policy; if it is absent, the --stand-in)")
    parser.add_argument("--stand-in", choices=("reach", "stand"), default="reach",
                        help="policy used while the trained one is missing: a linear body-shift controller "
                             "(legged_catch.simrobot.reach_policy) or zero actions")
    parser.add_argument("--throws-per-bin", type=int, default=3)
    parser.add_argument("--bins", nargs="+", choices=[label for label, _, _ in SPEED_BINS],
                        default=[label for label, _, _ in SPEED_BINS],
                        help="speed bins to run (default all; a bin's throws are the same whichever others run, "
                             "so a long run can be split over processes; their outcomes may differ by a few throws, "
                             "as the runner keeps state across throws)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, help="write the per-bin results here")
    parser.add_argument("--aim", choices=(*AIM_REGIONS, BOTH_AIMS), default="disk",
                        help="aim points: the whole 0.6 m disk around the net (the issue's definition), or "
                             "its band within +-0.15 m of the net's height (the paper's sideways working range), "
                             "or both, one after the other")
    parser.add_argument("--events", choices=tuple(EVENT_MODES), default="live",
                        help="live: the camera renders each physics step's events from the poses the robot went "
                             "through; rehearsed: rendered in advance along a rehearsed wait that the robot "
                             "retraces until the latch (the loop before issue 20, for A/B runs); blind: live without "
                             "rendering, for --estimator truth or none, which ignore events (the same results, faster)")
    parser.add_argument("--latency-ms", type=_checked_by(parse_latency_ms), default="10",
                        help="the runner acts on each estimate this long after its update (robot time), or "
                             f"'{MEASURED}': after the update's measured wall time here (default 10, the paper's budget)")
    parser.add_argument("--frontend-rate-hz", type=_checked_by(parse_rate_hz), default=None,
                        help="the runner's estimator updates per second (default: the runner's, 100)")
    parser.add_argument("--latch-after-stable-updates", type=_checked_by(parse_positive_int), default=None,
                        help="the runner's settled-median rule: this many consecutive stable updates (default: the runner's, 3)")
    parser.add_argument("--strategy", choices=tuple(TARGET_STRATEGIES), default=None,
                        help="the runner's target strategy (default: the runner's; docs/onboard.md)")
    parser.add_argument("--refine-until-s", type=float, default=None,
                        help="the runner's --refine-until-s for the strategies that refine (default: the runner's)")
    parser.add_argument("--stable-latch-within-s", type=_checked_by(parse_optional_seconds), default=None,
                        help="the runner's latch window in seconds, or 'none' (default: the runner's; docs/onboard.md)")
    parser.add_argument("--commit-time-to-impact-s", type=float, default=None,
                        help="the runner's latest latch before the predicted impact, seconds (default: the runner's)")
    parser.add_argument("--reach-gain", type=_checked_by(parse_reach_gain), default=None,
                        help="the runner's gain on the last part of the reach (default: the runner's, 1; docs/onboard.md)")
    parser.add_argument("--reach-gain-within-m", type=_checked_by(parse_positive_metres), default=None,
                        help="the runner's distance below which --reach-gain acts (default: the runner's, 0.35)")
    parser.add_argument("--noise-filter-support", type=int, default=None,
                        help="the runner's frontend noise filter (default: the runner's, off; docs/perception.md)")
    parser.add_argument("--acquisition-open-px", type=int, default=None,
                        help="the runner's frontend opening until a throw is established, 0: off (default: the runner's, 2; docs/perception.md)")
    parser.add_argument("--drop", type=_bounded(0.0, 1.0, "a share of datagrams in [0, 1]"), default=0.0,
                        help="share of datagrams the wire loses, in each direction (live events only)")
    parser.add_argument("--jitter-ms", type=_bounded(0.0, 1000.0, "0 to 1000 milliseconds"), default=0.0,
                        help="each datagram is delayed by a uniform random 0..J ms of robot time (live events only)")
    parser.add_argument("--estimator", choices=("frontend", "none", "truth"), default="frontend",
                        help="the runner's impact estimator (none: the net target stays nominal; truth: the true "
                             "crossing point from the ball's first view on, with the runner in this process: what "
                             "the policy catches with perfect perception)")
    parser.add_argument("--actuator", choices=("pd", "net"), default="net",
                        help="joint drive model of the sim robot: the shipped actuator net, or the PD law")
    parser.add_argument("--mjcf", type=Path, default=MJCF)
    parser.add_argument("--camera-pitch-up-deg", type=float,
                        help="pitch the event camera up by this much (default: the MJCF's mount)")
    args = parser.parse_args()
    if args.events == "blind" and args.estimator == "frontend":
        parser.error("--events blind renders nothing: use it with --estimator truth or none")
    if args.events == "rehearsed" and (args.drop or args.jitter_ms):
        parser.error("--drop and --jitter-ms need --events live (a rehearsal cannot be retraced over a faulty wire)")
    return args


def stand_in_policy(kind: str, mjcf: Path, directory: Path) -> Path:
    """A contract-following ONNX for runs before the trained policy exists."""
    if kind == "stand":
        return write_linear_policy(directory / "stand_policy.onnx", PolicyMetadata())
    return write_reach_policy(directory / "reach_policy.onnx", mujoco.MjModel.from_xml_path(str(mjcf)), PolicyMetadata())


def outside_limits(log, metadata, tolerance: float = 1e-6) -> int:
    """Control steps whose applied joint targets left the policy's joint limits (float32 on the wire: 1e-6 rad
    of slack). The runner clamps every command, so this must be 0."""
    targets = np.asarray(log.applied_targets).reshape(-1, metadata.num_joints)
    lower, upper = np.asarray(metadata.joint_pos_lower), np.asarray(metadata.joint_pos_upper)
    return int(np.sum(np.any((targets < lower - tolerance) | (targets > upper + tolerance), axis=1)))


def summarise(results: list, paper: float, metadata) -> dict:
    caught = sum(r.caught for r in results)
    latencies = [r.first_ball_view_to_latch_ms for r in results if r.first_ball_view_to_latch_ms is not None]
    errors = [r.latched_target_error_m for r in results if r.latched_target_error_m is not None]
    logs = [r.log for r in results]
    deviations = [r for r in results if r.rehearsal_deviation_deg is not None]
    return {"throws": len(results), "caught": caught, "success_rate": caught / len(results) if results else None,
            "paper_success_rate": paper, "latched": len(latencies),
            "latched_within_net_radius": sum(e < NET_RADIUS for e in errors),
            "latched_target_error_m_median": float(np.median(errors)) if errors else None,
            "latency_first_view_to_latch_ms_median": float(np.median(latencies)) if latencies else None,
            "missed_answers": sum(log.missed_answers for log in logs),
            "lost_to_runner": sum(log.lost_to_runner for log in logs),
            "lost_from_runner": sum(log.lost_from_runner for log in logs),
            "stance_steps": sum(log.held_stance_steps for log in logs),
            "non_finite_commands": sum(log.non_finite_commands for log in logs),
            "commands_outside_limits": sum(outside_limits(log, metadata) for log in logs),
            "fell": sum(log.fell for log in logs),
            "rehearsal_deviation_deg_max": max((r.rehearsal_deviation_deg for r in deviations), default=None),
            "rehearsal_deviation_m_max": max((r.rehearsal_deviation_m for r in deviations), default=None),
            "rehearsal_command_gap_rad_max": max((r.rehearsal_command_gap_rad for r in deviations), default=None),
            "throws_detail": [{"speed": r.speed, "aim_deviation_m": r.aim_deviation_m,
                               "aim_lateral_m": r.aim_offset_yz_m[0], "aim_vertical_m": r.aim_offset_yz_m[1],
                               "caught": r.caught,
                               "crossing_distance_m": r.crossing_distance_m,
                               "first_view_to_latch_ms": r.first_ball_view_to_latch_ms,
                               "latched_target_error_m": r.latched_target_error_m,
                               "crossing_target_error_m": r.crossing_target_error_m, "fell": r.log.fell,
                               "started_latched": r.started_latched,
                               "stance_steps": r.log.held_stance_steps,
                               "rehearsal_deviation_deg": r.rehearsal_deviation_deg,
                               "rehearsal_deviation_m": r.rehearsal_deviation_m,
                               "rehearsal_command_gap_rad": r.rehearsal_command_gap_rad}
                              for r in results]}


def _fmt(value, pattern: str) -> str:
    return "-" if value is None else pattern.format(value)


def _exit_on_sigterm(signum, frame) -> None:
    raise SystemExit(f"stopped by signal {signum}")  # unwinds the context managers: the runner stops too


def runner_stats(runner) -> dict | None:
    """Drops, holds and timings of the runner (read back from its process, or asked in this one)."""
    return runner.stats() if isinstance(runner, OnboardRunner) else runner.stats


def runner_args(args: argparse.Namespace) -> tuple[str, ...]:
    """The onboard runner's flags this evaluation sets (the rest keep the runner's defaults)."""
    flags = ["--estimate-latency-ms", args.latency_ms]
    for flag, value in (("--frontend-rate-hz", args.frontend_rate_hz), ("--latch-after-stable-updates", args.latch_after_stable_updates),
                        ("--strategy", args.strategy), ("--refine-until-s", args.refine_until_s),
                        ("--stable-latch-within-s", args.stable_latch_within_s),
                        ("--commit-time-to-impact-s", args.commit_time_to_impact_s),
                        ("--noise-filter-support", args.noise_filter_support), ("--acquisition-open-px", args.acquisition_open_px),
                        ("--reach-gain", args.reach_gain),
                        ("--reach-gain-within-m", args.reach_gain_within_m)):
        if value is not None:
            flags += [flag, str(value)]
    return tuple(flags)


def aims(args: argparse.Namespace) -> tuple[str, ...]:
    return tuple(AIM_REGIONS) if args.aim == BOTH_AIMS else (args.aim,)


def run_aim(aim: str, args: argparse.Namespace, bridge: LockstepBridge, robot: MujocoRobot, metadata, camera,
            announce, started: float) -> list[dict]:
    """Every speed bin's throws at one aim region; returns the bins' summaries."""
    sim_config = SimulationConfig(camera=camera, throw=AIM_REGIONS[aim])
    bins = []
    for b, (label, speed_range, paper) in enumerate(SPEED_BINS):
        if label not in args.bins:
            continue
        results = []
        for i in range(args.throws_per_bin):
            seed = args.seed * 10_000 + b * 1000 + i
            result = run_trial(bridge, robot, np.asarray(metadata.default_joint_pos), sim_config, speed_range, seed,
                               TrialConfig(), announce, args.events)
            results.append(result)
            print(f"[{time.perf_counter() - started:7.1f} s] {aim} bin {label:>4} throw {i + 1}/{args.throws_per_bin}: "
                  f"{result.speed:5.2f} m/s, aim {result.aim_deviation_m:.2f} m, "
                  f"{'CAUGHT' if result.caught else 'missed'} (crossed {_fmt(result.crossing_distance_m, '{:.2f}')} m "
                  f"from the net centre), view->latch {_fmt(result.first_ball_view_to_latch_ms, '{:.0f}')} ms, "
                  f"latched target error {_fmt(result.latched_target_error_m, '{:.2f}')} m"
                  f"{', robot fell' if result.log.fell else ''}"
                  f"{' (WARNING: started with a latch left from before)' if result.started_latched else ''}",
                  flush=True)
        bins.append({"bin": label, "speed_range": list(speed_range), **summarise(results, paper, metadata)})
    return bins


def print_aim(aim: str, bins: list[dict]) -> None:
    caught, throws = sum(row["caught"] for row in bins), sum(row["throws"] for row in bins)
    print(f"\n--aim {aim}: caught {caught} / {throws}")
    print(f"{'speed':>6} {'throws':>6} {'caught':>6} {'success':>8} {'paper':>6} {'latched':>7} "
          f"{'err<0.15m':>9} {'med err':>8} {'view->latch':>11} {'fell':>4}")
    for row in bins:
        print(f"{row['bin']:>6} {row['throws']:>6} {row['caught']:>6} {row['success_rate']:>8.0%} "
              f"{row['paper_success_rate']:>6.0%} {row['latched']:>7} {row['latched_within_net_radius']:>9} "
              f"{_fmt(row['latched_target_error_m_median'], '{:.2f} m'):>8} "
              f"{_fmt(row['latency_first_view_to_latch_ms_median'], '{:.0f} ms'):>11} {row['fell']:>4}")
    rehearsed = [row for row in bins if row["rehearsal_deviation_deg_max"] is not None]
    if rehearsed:
        strayed_deg = max(row["rehearsal_deviation_deg_max"] for row in rehearsed)
        print("before the latch the robot retraced its rehearsed path (the events were rendered along it) within "
              f"{strayed_deg:.3f} deg and {100 * max(row['rehearsal_deviation_m_max'] for row in rehearsed):.2f} cm; "
              f"at the latch the runner's answers were within "
              f"{max(row['rehearsal_command_gap_rad_max'] for row in rehearsed):.3f} rad of the rehearsed targets")
        if strayed_deg > 0.1:
            print("WARNING: the robot moved before the latch (e.g. --strategy preview), so from then on the events "
                  "were not those of its camera's path: perception in those throws is not judged fairly "
                  "(use --events live)")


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
    camera = camera_config_for(robot)
    faults = WireFaults(drop=args.drop, jitter_s=args.jitter_ms / 1e3, seed=args.seed)
    results, started, runner_flags = {}, time.perf_counter(), runner_args(args)
    with contextlib.ExitStack() as stack:
        if args.estimator == "truth":
            endpoint, runner, announce = in_process_runner(policy_path, runner_flags, camera)
        else:
            endpoint = stack.enter_context(UdpEndpoint(UdpAddress("127.0.0.1", 0)))
            runner = stack.enter_context(RunnerProcess(policy_path, endpoint.address,
                                                       ("--estimator", args.estimator, *runner_flags,
                                                        "--state-timeout-s", str(LOCKSTEP_STATE_TIMEOUT_S))))
            endpoint.peer, announce = runner.address, None
        bridge = LockstepBridge(robot, endpoint, metadata.control_dt, NetRing(metadata.net_offset_b),
                                BridgeConfig(answer_timeout_s=ANSWER_TIMEOUT_S, faults=faults))
        for aim in aims(args):
            results[aim] = run_aim(aim, args, bridge, robot, metadata, camera, announce, started)
    onboard_args = parse_onboard_args(["--policy", str(policy_path), *runner_flags])
    report = {"policy": str(policy_path), "stand_in_policy": args.stand_in if stand_in else None,
              "estimator": args.estimator, "events": args.events, "frontend_rate_hz": onboard_args.frontend_rate_hz,
              "latency_ms": MEASURED if parse_latency_ms(args.latency_ms) is None else float(args.latency_ms),
              "drop": args.drop, "jitter_ms": args.jitter_ms, "strategy": onboard_args.strategy,
              "reach_gain": onboard_args.reach_gain, "reach_gain_within_m": onboard_args.reach_gain_within_m,
              "actuator": args.actuator, "camera_pitch_up_deg": camera.pitch_up_deg,
              "seed": args.seed, "aim": args.aim, "runner_args": list(runner_flags),
              "throws_per_bin": args.throws_per_bin,
              "aims": {aim: {"caught": sum(row["caught"] for row in bins), "throws": sum(row["throws"] for row in bins),
                             "bins": bins} for aim, bins in results.items()},
              "runner": runner_stats(runner), "wall_s": time.perf_counter() - started}
    for aim, bins in results.items():
        print_aim(aim, bins)
    stats = report["runner"]
    if stats:
        for name, timing in stats["timing"].items():
            if timing.get("count"):
                print(f"runner {name:>15}: mean {timing['mean_ms']:.2f} ms, p99 {timing['p99_ms']:.2f} ms, "
                      f"max {timing['max_ms']:.2f} ms over {timing['count']} calls")
        print(f"runner drops: {stats['dropped'] or 'none'}; stance holds: {stats['held_stance'] or 'none'}")
    all_bins = [row for bins in results.values() for row in bins]
    wire = {key: sum(row[key] for row in all_bins) for key in ("lost_to_runner", "lost_from_runner", "missed_answers",
                                                               "stance_steps", "non_finite_commands",
                                                               "commands_outside_limits")}
    report["wire"] = wire
    print(f"wire (--drop {args.drop:g}, --jitter-ms {args.jitter_ms:g}): lost to the runner {wire['lost_to_runner']}, "
          f"lost from it {wire['lost_from_runner']}, unanswered states {wire['missed_answers']}; stance commands "
          f"applied {wire['stance_steps']}; non-finite commands {wire['non_finite_commands']}, outside the joint limits "
          f"{wire['commands_outside_limits']}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=2))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
