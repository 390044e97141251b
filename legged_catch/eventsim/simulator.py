"""Simulate one throw end to end: scene, ego-motion, ball flight, rendering, events, IMU, truth.

Randomness comes from one seed split into independent streams (scene, ego-motion, throw,
sensor, IMU), so changing, say, the throw ranges leaves the room and the sensor unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from legged_catch.eventsim.camera import CameraConfig, PixelRays
from legged_catch.eventsim.ego_motion import EgoMotion, ScriptedEgoMotion, ScriptedEgoMotionConfig
from legged_catch.eventsim.event_model import EventModel, EventModelConfig
from legged_catch.eventsim.ground_truth import impact_on_plane, impact_point_in_base
from legged_catch.eventsim.imu import ImuConfig, simulate_imu
from legged_catch.eventsim.recording import FORMAT_VERSION, Recording
from legged_catch.eventsim.renderer import BallState, PixelRect, Renderer
from legged_catch.eventsim.sampling import PROBE_STEP, SampleIntervals, SamplingConfig, next_grid_time
from legged_catch.eventsim.scene import Scene, SceneConfig
from legged_catch.eventsim.throw import AimedThrow, BallisticThrow, ThrowConfig, sample_throw
from legged_catch.eventsim.validation import require_non_negative, require_positive

_AXIS_POINTS = np.vstack([np.zeros(3), np.eye(3), -np.eye(3)])


@dataclass(frozen=True)
class SimulationConfig:
    """Everything that defines a simulated throw, apart from the seed."""

    camera: CameraConfig = field(default_factory=CameraConfig)
    scene: SceneConfig = field(default_factory=SceneConfig)
    throw: ThrowConfig = field(default_factory=ThrowConfig)
    ego_motion: ScriptedEgoMotionConfig = field(default_factory=ScriptedEgoMotionConfig)
    event_model: EventModelConfig = field(default_factory=EventModelConfig)
    imu: ImuConfig = field(default_factory=ImuConfig)
    sampling: SamplingConfig = field(default_factory=SamplingConfig)
    pose_rate_hz: float = 400.0
    time_after_crossing_s: float = 0.02

    def __post_init__(self) -> None:
        require_positive("simulation pose_rate_hz", self.pose_rate_hz)
        require_non_negative("simulation time_after_crossing_s", self.time_after_crossing_s)


def crossing_time(throw: BallisticThrow, ego: EgoMotion, iterations: int = 8) -> float:
    """Time the ball crosses the catching plane of the moving base (fixed-point iteration:
    the base moves slowly, so the plane at the last guess gives the next one)."""
    guess = throw.release_time
    for _ in range(iterations):
        times, _ = impact_on_plane(throw, ego.T_world_base(np.array([guess])))
        if not np.isfinite(times[0]):
            raise ValueError("the throw never reaches the robot's catching plane")
        guess = float(times[0])
    return guess


class PoseNotYetKnown(LookupError):
    """A live camera has not reported its pose for the time a render decision needs (live_camera.py)."""


class EventRenderLoop:
    """Renders the scene at adaptive times and feeds the samples to the event model.

    ``step`` renders one sample at a time, and asks for every camera pose it needs before it changes
    anything, so that a live camera whose poses arrive piece by piece (live_camera.py) can stop at a
    ``PoseNotYetKnown`` and resume later on exactly the schedule that the whole path would give. A
    ``causal`` loop measures the camera's motion over the ``PROBE_STEP`` before a sample instead of
    the one after it, so that it can render a sample as soon as the camera's pose at it is known.
    """

    def __init__(self, renderer: Renderer, events: EventModel, intervals: SampleIntervals, camera_pose: Callable[[np.ndarray], np.ndarray], throw: BallisticThrow | None,
                 causal: bool = False):
        self.causal = causal
        self.renderer = renderer
        self.events = events
        self.intervals = intervals
        self.camera_pose = camera_pose
        self.throw = throw
        self.full_frames = 0
        self.ball_samples = 0
        self.time: float | None = None  # of the last sample; None before the first
        self.last_full_time: float | None = None  # every pixel has been sampled up to here
        self._next_full = 0.0
        self._previous_rect: PixelRect | None = None

    def _ball(self, time: float) -> BallState | None:
        if self.throw is None:
            return None
        return BallState(self.throw.position(time), self.throw.rotation(time))

    def _ball_rect(self, time: float, T_world_camera: np.ndarray) -> PixelRect | None:
        if self.throw is None:
            return None
        rect = self.renderer.ball_rect(self.throw.position(time), T_world_camera)
        if rect is None:
            return None
        margin = self.intervals.config.ball_margin_px
        width, height = self.renderer.full_rect[2], self.renderer.full_rect[3]
        return (max(rect[0] - margin, 0), max(rect[1] - margin, 0), min(rect[2] + margin, width), min(rect[3] + margin, height))

    def _probe(self, time: float) -> np.ndarray:
        """Camera poses (2, 4, 4) at ``time`` and PROBE_STEP later (causal: the motion of the step before, continued)."""
        if not self.causal:
            return self.camera_pose(np.array([time, time + PROBE_STEP]))
        before, now = self.camera_pose(np.array([max(time - PROBE_STEP, 0.0), time]))
        return np.stack([now, now @ np.linalg.inv(before) @ now])

    def _next_full_after(self, time: float, interval: float) -> float:
        grid = self.intervals.config.full_frame_grid_s
        return time + interval if grid is None else min(time + interval, next_grid_time(time, grid))

    def _ball_interval(self, time: float) -> float:
        radius = self.renderer.scene.config.ball_radius
        poses = self._probe(time)
        points = [
            (self.throw.position(t) + radius * _AXIS_POINTS - pose[:3, 3]) @ pose[:3, :3]
            for t, pose in zip((time, time + PROBE_STEP), poses)
        ]
        return self.intervals.ball(points[0], points[1], self.throw.spin_rate * radius)

    def run(self, duration: float) -> None:
        """Sample [0, duration]: full frames at the ego-motion rate, the ball's box in between."""
        while self.time is None or self.time < duration:
            self.step(duration)
        self.events.background_noise(0.0, duration)

    def step(self, end: float = np.inf) -> None:
        """Render the next sample (the first is a full frame at time 0; ``end`` is always sampled, in full).

        Raises PoseNotYetKnown, having changed nothing, when a camera pose it needs is not known yet."""
        if self.time is None:
            self._begin()
            return
        time, next_full, previous_rect = self.time, self._next_full, self._previous_rect
        ball_near = previous_rect is not None or self._ball_rect(next_full, self.camera_pose(np.array([next_full]))[0]) is not None
        step_ball = self._ball_interval(time) if ball_near else np.inf
        sample_time = min(next_full, time + step_ball, end)
        T_sample = self.camera_pose(np.array([sample_time]))[0]
        full = sample_time >= next_full or sample_time >= end
        probe = self._probe(sample_time) if full else None
        current_rect = self._ball_rect(sample_time, T_sample)
        if full:
            frame = self.renderer.render(T_sample, self._ball(sample_time))
            self._next_full = self._next_full_after(sample_time, self.intervals.background(probe[0], probe[1], float(frame.depth.min())))
            self.full_frames += 1
            self.last_full_time = sample_time
        else:
            rect = _union(previous_rect, current_rect)
            frame = self.renderer.render(T_sample, self._ball(sample_time), rect) if rect else None
            self.ball_samples += 1
        if frame is not None:
            self.events.add_sample(sample_time, frame.intensity, frame.rect)
        self._previous_rect = current_rect
        self.time = sample_time

    def _begin(self) -> None:
        probe = self._probe(0.0)
        T_start = self.camera_pose(np.array([0.0]))[0]
        frame = self.renderer.render(T_start, self._ball(0.0))
        self.events.start(0.0, frame.intensity)
        self._next_full = self._next_full_after(0.0, self.intervals.background(probe[0], probe[1], float(frame.depth.min())))
        self._previous_rect = self._ball_rect(0.0, T_start)
        self.time = self.last_full_time = 0.0


def _union(a: PixelRect | None, b: PixelRect | None) -> PixelRect | None:
    if a is None or b is None:
        return a or b
    return (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))


@dataclass
class SimulationStats:
    """How much work a simulation took (for speed reports)."""

    full_frames: int
    ball_samples: int
    event_count: int


@dataclass(frozen=True)
class RandomStreams:
    """Independent generators split from one seed, so that changing one part leaves the others as they were."""

    scene: np.random.Generator
    ego: np.random.Generator
    throw: np.random.Generator
    sensor: np.random.Generator
    imu: np.random.Generator

    @classmethod
    def from_seed(cls, seed: int) -> "RandomStreams":
        if not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        return cls(*(np.random.default_rng(s) for s in np.random.SeedSequence(int(seed)).spawn(5)))


def check_throw_fits(scene: Scene, throw: BallisticThrow, camera_position: np.ndarray) -> None:
    """Refuse a throw released outside the room (or inside clutter), or a camera placed there."""
    if not scene.contains(throw.release_position, margin=scene.config.ball_radius):
        raise ValueError(f"the release point {np.round(throw.release_position, 3)} lies outside the room or inside clutter; enlarge room_max/room_min or shorten the throw distance")
    if not scene.contains(camera_position):
        raise ValueError(f"the camera at {np.round(camera_position, 3)} lies outside the room or inside clutter")


def simulate_throw(config: SimulationConfig, seed: int, aimed: AimedThrow | None = None, ego: EgoMotion | None = None) -> tuple[Recording, SimulationStats]:
    """Simulate one throw; ``aimed`` and ``ego`` override the seeded throw and scripted motion."""
    streams = RandomStreams.from_seed(seed)
    camera = config.camera
    rays = PixelRays(camera)
    scene = Scene(config.scene, streams.scene)
    if ego is None:
        scripted = ScriptedEgoMotion(config.ego_motion, streams.ego)
        ego, nominal = scripted, scripted.nominal_T_world_base()
    else:
        nominal = ego.T_world_base(np.array([config.throw.release_time]))[0]
    aimed = aimed or sample_throw(config.throw, nominal, streams.throw)
    throw = aimed.throw
    check_throw_fits(scene, throw, (ego.T_world_base(np.array([0.0]))[0] @ camera.T_base_camera)[:3, 3])

    crossing = crossing_time(throw, ego)
    duration = crossing + config.time_after_crossing_s

    def camera_pose(times: np.ndarray) -> np.ndarray:
        return ego.T_world_base(times) @ camera.T_base_camera

    event_model = EventModel(config.event_model, camera.width, camera.height, streams.sensor)
    loop = EventRenderLoop(Renderer(scene, rays), event_model, SampleIntervals(config.sampling, rays), camera_pose, throw)
    loop.run(duration)
    events = event_model.events()
    imu = simulate_imu(camera_pose, duration, config.imu, throw.gravity, streams.imu)

    pose_times = np.arange(0.0, duration, 1.0 / config.pose_rate_hz)
    base_poses = ego.T_world_base(pose_times)
    impact_times, _ = impact_on_plane(throw, base_poses)
    crossing_base = ego.T_world_base(np.array([crossing]))
    to_us = lambda seconds: np.round(np.asarray(seconds) * 1e6).astype(np.int64)
    recording = Recording(
        events_x=events.x,
        events_y=events.y,
        events_t_us=events.t,
        events_p=events.p,
        imu_t_us=to_us(imu.t),
        imu_gyro_rad_s=imu.gyro,
        imu_acc_m_s2=imu.acc,
        imu_gyro_bias=imu.gyro_bias,
        imu_acc_bias=imu.acc_bias,
        pose_t_us=to_us(pose_times),
        T_world_camera=camera_pose(pose_times),
        T_world_base=base_poses,
        ball_position_world=throw.position(pose_times),
        impact_point_base=impact_point_in_base(throw, base_poses),
        impact_time_us=to_us(impact_times),
        release_t_us=to_us(throw.release_time),
        crossing_t_us=to_us(crossing),
        release_position=throw.release_position,
        release_velocity=throw.release_velocity,
        gravity=throw.gravity,
        crossing_point_base=impact_point_in_base(throw, crossing_base)[0],
        camera_size=(camera.width, camera.height),
        camera_intrinsics=(camera.fx, camera.fy, camera.cx, camera.cy),
        camera_distortion=camera.dist,
        T_base_camera=camera.T_base_camera,
        ball_diameter=2 * config.scene.ball_radius,
        speed=aimed.speed,
        aim_deviation=float(np.linalg.norm(aimed.aim_offset_in_plane)),
        net_center_base=config.throw.net_center_in_base,
        seed=seed,
        format_version=FORMAT_VERSION,
    )
    return recording, SimulationStats(loop.full_frames, loop.ball_samples, len(events))
