"""``python -m legged_catch.onboard --policy PATH.onnx``: run the policy against a robot over UDP."""

from __future__ import annotations

import argparse
import json
import logging
import signal
import sys
from pathlib import Path

from legged_catch.onboard.estimate_delay import parse_latency_ms
from legged_catch.onboard.estimators import ESTIMATORS, EstimatorUnavailable
from legged_catch.onboard.net_target import NetTargetConfig, parse_optional_seconds
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.policy_metadata import PolicyMetadataError
from legged_catch.onboard.runner import OnboardRunner, RunnerConfig
from legged_catch.onboard.service import serve
from legged_catch.onboard.target_strategies import TARGET_STRATEGIES, strategy_of
from legged_catch.onboard.transport import UdpAddress, UdpEndpoint


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m legged_catch.onboard", description=__doc__)
    parser.add_argument("--policy", required=True, type=Path, help="exported policy.onnx")
    parser.add_argument("--metadata", type=Path, help="policy.json (default: embedded in the ONNX, else the sidecar)")
    parser.add_argument("--bind", type=UdpAddress.parse, default=UdpAddress("127.0.0.1", 47001),
                        help="host:port the runner listens on (port 0: any free port)")
    parser.add_argument("--robot", type=UdpAddress.parse, default=UdpAddress("127.0.0.1", 47002),
                        help="host:port the joint targets go to")
    parser.add_argument("--estimator", choices=sorted(ESTIMATORS), default="frontend",
                        help="impact estimator: the event frontend, or none (hold the nominal net target)")
    parser.add_argument("--latch-after-stable-updates", type=int, default=NetTargetConfig.latch_after_stable_updates,
                        help="consecutive frontend updates that must each move the impact point by less than "
                             "--stability-tolerance-m before the target latches")
    parser.add_argument("--stability-tolerance-m", type=float, default=NetTargetConfig.stability_tolerance_m)
    parser.add_argument("--commit-time-to-impact-s", type=float, default=NetTargetConfig.commit_time_to_impact_s,
                        help="latch the last plausible estimate at the latest when its impact is this near, settled or not")
    parser.add_argument("--stable-latch-within-s", type=parse_optional_seconds, default=NetTargetConfig.stable_latch_within_s,
                        help="a settled median latches only once the impact is predicted this near ('none': at any "
                             "time, the rule before docs/latch.md)")
    parser.add_argument("--strategy", choices=tuple(TARGET_STRATEGIES), default=strategy_of(NetTargetConfig()),
                        help="how estimates become the net target: "
                             + "; ".join(f"{name}: {s.summary}" for name, s in TARGET_STRATEGIES.items()))
    parser.add_argument("--refine-until-s", type=float, default=NetTargetConfig.refine_until_s,
                        help="--strategy refine: a latched target stops moving once the impact is this near")
    parser.add_argument("--estimate-latency-ms", type=parse_latency_ms, dest="estimate_latency_s",
                        default=RunnerConfig.estimate_latency_s,
                        help="act on an estimate this long (robot time) after its update, or 'measured': after the "
                             "update's own wall time (for a lock-step simulator; default 0: at once, as on the robot)")
    parser.add_argument("--state-timeout-s", type=float, default=0.1,
                        help="wall-clock silence of the robot after which the stance is sent")
    parser.add_argument("--duration-s", type=float, help="stop after this many seconds (default: run until killed)")
    parser.add_argument("--stats-json", type=Path, help="write drop counts and step timings here on exit")
    parser.add_argument("--log-level", default="INFO")
    return parser.parse_args(argv)


def runner_config(args: argparse.Namespace) -> RunnerConfig:
    """The runner's settings that the command line sets."""
    target = NetTargetConfig(latch_after_stable_updates=args.latch_after_stable_updates,
                             stability_tolerance_m=args.stability_tolerance_m,
                             commit_time_to_impact_s=args.commit_time_to_impact_s,
                             stable_latch_within_s=args.stable_latch_within_s, refine_until_s=args.refine_until_s)
    return RunnerConfig(estimate_latency_s=args.estimate_latency_s,
                        target=TARGET_STRATEGIES[args.strategy].configure(target))


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    logging.basicConfig(level=args.log_level, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    try:
        policy = OnnxPolicy(args.policy, args.metadata)
        estimator = ESTIMATORS[args.estimator]()
        runner = OnboardRunner(policy, estimator, runner_config(args))
    except (PolicyMetadataError, EstimatorUnavailable, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    stop = {"now": False}

    def request_stop(signum, frame) -> None:
        stop["now"] = True

    signal.signal(signal.SIGTERM, request_stop)
    signal.signal(signal.SIGINT, request_stop)
    with UdpEndpoint(args.bind, args.robot) as endpoint:
        address = endpoint.address
        print(f"onboard runner: task {policy.metadata.task!r}, listening on {address.host}:{address.port}, "
              f"targets to {args.robot.host}:{args.robot.port}", flush=True)
        serve(runner, endpoint, args.state_timeout_s, args.duration_s, should_stop=lambda: stop["now"])
    stats = runner.stats()
    if args.stats_json:
        args.stats_json.write_text(json.dumps(stats, indent=2))
    print(f"onboard runner stopped: {json.dumps({k: stats[k] for k in ('received', 'dropped', 'held_stance')})}",
          flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
