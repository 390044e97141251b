"""Analytic event streams for the frontend's tests and benchmark (not a camera simulator), and
uniform random ones at a given rate for the event sources' (:func:`uniform_recording`).

A camera at the origin rotates at a constant rate over a textured background at infinity while
a textured ball flies along a parabola; events follow a minimal contrast-threshold model (log
intensity, per-pixel reference, timestamps interpolated within a render step). Everything is
defined in the frame of the camera at t = 0 ("c0": x right, y down, z forward), so ground
truth (ball pixel position and radius, camera rotation) is exact and cheap. The full scene
simulator with rooms, lenses and IMU noise lives in ``legged_catch.eventsim``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from legged_catch.perception.camera import CameraModel
from legged_catch.perception.event_io import Recording


@dataclass(frozen=True)
class SyntheticScene:
    """A rotating camera, a background texture at infinity and one ball, all in the c0 frame."""

    camera: CameraModel
    duration_s: float = 0.1
    gyro_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)  # camera rate, camera frame
    ball_p0: tuple[float, float, float] = (0.0, 0.0, 3.0)  # m, c0 frame, at t = 0
    ball_v0: tuple[float, float, float] = (1.0, 0.0, 0.0)  # m/s, c0 frame
    gravity: tuple[float, float, float] = (0.0, 0.0, 0.0)  # m/s^2, c0 frame (down is +y)
    ball_radius_m: float = 0.05
    background_contrast: float = 0.35
    texture_frequency: float = 60.0  # rad^-1 of bearing: the background's spatial frequency
    texture_sharpness: float = 3.0  # > 1 gives patches with sharp edges, like real clutter
    ball_brightness: float = 0.03  # darker than any background patch, so its outline always fires
    ball_texture: float = 0.2  # relative amplitude of the stripes printed on the ball
    contrast_threshold: float = 0.2
    step_s: float = 2.5e-4
    seed: int = 0
    # Sensor noise: background activity per pixel (1 Hz = 300 kev/s at 640x480) and a fixed
    # share of hot pixels firing at their own rate, both of random polarity.
    noise_rate_hz: float = 0.0
    hot_pixel_fraction: float = 0.0
    hot_pixel_rate_hz: float = 50.0

    def camera_rotation(self, t_s: float) -> np.ndarray:
        """R_c0_c(t): rotation from the camera frame at ``t_s`` to the c0 frame."""
        rotation, _ = cv2.Rodrigues(np.asarray(self.gyro_rad_s, dtype=float) * t_s)
        return rotation

    def ball_position(self, t_s: float) -> np.ndarray:
        """Ball centre in the c0 frame."""
        return np.asarray(self.ball_p0) + np.asarray(self.ball_v0) * t_s + 0.5 * np.asarray(self.gravity) * t_s**2

    def ball_in_image(self, t_s: float) -> tuple[np.ndarray, float]:
        """Ball centre (u, v) in the rectified image and its radius in pixels at ``t_s``."""
        p_camera = self.camera_rotation(t_s).T @ self.ball_position(t_s)
        centre = np.array([self.camera.fx * p_camera[0] / p_camera[2] + self.camera.cx,
                           self.camera.fy * p_camera[1] / p_camera[2] + self.camera.cy])
        return centre, self.camera.focal_length * self.ball_radius_m / p_camera[2]


@dataclass(frozen=True)
class SyntheticEvents:
    """Events (sensor pixels, microseconds, polarity +-1) and the constant gyro rate."""

    x: np.ndarray
    y: np.ndarray
    t_us: np.ndarray
    p: np.ndarray
    gyro_rad_s: np.ndarray

    @property
    def rate_ev_s(self) -> float:
        span = (self.t_us[-1] - self.t_us[0]) * 1e-6 if self.t_us.size > 1 else 0.0
        return self.t_us.size / span if span > 0 else 0.0


class _Renderer:
    """Log intensity of every sensor pixel at time t."""

    def __init__(self, scene: SyntheticScene) -> None:
        self.scene = scene
        camera = scene.camera
        xy = camera.normalised_lookup
        bearings = np.column_stack([xy, np.ones(len(xy), dtype=np.float32)])
        self.bearings = bearings / np.linalg.norm(bearings, axis=1, keepdims=True)
        self.rectified = xy * [camera.fx, camera.fy] + [camera.cx, camera.cy]
        rng = np.random.default_rng(scene.seed)
        directions = rng.normal(size=(4, 3))
        self.wave_projection = np.ascontiguousarray((directions / np.linalg.norm(directions, axis=1, keepdims=True)).T, dtype=np.float32)
        self.wave_phases = rng.uniform(0, 2 * np.pi, size=4).astype(np.float32)

        self.static_background = self.background(0.0) if not np.any(scene.gyro_rad_s) else None

    def background(self, t_s: float) -> np.ndarray:
        scene = self.scene
        rotation = np.ascontiguousarray(scene.camera_rotation(t_s).T, dtype=np.float32)
        waves = np.sin(np.float32(scene.texture_frequency) * (self.bearings @ rotation) @ self.wave_projection + self.wave_phases)
        return 0.5 + scene.background_contrast * np.tanh(scene.texture_sharpness * waves.sum(axis=1))

    def log_intensity(self, t_s: float) -> np.ndarray:
        scene = self.scene
        intensity = self.static_background.copy() if self.static_background is not None else self.background(t_s)
        centre, radius = scene.ball_in_image(t_s)
        if radius <= 0:  # ball behind the camera
            return np.log(1e-3 + intensity.astype(np.float64))
        offset = (self.rectified - centre) / radius
        on_ball = np.einsum("ij,ij->i", offset, offset) < 1.0
        stripes = np.sin(6.0 * offset[on_ball, 0]) * np.cos(6.0 * offset[on_ball, 1])
        intensity[on_ball] = scene.ball_brightness * (1.0 + scene.ball_texture * stripes)
        return np.log(1e-3 + intensity.astype(np.float64))


def _noise_events(scene: SyntheticScene) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Background-activity and hot-pixel events (flat pixel, time in s, polarity) of ``scene``."""
    rng = np.random.default_rng(scene.seed + 1)
    n_pixels = scene.camera.width * scene.camera.height
    background = rng.integers(0, n_pixels, rng.poisson(scene.noise_rate_hz * n_pixels * scene.duration_s))
    hot = rng.choice(n_pixels, int(round(scene.hot_pixel_fraction * n_pixels)), replace=False)
    pixel = np.concatenate([background, np.repeat(hot, rng.poisson(scene.hot_pixel_rate_hz * scene.duration_s, hot.size))])
    return pixel, rng.uniform(0.0, scene.duration_s, pixel.size), rng.choice(np.array([-1, 1], dtype=np.int8), pixel.size)


def simulate_events(scene: SyntheticScene) -> SyntheticEvents:
    """Events of ``scene`` from t = 0 to ``duration_s``, sorted by time."""
    renderer = _Renderer(scene)
    threshold = scene.contrast_threshold
    reference = renderer.log_intensity(0.0)
    previous = reference.copy()
    pixels, times, polarities = [], [], []
    n_steps = int(np.ceil(scene.duration_s / scene.step_s))
    for step in range(1, n_steps + 1):
        t_prev, t_now = (step - 1) * scene.step_s, min(step * scene.step_s, scene.duration_s)
        current = renderer.log_intensity(t_now)
        delta = current - reference
        crossings = np.floor(np.abs(delta) / threshold).astype(np.int64)
        fired = np.nonzero(crossings)[0]
        if fired.size:
            counts = crossings[fired]
            sign = np.sign(delta[fired])
            pixel = np.repeat(fired, counts)
            k = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts) + 1
            level = reference[pixel] + np.repeat(sign, counts) * k * threshold
            change = current[pixel] - previous[pixel]
            fraction = np.clip((level - previous[pixel]) / np.where(change == 0, 1.0, change), 0.0, 1.0)
            pixels.append(pixel)
            times.append(t_prev + fraction * (t_now - t_prev))
            polarities.append(np.repeat(sign, counts).astype(np.int8))
            reference[fired] += sign * counts * threshold
        previous = current
    noise = _noise_events(scene)
    pixels.append(noise[0])
    times.append(noise[1])
    polarities.append(noise[2])
    pixel = np.concatenate(pixels)
    t_us = np.rint(np.concatenate(times) * 1e6).astype(np.int64)
    p = np.concatenate(polarities)
    order = np.argsort(t_us, kind="stable")
    width = scene.camera.width
    return SyntheticEvents(
        x=(pixel[order] % width).astype(np.int16), y=(pixel[order] // width).astype(np.int16),
        t_us=t_us[order], p=p[order], gyro_rad_s=np.asarray(scene.gyro_rad_s, dtype=float),
    )


def uniform_recording(duration_us: int, events_per_ms: int, width: int = 640, height: int = 480, seed: int = 0,
                      t0_us: int = 0, gyro_rad_s: tuple[float, float, float] = (0.0, np.radians(30.0), 0.0),
                      acc_m_s2: tuple[float, float, float] = (0.981, -9.81, 0.0)) -> Recording:
    """Events uniform over the sensor, ``events_per_ms`` in every millisecond, and a 1 kHz IMU
    (mid-millisecond samples) of a constant rate and acceleration: a stream of a known size."""
    rng = np.random.default_rng(seed)
    ms = np.repeat(np.arange(duration_us // 1000, dtype=np.int64), events_per_ms)
    t_us = t0_us + ms * 1000 + rng.integers(0, 1000, ms.size)
    t_us = np.sort(t_us.reshape(-1, events_per_ms), axis=1).ravel() if events_per_ms else t_us
    imu_t = t0_us + np.arange(duration_us // 1000, dtype=np.int64) * 1000 + 500
    return Recording(x=rng.integers(0, width, ms.size), y=rng.integers(0, height, ms.size), t_us=t_us,
                     p=rng.integers(0, 2, ms.size).astype(np.int8), width=width, height=height, imu_t_us=imu_t,
                     imu_gyro_rad_s=np.tile(np.asarray(gyro_rad_s, dtype=float), (imu_t.size, 1)),
                     imu_acc_m_s2=np.tile(np.asarray(acc_m_s2, dtype=float), (imu_t.size, 1)))
