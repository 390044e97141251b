"""``python -m legged_catch.onboard --policy PATH.onnx``: run the policy against a robot over UDP.

Robot state, odometry and joint targets always go over UDP; events and IMU come from the robot's
messages too, or with ``--events URI`` from a DV camera, a DV network stream or a recording.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import signal
import sys
from pathlib import Path
from typing import Callable

import numpy as np

from legged_catch.onboard.camera_mount import mjcf_camera_mount, read_camera_mount_json
from legged_catch.onboard.estimate_delay import parse_latency_ms
from legged_catch.onboard.estimators import ESTIMATORS, EstimatorUnavailable
from legged_catch.onboard.event_feed import DEFAULT_EVENTS_TIMEOUT_S, EventFeed, check_source
from legged_catch.onboard.net_target import NetTargetConfig, parse_optional_seconds
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.policy_metadata import PolicyMetadataError
from legged_catch.onboard.reach_gain import ReachGainConfig
from legged_catch.onboard.runner import OnboardRunner, RunnerConfig
from legged_catch.onboard.service import serve
from legged_catch.onboard.target_strategies import DEFAULT_STRATEGY, TARGET_STRATEGIES
from legged_catch.onboard.transport import UdpAddress, UdpEndpoint
from legged_catch.perception import CameraModel, Frontend
from legged_catch.perception.dv_calibration import CalibrationError, read_dv_calibration
from legged_catch.perception.sources import URI_FORMS, EventSource, EventSourceError, open_event_source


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
    parser.add_argument("--latch-after-stable-updates", type=parse_positive_int, default=NetTargetConfig.latch_after_stable_updates,
                        help="consecutive frontend updates that must each move the impact point by less than "
                             "--stability-tolerance-m before the target latches")
    parser.add_argument("--stability-tolerance-m", type=float, default=NetTargetConfig.stability_tolerance_m)
    parser.add_argument("--commit-time-to-impact-s", type=float, default=NetTargetConfig.commit_time_to_impact_s,
                        help="latch the last plausible estimate at the latest when its impact is this near, settled or not")
    parser.add_argument("--stable-latch-within-s", type=parse_optional_seconds, default=NetTargetConfig.stable_latch_within_s,
                        help="a settled median latches only once the impact is predicted this near ('none': at any "
                             "time; docs/onboard.md, Net target strategies)")
    parser.add_argument("--strategy", choices=tuple(TARGET_STRATEGIES), default=DEFAULT_STRATEGY,
                        help="how estimates become the net target (default %(default)s): "
                             + "; ".join(f"{name}: {s.summary}" for name, s in TARGET_STRATEGIES.items()))
    parser.add_argument("--refine-until-s", type=float, default=NetTargetConfig.refine_until_s,
                        help="--strategy refine, refine_fast: a latched target stops moving once the impact is this near")
    parser.add_argument("--estimate-latency-ms", type=parse_latency_ms, dest="estimate_latency_s",
                        default=RunnerConfig.estimate_latency_s,
                        help="act on an estimate this long (robot time) after its update, or 'measured': after the "
                             "update's own wall time (for a lock-step simulator; default 0: at once, as on the robot)")
    parser.add_argument("--reach-gain", type=parse_reach_gain, default=ReachGainConfig.gain,
                        help="within --reach-gain-within-m of the target (sideways), ask the policy for a point this "
                             "many times as far from the net (default 1: the target itself; docs/onboard.md)")
    parser.add_argument("--reach-gain-within-m", type=parse_positive_metres, default=ReachGainConfig.within_m,
                        help="sideways net-to-target distance below which --reach-gain acts")
    parser.add_argument("--frontend-rate-hz", type=parse_rate_hz, default=1.0 / RunnerConfig.frontend_period_s,
                        help="estimator updates per second of robot time (default 100, the paper's rate)")
    parser.add_argument("--events", metavar="URI",
                        help=f"read events and IMU from this source instead of the robot's messages: {URI_FORMS} "
                             "(a recording is paced to real time)")
    parser.add_argument("--calibration", type=Path,
                        help="DV calibration file (.xml or .json) of the event camera (default: the paper's DVXplorer)")
    parser.add_argument("--camera-mount", type=Path, metavar="JSON",
                        help="4x4 T_base_camera (OpenCV camera axes) as JSON; with --events the default is the "
                             "robot MJCF's event_camera, without it the camera pose of the robot's POSE messages")
    parser.add_argument("--events-time-offset-us", type=parse_offset, default=None, metavar="US|auto",
                        help="robot time minus camera time (default auto: measured on each connection's first data)")
    parser.add_argument("--events-timeout-s", type=float, default=DEFAULT_EVENTS_TIMEOUT_S,
                        help="with --events: no event for this long (robot time) at a policy step -> stance")
    parser.add_argument("--noise-filter-support", type=int, default=0, metavar="N",
                        help="drop events with fewer than N events in their 8 neighbouring pixels (default 0: off; "
                             "2 for a sensor with many hot pixels or much background activity)")
    parser.add_argument("--acquisition-open-px", type=int, default=None, metavar="PX",
                        help="opening of the frontend's moving mask until a throw is established (default: the "
                             "frontend's, 2, which finds a looming ball sooner; 0: the mask's own 3 px throughout; docs/perception.md)")
    parser.add_argument("--state-timeout-s", type=float, default=0.1,
                        help="wall-clock silence of the robot after which the stance is sent")
    parser.add_argument("--duration-s", type=float, help="stop after this many seconds (default: run until killed)")
    parser.add_argument("--stats-json", type=Path, help="write drop counts and step timings here on exit")
    parser.add_argument("--log-level", default="INFO")
    return parser.parse_args(argv)


def _finite_number(text: str, acceptable: Callable[[float], bool], expected: str) -> float:
    """``text`` as a finite float that ``acceptable`` takes, else argparse's one-line error saying ``expected``."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and acceptable(value)):
        raise argparse.ArgumentTypeError(f"must be {expected}, got {text!r}")
    return value


def parse_rate_hz(text: str) -> float:
    """A positive, finite rate in Hz (argparse type)."""
    return _finite_number(text, lambda rate: rate > 0, "a positive number of updates per second")


def parse_reach_gain(text: str) -> float:
    """A finite gain >= 1 (argparse type)."""
    return _finite_number(text, lambda gain: gain >= 1.0, "a finite number >= 1")


def parse_positive_metres(text: str) -> float:
    """A positive, finite distance (argparse type)."""
    return _finite_number(text, lambda metres: metres > 0, "a positive distance in metres")


def parse_positive_int(text: str) -> int:
    """A whole number >= 1 (argparse type)."""
    if not (text.isdigit() and int(text) >= 1):
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}")
    return int(text)


def parse_offset(text: str) -> int | None:
    """``auto`` (None) or whole microseconds."""
    if text == "auto":
        return None
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'auto' or whole microseconds, got {text!r}") from None


def runner_config(args: argparse.Namespace, camera: CameraModel | None = None,
                  T_base_camera: np.ndarray | None = None) -> RunnerConfig:
    """The runner's settings that the command line sets (camera: default the reference DVXplorer)."""
    camera = camera or CameraModel.dvxplorer_reference()
    live = args.events is not None
    target = NetTargetConfig(latch_after_stable_updates=args.latch_after_stable_updates,
                             stability_tolerance_m=args.stability_tolerance_m,
                             commit_time_to_impact_s=args.commit_time_to_impact_s,
                             stable_latch_within_s=args.stable_latch_within_s, refine_until_s=args.refine_until_s)
    return RunnerConfig(camera_width=camera.width, camera_height=camera.height, sensors_from_robot=not live,
                        T_base_camera=T_base_camera, events_timeout_s=args.events_timeout_s if live else None,
                        estimate_latency_s=args.estimate_latency_s, frontend_period_s=1.0 / args.frontend_rate_hz,
                        target=TARGET_STRATEGIES[args.strategy].configure(target),
                        reach_gain=ReachGainConfig(gain=args.reach_gain, within_m=args.reach_gain_within_m))


def build(args: argparse.Namespace) -> tuple[OnboardRunner, EventSource | None, EventFeed | None]:
    """The runner and, with ``--events``, its event source and feed; bad settings raise one-line errors."""
    policy = OnnxPolicy(args.policy, args.metadata)
    source = None if args.events is None else open_event_source(args.events, realtime=True)
    try:
        camera_name = None if source is None else source.camera_name
        camera = (CameraModel.from_dv_calibration(args.calibration, camera_name) if args.calibration
                  else CameraModel.dvxplorer_reference())
        estimator = ESTIMATORS[args.estimator](camera, noise_filter_support=args.noise_filter_support,
                                               acquisition_open_px=args.acquisition_open_px)
        T_base_camera = (read_camera_mount_json(args.camera_mount) if args.camera_mount
                         else mjcf_camera_mount() if source is not None else None)
        runner = OnboardRunner(policy, estimator, runner_config(args, camera, T_base_camera))
        if source is None:
            return runner, None, None
        check_source(source, args.events, camera,
                     needs_imu=isinstance(estimator, Frontend) and estimator.config.motion_compensation)
        imu_to_camera = read_dv_calibration(args.calibration, camera_name).imu if args.calibration else None
        return runner, source, EventFeed(source, runner, imu_to_camera, args.events_time_offset_us)
    except BaseException:
        if source is not None:
            source.close()
        raise


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    logging.basicConfig(level=args.log_level, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    try:
        runner, source, feed = build(args)
    except (PolicyMetadataError, EstimatorUnavailable, EventSourceError, CalibrationError, FileNotFoundError,
            ImportError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    stop = {"now": False}

    def request_stop(signum, frame) -> None:
        stop["now"] = True

    signal.signal(signal.SIGTERM, request_stop)
    signal.signal(signal.SIGINT, request_stop)
    with UdpEndpoint(args.bind, args.robot) as endpoint:
        address = endpoint.address
        print(f"onboard runner: task {runner.metadata.task!r}, listening on {address.host}:{address.port}, "
              f"targets to {args.robot.host}:{args.robot.port}", flush=True)
        if source is not None:
            print(f"events from {args.events}: {source.resolution}, camera {source.camera_name}, "
                  f"IMU {'yes' if source.has_imu else 'no'}", flush=True)
        try:
            serve(runner, endpoint, args.state_timeout_s, args.duration_s, should_stop=lambda: stop["now"], feed=feed)
        finally:
            if source is not None:
                source.close()
    stats = runner.stats()
    if args.stats_json:
        args.stats_json.write_text(json.dumps(stats, indent=2))
    print(f"onboard runner stopped: {json.dumps({k: stats[k] for k in ('received', 'dropped', 'held_stance')})}",
          flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
