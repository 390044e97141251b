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
from legged_catch.eventsim.sampling import SampleIntervals, SamplingConfig, PROBE_STEP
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


class EventRenderLoop:
    """Renders the scene at adaptive times and feeds the samples to the event model."""

    def __init__(self, renderer: Renderer, events: EventModel, intervals: SampleIntervals, camera_pose: Callable[[np.ndarray], np.ndarray], throw: BallisticThrow | None):
        self.renderer = renderer
        self.events = events
        self.intervals = intervals
        self.camera_pose = camera_pose
        self.throw = throw
        self.full_frames = 0
        self.ball_samples = 0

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

    def _ball_interval(self, time: float) -> float:
        radius = self.renderer.scene.config.ball_radius
        poses = self.camera_pose(np.array([time, time + PROBE_STEP]))
        points = [
            (self.throw.position(t) + radius * _AXIS_POINTS - pose[:3, 3]) @ pose[:3, :3]
            for t, pose in zip((time, time + PROBE_STEP), poses)
        ]
        return self.intervals.ball(points[0], points[1], self.throw.spin_rate * radius)

    def run(self, duration: float) -> None:
        """Sample [0, duration]: full frames at the ego-motion rate, the ball's box in between."""
        time = 0.0
        frame = self.renderer.render(self.camera_pose(np.array([time]))[0], self._ball(time))
        self.events.start(time, frame.intensity)
        next_full = time + self._background_interval(time, frame.depth)
        previous_rect = self._ball_rect(time, self.camera_pose(np.array([time]))[0])
        while time < duration:
            ball_near = previous_rect is not None or self._ball_rect(next_full, self.camera_pose(np.array([next_full]))[0]) is not None
            step_ball = self._ball_interval(time) if ball_near else np.inf
            sample_time = min(next_full, time + step_ball, duration)
            T_sample = self.camera_pose(np.array([sample_time]))[0]
            current_rect = self._ball_rect(sample_time, T_sample)
            if sample_time >= next_full or sample_time >= duration:
                frame = self.renderer.render(T_sample, self._ball(sample_time))
                next_full = sample_time + self._background_interval(sample_time, frame.depth)
                self.full_frames += 1
            else:
                rect = _union(previous_rect, current_rect)
                frame = self.renderer.render(T_sample, self._ball(sample_time), rect) if rect else None
                self.ball_samples += 1
            if frame is not None:
                self.events.add_sample(sample_time, frame.intensity, frame.rect)
            previous_rect = current_rect
            time = sample_time
        self.events.background_noise(0.0, duration)

    def _background_interval(self, time: float, depth: np.ndarray) -> float:
        poses = self.camera_pose(np.array([time, time + PROBE_STEP]))
        return self.intervals.background(poses[0], poses[1], float(depth.min()))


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


def simulate_throw(config: SimulationConfig, seed: int, aimed: AimedThrow | None = None, ego: EgoMotion | None = None) -> tuple[Recording, SimulationStats]:
    """Simulate one throw; ``aimed`` and ``ego`` override the seeded throw and scripted motion."""
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    scene_rng, ego_rng, throw_rng, sensor_rng, imu_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(int(seed)).spawn(5))
    camera = config.camera
    rays = PixelRays(camera)
    scene = Scene(config.scene, scene_rng)
    if ego is None:
        scripted = ScriptedEgoMotion(config.ego_motion, ego_rng)
        ego, nominal = scripted, scripted.nominal_T_world_base()
    else:
        nominal = ego.T_world_base(np.array([config.throw.release_time]))[0]
    aimed = aimed or sample_throw(config.throw, nominal, throw_rng)
    throw = aimed.throw
    if not scene.contains(throw.release_position, margin=config.scene.ball_radius):
        raise ValueError(f"the release point {np.round(throw.release_position, 3)} lies outside the room or inside clutter; enlarge room_max/room_min or shorten the throw distance")
    base_at_start = ego.T_world_base(np.array([0.0]))[0]
    camera_start = base_at_start @ camera.T_base_camera
    if not scene.contains(camera_start[:3, 3]):
        raise ValueError(f"the camera at {np.round(camera_start[:3, 3], 3)} lies outside the room or inside clutter")

    crossing = crossing_time(throw, ego)
    duration = crossing + config.time_after_crossing_s

    def camera_pose(times: np.ndarray) -> np.ndarray:
        return ego.T_world_base(times) @ camera.T_base_camera

    event_model = EventModel(config.event_model, camera.width, camera.height, sensor_rng)
    loop = EventRenderLoop(Renderer(scene, rays), event_model, SampleIntervals(config.sampling, rays), camera_pose, throw)
    loop.run(duration)
    events = event_model.events()
    imu = simulate_imu(camera_pose, duration, config.imu, throw.gravity, imu_rng)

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
