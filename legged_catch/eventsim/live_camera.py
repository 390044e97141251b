"""The event camera of a robot that moves as it likes: events rendered from the poses it reports, as they come.

A closed loop cannot render a throw in advance, because the robot's path depends on what it sees.
``LiveEventCamera`` is told each pose the camera went through (e.g. after every physics step) and
renders the scene between them with the same adaptive sampling, ESIM event model and background
noise as ``simulate_throw``, interpolating the pose inside each interval (positions linearly,
rotations along the shortest arc). Its sampling is causal: it measures the camera's motion over
the moments before a sample, not after it, so it never waits for a pose it has not been told.
An event is handed on once it is final, i.e. once every pixel has been sampled past its time (up
to the last full frame) and its background noise drawn (a millisecond grid). With
``SamplingConfig.full_frame_grid_s`` set to the period of the reported poses, each report makes
every event up to it final. The events do not depend on how the path was cut into intervals.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from legged_catch.eventsim.camera import PixelRays
from legged_catch.eventsim.event_model import EventModel, Events, rounded_in_time_order
from legged_catch.eventsim.renderer import Renderer
from legged_catch.eventsim.sampling import SampleIntervals, grid_time
from legged_catch.eventsim.scene import Scene
from legged_catch.eventsim.simulator import (EventRenderLoop, PoseNotYetKnown, RandomStreams, SimulationConfig,
                                             check_throw_fits)
from legged_catch.eventsim.throw import BallisticThrow

NOISE_CHUNK_S = 1e-3  # background noise is drawn per millisecond of sensor time, on a fixed grid


class CameraTrack:
    """Camera poses reported at increasing times, interpolated between them; asking past the newest raises
    PoseNotYetKnown."""

    def __init__(self, time_s: float, T_world_camera: np.ndarray):
        self._times: list[float] = []
        self._rotations: list[np.ndarray] = []
        self._positions: list[np.ndarray] = []
        self._arcs: list[np.ndarray] = []  # rotation vector from each pose to the next, in the earlier frame
        self.append(time_s, T_world_camera)

    @property
    def newest_s(self) -> float:
        return self._times[-1]

    def append(self, time_s: float, T_world_camera: np.ndarray) -> None:
        pose = np.asarray(T_world_camera, dtype=np.float64)
        if pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
            raise ValueError(f"a camera pose must be a finite 4x4 matrix, got shape {pose.shape}")
        if self._times and not time_s > self._times[-1]:
            raise ValueError(f"camera poses must come at increasing times: {time_s} s after {self._times[-1]} s")
        if self._times:
            relative = self._rotations[-1].T @ pose[:3, :3]
            self._arcs.append(Rotation.from_matrix(relative).as_rotvec())
        self._times.append(float(time_s))
        self._rotations.append(pose[:3, :3].copy())
        self._positions.append(pose[:3, 3].copy())

    def __call__(self, times: np.ndarray) -> np.ndarray:
        times = np.atleast_1d(np.asarray(times, dtype=np.float64))
        if times.min() < self._times[0]:
            raise ValueError(f"camera pose at {times.min():.6f} s asked, before the first at {self._times[0]:.6f} s")
        if times.max() > self._times[-1]:
            raise PoseNotYetKnown(f"camera pose at {times.max():.6f} s asked, known up to {self._times[-1]:.6f} s")
        poses = np.tile(np.eye(4), (times.size, 1, 1))
        for row, time in enumerate(times):
            index = min(int(np.searchsorted(self._times, time, side="right")) - 1, len(self._times) - 2)
            if index < 0:  # a single pose so far, asked at its own time
                poses[row, :3, :3], poses[row, :3, 3] = self._rotations[0], self._positions[0]
                continue
            t0, t1 = self._times[index], self._times[index + 1]
            fraction = (time - t0) / (t1 - t0)
            turn = Rotation.from_rotvec(fraction * self._arcs[index]).as_matrix()
            poses[row, :3, :3] = self._rotations[index] @ turn
            poses[row, :3, 3] = self._positions[index] + fraction * (self._positions[index + 1] - self._positions[index])
        return poses


class LiveEventCamera:
    """Events of one throw (``throw`` in this camera's time, 0 at the first pose), rendered as the poses come.

    The scene and the sensor (per-pixel thresholds, noise) come from ``seed`` exactly as in
    ``simulate_throw(config, seed)``, so a camera held still sees what the offline simulation renders.
    """

    def __init__(self, config: SimulationConfig, seed: int, throw: BallisticThrow, T_world_camera_start: np.ndarray):
        streams = RandomStreams.from_seed(seed)
        camera = config.camera
        rays = PixelRays(camera)
        scene = Scene(config.scene, streams.scene)
        check_throw_fits(scene, throw, np.asarray(T_world_camera_start)[:3, 3])
        self.track = CameraTrack(0.0, T_world_camera_start)
        self.events = EventModel(config.event_model, camera.width, camera.height, streams.sensor)
        self.loop = EventRenderLoop(Renderer(scene, rays), self.events, SampleIntervals(config.sampling, rays),
                                    self.track, throw, causal=True)
        self._grid_s = config.sampling.full_frame_grid_s
        self._noise_chunks = 0  # drawn so far, from time 0 on
        self._pending = tuple(np.zeros(0, dtype=dtype) for dtype in (np.uint16, np.uint16, np.float64, np.int8))
        self.final_until_s = 0.0  # every event up to this time has been handed on

    def advance(self, time_s: float, T_world_camera: np.ndarray) -> Events:
        """The camera is at ``T_world_camera`` at ``time_s``; returns the events that became final since the
        last call, in time order (times in microseconds of this camera's clock)."""
        self.track.append(time_s if self._grid_s is None else grid_time(time_s, self._grid_s), T_world_camera)
        while True:
            try:
                self.loop.step()
            except PoseNotYetKnown:
                break
        sampled_s = self.loop.last_full_time or 0.0
        while (self._noise_chunks + 1) * NOISE_CHUNK_S <= sampled_s + 1e-9:  # (a full frame on the 5 ms grid counts)
            self.events.background_noise(self._noise_chunks * NOISE_CHUNK_S, (self._noise_chunks + 1) * NOISE_CHUNK_S)
            self._noise_chunks += 1
        final_s = self._noise_chunks * NOISE_CHUNK_S  # sampled, and its noise drawn
        x, y, t, p = (np.concatenate([old, new]) for old, new in zip(self._pending, self.events.take_fired()))
        ready = t <= final_s
        self._pending = (x[~ready], y[~ready], t[~ready], p[~ready])
        self.final_until_s = final_s
        return rounded_in_time_order(x[ready], y[ready], t[ready], p[ready])
