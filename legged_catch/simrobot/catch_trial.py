"""One closed-loop throw: settle, sample a throw at the robot, render its events, run it, score it.

The events (legged_catch.eventsim) must be rendered before the throw runs, for the path the camera
will take, and the robot sways a little while it stands (up to about 2 degrees and 3 cm during a
slow throw). So the wait is rehearsed: from the settled state the robot stands in the loop for as
long as the throw lasts, the events are rendered along that logged camera path, the robot is put
back into the settled state, and the throw runs. Until the runner latches, the bridge applies the
rehearsal's joint targets, so the robot retraces the rehearsed path and the events, the IMU and the
poses it reports agree (``rehearsal_deviation_*`` checks it). The runner's answers differ from those
targets only through its memory of its previous action, which fades within about ten steps
(``rehearsal_command_gap_rad``, bridge.py). After the latch the runner's answers drive, and the
perception no longer steers the robot. The ball is ballistic (the eventsim throw) and does not
touch the robot: a catch is its centre passing through the net ring (see net_ring.py).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np
from scipy.spatial.transform import Rotation

from legged_catch.eventsim.camera import CameraConfig
from legged_catch.eventsim.ego_motion import LoggedEgoMotion
from legged_catch.eventsim.recording import Recording
from legged_catch.eventsim.simulator import SimulationConfig, crossing_time, simulate_throw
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
    rehearsal_margin_s: float = 0.1  # rehearse the wait this much past the crossing seen from the settled pose


@dataclass(frozen=True)
class TrialResult:
    speed: float
    aim_offset_yz_m: tuple[float, float]  # aim point - net centre along the base's y (lateral) and z (up)
    caught: bool
    crossing_distance_m: float | None
    first_ball_view_to_latch_ms: float | None
    latched_target_error_m: float | None  # |latched target - true impact point|, both in the standing base frame
    started_latched: bool  # the runner still held a latch from before when the ball left: not a clean throw
    rehearsal_deviation_deg: float  # largest rotation of the base from its rehearsed path before the latch
    rehearsal_deviation_m: float  # largest shift of the base from its rehearsed path before the latch
    rehearsal_command_gap_rad: float  # max |runner's answer - rehearsed joint target| at the last retraced step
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
    ego, rehearsal = rehearse_standing(bridge, robot, crossing_time(aimed.throw, StaticEgoMotion(base))
                                       + sim_config.time_after_crossing_s + config.rehearsal_margin_s, config.episode_gap_s)
    recording, _ = simulate_throw(sim_config, seed, aimed=aimed, ego=ego)
    bridge.drain()  # the runner's watchdog stance while the events were rendered
    offset_s = robot.data.time
    offset_us = robot.t_us
    if announce is not None:
        announce(recording, offset_us, ego.T_world_base(np.array([recording.crossing_t_us * 1e-6]))[0])
    log = bridge.run(recording.duration_s + config.flight_margin_s, events=RecordedEvents(recording, offset_us),
                     ball=OffsetBall(aimed.throw, offset_s), rehearsal=rehearsal)
    deviation_deg, deviation_m = rehearsal_deviation(log, ego, offset_s)
    seen_us = first_ball_view_us(recording, offset_us)
    latency = (log.latch_t_us - seen_us) / 1e3 if log.latch_t_us is not None and seen_us is not None else None
    error = (None if log.latched_target_b is None
             else float(np.linalg.norm(log.latched_target_b - recording.crossing_point_base)))
    lateral, vertical = (float(v) for v in aimed.aim_offset_in_plane)
    return TrialResult(aimed.speed, (lateral, vertical), log.caught, log.crossing_distance_m, latency, error,
                       bool(settle.last_flags & TargetFlags.TARGET_LATCHED), deviation_deg, deviation_m,
                       log.replay_gap_rad, log)


def rehearse_standing(bridge: LockstepBridge, robot: MujocoRobot, duration_s: float,
                      gap_s: float) -> tuple[LoggedEgoMotion, EpisodeLog]:
    """Let the robot stand in the loop for ``duration_s`` from now, then put it back into this state with its
    clock ``duration_s + gap_s`` later; returns the logged base path (time 0 at the rehearsal's start) and
    the rehearsal's log (its joint targets, to retrace)."""
    snapshot, start_s, start_pose = robot.snapshot(), robot.data.time, robot.T_world_base
    log = bridge.run(duration_s)
    ego = LoggedEgoMotion(np.array([start_s, *log.base_t_s]) - start_s, np.array([start_pose, *log.base_poses]))
    robot.restore(snapshot, time_s=robot.data.time + gap_s)
    return ego, log


def rehearsal_deviation(log: EpisodeLog, ego: LoggedEgoMotion, offset_s: float) -> tuple[float, float]:
    """How far the base strayed from its rehearsed path while it waited for the latch (degrees, metres)."""
    times = np.array(log.base_t_s)
    waiting = times < (np.inf if log.latch_t_us is None else log.latch_t_us * 1e-6)
    if not waiting.any():
        return 0.0, 0.0
    actual, rehearsed = np.array(log.base_poses)[waiting], ego.T_world_base(times[waiting] - offset_s)
    relative = Rotation.from_matrix(np.einsum("nji,njk->nik", rehearsed[:, :3, :3], actual[:, :3, :3]))
    return (float(np.degrees(relative.magnitude()).max()),
            float(np.linalg.norm(actual[:, :3, 3] - rehearsed[:, :3, 3], axis=1).max()))
