"""One closed-loop throw: settle, sample a throw at the robot, render its events, run it, score it.

The events are rendered (legged_catch.eventsim) for the camera pose of the settled robot, before
the throw runs. That is exact while the robot stands still, and the robot stands until the
runner latches its target; after the latch the perception no longer steers the robot. The
ball is ballistic (the eventsim throw) and does not touch the robot: a catch is its centre
passing through the net ring (see net_ring.py).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from legged_catch.eventsim.camera import CameraConfig
from legged_catch.eventsim.recording import Recording
from legged_catch.eventsim.simulator import SimulationConfig, simulate_throw
from legged_catch.eventsim.throw import BallisticThrow, sample_throw
from legged_catch.onboard.messages import TargetFlags
from legged_catch.simrobot.bridge import EpisodeLog, LockstepBridge
from legged_catch.simrobot.robot import MujocoRobot

# Paper Table I: the catch evaluation's speed bins (label, release speed range in m/s, published catch rate).
SPEED_BINS = (("<8", (5.0, 8.0), 0.81), ("<10", (8.0, 10.0), 0.88), ("<12", (10.0, 12.0), 0.92), ("<15", (12.0, 15.0), 0.83))


@dataclass(frozen=True)
class TrialConfig:
    settle_s: float = 1.5  # stand in the loop before the throw (with the gap, longer than the runner's max latch)
    episode_gap_s: float = 1.0  # robot clock skipped at each reset, so every stream keeps moving forward
    flight_margin_s: float = 0.5  # simulate this long past the recording if the ball has not crossed yet


@dataclass(frozen=True)
class TrialResult:
    speed: float
    aim_offset_yz_m: tuple[float, float]  # aim point - net centre along the base's y (lateral) and z (up)
    caught: bool
    crossing_distance_m: float | None
    first_ball_view_to_latch_ms: float | None
    latched_target_error_m: float | None  # |latched target - true impact point|, both in the settled base frame
    started_latched: bool  # the runner still held a latch from before when the ball left: not a clean throw
    log: EpisodeLog

    @property
    def aim_deviation_m(self) -> float:
        return float(np.hypot(*self.aim_offset_yz_m))


class StaticEgoMotion:
    """The base pose of the settled robot, at every time (eventsim's EgoMotion protocol)."""

    def __init__(self, T_world_base: np.ndarray):
        self.pose = np.asarray(T_world_base, dtype=np.float64)

    def T_world_base(self, times: np.ndarray) -> np.ndarray:
        return np.repeat(self.pose[None], len(np.atleast_1d(times)), axis=0)


class RecordedEvents:
    """Stream a recording's events on the robot clock (recording time 0 = ``offset_us``)."""

    def __init__(self, recording: Recording, offset_us: int):
        self.t_us = recording.events_t_us.astype(np.int64) + offset_us
        self.x, self.y, self.p = recording.events_x, recording.events_y, (recording.events_p > 0).astype(np.uint8)

    def between(self, t0_us: int, t1_us: int):
        lo, hi = np.searchsorted(self.t_us, [t0_us, t1_us], side="right")
        return self.x[lo:hi], self.y[lo:hi], self.t_us[lo:hi], self.p[lo:hi]


class OffsetBall:
    def __init__(self, throw: BallisticThrow, offset_s: float):
        self.throw, self.offset_s = throw, offset_s

    def position(self, t: float) -> np.ndarray:
        return self.throw.position(t - self.offset_s)


def camera_config_for(robot: MujocoRobot, base: CameraConfig = CameraConfig()) -> CameraConfig:
    """The eventsim camera at the robot MJCF's camera mount (eventsim models a pitch-only mount)."""
    forward = robot.T_base_camera[:3, 2]
    pitch_up_deg = float(np.degrees(np.arctan2(forward[2], forward[0])))
    config = replace(base, position_in_base=tuple(robot.T_base_camera[:3, 3]), pitch_up_deg=pitch_up_deg)
    if not np.allclose(config.T_base_camera, robot.T_base_camera, atol=1e-6):
        raise ValueError("the robot's event camera is rolled or yawed; the event simulator models pitch only")
    return config


def pitch_camera(robot: MujocoRobot, pitch_up_deg: float) -> None:
    """Re-mount the robot's event camera at the MJCF position, pitched up about base y."""
    robot.T_base_camera = replace(camera_config_for(robot), pitch_up_deg=pitch_up_deg).T_base_camera


def first_ball_view_us(recording: Recording, offset_us: int) -> int | None:
    """Robot time the ball centre first projects into the (undistorted) image after release."""
    fx, fy, cx, cy = recording.camera_intrinsics
    width, height = recording.camera_size
    after = recording.pose_t_us >= recording.release_t_us
    T_camera_world = np.linalg.inv(recording.T_world_camera[after])
    ball = np.einsum("nij,nj->ni", T_camera_world[:, :3, :3], recording.ball_position_world[after]) + T_camera_world[:, :3, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        u, v = fx * ball[:, 0] / ball[:, 2] + cx, fy * ball[:, 1] / ball[:, 2] + cy
    visible = (ball[:, 2] > 0) & (u >= 0) & (u < width) & (v >= 0) & (v < height)
    return int(recording.pose_t_us[after][visible][0]) + offset_us if visible.any() else None


def run_trial(bridge: LockstepBridge, robot: MujocoRobot, default_joint_pos: np.ndarray, sim_config: SimulationConfig,
              speed_range: tuple[float, float], seed: int, config: TrialConfig = TrialConfig(),
              announce: Callable[[Recording, int, np.ndarray], None] | None = None) -> TrialResult:
    """``announce(recording, offset_us, T_world_base)``, if given, learns each throw before it flies (a
    sim-only estimator, truth_estimator.py)."""
    rng = np.random.default_rng(seed)
    robot.reset(default_joint_pos, time_s=robot.data.time + config.episode_gap_s)
    settle = bridge.run(config.settle_s)
    bridge.drain()
    base = robot.T_world_base
    aimed = sample_throw(replace(sim_config.throw, speed_range=speed_range), base, rng)
    recording, _ = simulate_throw(sim_config, seed, aimed=aimed, ego=StaticEgoMotion(base))
    bridge.drain()  # the runner's watchdog stance while the events were rendered
    offset_s = robot.data.time
    offset_us = robot.t_us
    if announce is not None:
        announce(recording, offset_us, base)
    log = bridge.run(recording.duration_s + config.flight_margin_s, events=RecordedEvents(recording, offset_us),
                     ball=OffsetBall(aimed.throw, offset_s))
    seen_us = first_ball_view_us(recording, offset_us)
    latency = (log.latch_t_us - seen_us) / 1e3 if log.latch_t_us is not None and seen_us is not None else None
    error = (None if log.latched_target_b is None
             else float(np.linalg.norm(log.latched_target_b - recording.crossing_point_base)))
    lateral, vertical = (float(v) for v in aimed.aim_offset_in_plane)
    return TrialResult(aimed.speed, (lateral, vertical), log.caught,
                       log.crossing_distance_m, latency, error, bool(settle.last_flags & TargetFlags.TARGET_LATCHED), log)
