"""The event frontend: events + IMU + odometry in, the ball's impact point in the base frame out.

One :meth:`Frontend.update` runs the paper's pipeline (Sec. IV-A) on the rolling window that
ends at the given time: motion-compensated timestamp image (kept up to date with the events
that are new since the last update) -> moving mask -> dense LK flow ->
DBSCAN boxes -> the ball's box (ball_choice) -> depth from size -> world point -> RANSAC parabola -> (optional) refit to the
bearings with gravity fixing the scale -> impact point -> median.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from legged_catch.perception.acceptance import AcceptanceConfig, rejection_reason
from legged_catch.perception.ball_choice import BallChoiceConfig, choose_ball
from legged_catch.perception.ballistic_fit import BallisticFitConfig, fit_ballistic
from legged_catch.perception.buffers import EventBuffer, ImuBuffer, PoseBuffer
from legged_catch.perception.camera import REFERENCE_FOCAL_PX, CameraModel
from legged_catch.perception.clustering import ClusteringConfig, ObjectBox, detect_objects
from legged_catch.perception.depth import DepthConfig
from legged_catch.perception.events import EventInputError, check_transform, make_event_packet, make_imu_packet
from legged_catch.perception.flow import FlowConfig, foreground_flow
from legged_catch.perception.impact import MedianImpactFilter, impact_point, impact_sigma_m
from legged_catch.perception.noise import NoiseFilterConfig
from legged_catch.perception.rim_fit import RimFitConfig, RimFitter
from legged_catch.perception.segmentation import SegmentationConfig, moving_mask
from legged_catch.perception.throw import Detections, ThrowConfig, ThrowTrack
from legged_catch.perception.timestamp_image import TimestampImage, TimestampImager
from legged_catch.perception.trajectory import GRAVITY_WORLD_M_S2, RansacConfig, Trajectory, fit_trajectory


ACQUISITION_SEGMENTATION = SegmentationConfig(open_px=2)  # FrontendConfig.acquisition_segmentation's default


def acquisition_segmentation(open_px: int, base: SegmentationConfig = SegmentationConfig()) -> SegmentationConfig | None:
    """The acquisition mask a command line's ``--acquisition-open-px`` asks for: ``base`` with that
    opening, or None (the mask's own throughout) for 0."""
    if open_px < 0:
        raise ValueError(f"acquisition_open_px must be >= 0 (0: off), got {open_px}")
    return replace(base, open_px=open_px) if open_px > 0 else None


@dataclass(frozen=True)
class FrontendConfig:
    """Everything the frontend needs; defaults are the paper's or the reference values."""

    camera: CameraModel
    ball_diameter: float = 0.10  # m (the paper's rubber balls)
    window_us: int = 35_000  # rolling event buffer length
    min_events: int = 10  # fewer events in the window: no detection
    motion_compensation: bool = True
    gravity_world: tuple[float, float, float] = GRAVITY_WORLD_M_S2
    segmentation: SegmentationConfig = field(default_factory=SegmentationConfig)
    # Until a throw holds ``acquisition_detections`` detections (and between throws) the mask is cleaned
    # with ``acquisition_segmentation`` instead. Just after the release a looming ball moves 1-2 px per
    # 10 ms and its newest events form a crescent that the 3 px opening removes, so it was often found
    # tens of ms late; the 2 px opening finds it sooner, and an established throw goes back to
    # ``segmentation``, which reads the near ball better. Measured: earlier first estimates of fast throws,
    # more good latches and catches in the closed loop (docs/experiments/perception.md and closed_loop.md,
    # session 17). None: ``segmentation`` throughout (the reference pipeline).
    acquisition_segmentation: SegmentationConfig | None = ACQUISITION_SEGMENTATION
    acquisition_detections: int = 12
    flow: FlowConfig = field(default_factory=FlowConfig)
    clustering: ClusteringConfig = field(default_factory=ClusteringConfig)
    depth: DepthConfig = field(default_factory=DepthConfig)
    ball_choice: BallChoiceConfig = field(default_factory=BallChoiceConfig)
    rim_fit: RimFitConfig = field(default_factory=RimFitConfig)
    ransac: RansacConfig = field(default_factory=RansacConfig)
    ballistic: BallisticFitConfig = field(default_factory=BallisticFitConfig)
    throw: ThrowConfig = field(default_factory=ThrowConfig)
    acceptance: AcceptanceConfig = field(default_factory=AcceptanceConfig)
    noise_filter: NoiseFilterConfig = field(default_factory=NoiseFilterConfig)
    # The pixel thresholds of flow, clustering, depth and the ball choice (filter sizes, DBSCAN gap and flow,
    # size gate, border margin, gate floor) are given at this focal length and scaled to the camera's, so
    # that they mean the same angles with any lens. None: use them as pixels of this camera.
    # (The segmentation's 3-7 px kernels stay pixels: they clean the image at pixel scale.)
    thresholds_at_focal_px: float | None = REFERENCE_FOCAL_PX

    def __post_init__(self) -> None:
        if not isinstance(self.camera, CameraModel):
            raise TypeError(f"camera must be a CameraModel, got {type(self.camera).__name__}")
        if not (np.isfinite(self.ball_diameter) and self.ball_diameter > 0):
            raise ValueError(f"ball_diameter must be positive (metres), got {self.ball_diameter}")
        if self.window_us <= 0:
            raise ValueError(f"window_us must be positive, got {self.window_us}")
        if self.acquisition_segmentation is not None and not isinstance(self.acquisition_segmentation, SegmentationConfig):
            raise TypeError(f"acquisition_segmentation must be a SegmentationConfig or None, got {type(self.acquisition_segmentation).__name__}")
        if self.acquisition_detections < 1:
            raise ValueError(f"acquisition_detections must be >= 1, got {self.acquisition_detections}")
        if self.thresholds_at_focal_px is not None and not self.thresholds_at_focal_px > 0:
            raise ValueError(f"thresholds_at_focal_px must be positive or None, got {self.thresholds_at_focal_px}")

    @property
    def pixels_per_threshold_pixel(self) -> float:
        """This camera's pixels per pixel of the configured thresholds."""
        return 1.0 if self.thresholds_at_focal_px is None else self.camera.pixels_per_reference_pixel(self.thresholds_at_focal_px)


@dataclass(frozen=True)
class Estimate:
    """What one update knows about the current throw.

    ``impact_point_base``: median-filtered impact point (3,) in the base frame, or None;
    ``time_to_impact_s``: from the update time, by the latest published trajectory, or None;
    ``trajectory``: the latest fit that passed the acceptance gates, world-frame (p0, v0, t0_us),
    or None; ``detections``: (N, 3) world points of the current throw.
    """

    impact_point_base: np.ndarray | None
    time_to_impact_s: float | None
    trajectory: Trajectory | None
    detections: np.ndarray


class Frontend:
    """Stateful event frontend; feed it sensor data, then call :meth:`update` at its rate."""

    def __init__(self, config: FrontendConfig) -> None:
        self.config = config
        scale = config.pixels_per_threshold_pixel
        self._flow, self._clustering, self._depth = config.flow.scaled(scale), config.clustering.scaled(scale), config.depth.scaled(scale)
        self._ball_choice = config.ball_choice.scaled(scale)
        self._rim = RimFitter(config.camera, config.ball_diameter, config.rim_fit.scaled(scale)) if config.rim_fit.enabled else None
        history_us = 4 * config.window_us
        self._events = EventBuffer()  # pushed, not yet in the timestamp image
        self._imu = ImuBuffer(history_us)
        self._poses = PoseBuffer(history_us)
        self._throw = ThrowTrack(config.throw)
        self._median = MedianImpactFilter(config.throw.median_window)
        self._rng = np.random.default_rng(config.ransac.seed)
        self._imager = TimestampImager(config.camera, noise_filter=config.noise_filter)
        self._imaged_until_us = -(2**62)  # events up to this time are in the timestamp image
        self._previous_image: TimestampImage | None = None
        self._last_update_us: int | None = None
        self._trajectory: Trajectory | None = None
        self._impact_t_us: int | None = None  # when the published trajectory meets the catching plane
        self.last_boxes: list[ObjectBox] = []  # for inspection and plots
        self.last_rejection: str | None = None  # why the latest fit was not published (None: it was)

    def push_events(self, x, y, t_us, p) -> None:
        """Add events (pixel x, y; t in microseconds, non-decreasing; p in {0,1} or {-1,1})."""
        camera = self.config.camera
        self._events.append(make_event_packet(x, y, t_us, p, camera.width, camera.height, self._events.last_t_us))

    def push_imu(self, t_us, gyro_rad_s, acc_m_s2) -> None:
        """Add IMU samples in the camera frame (gyro rad/s, accelerometer m/s^2)."""
        self._imu.append(make_imu_packet(t_us, gyro_rad_s, acc_m_s2, self._imu.last_t_us))

    def push_pose(self, t_us, T_world_camera, T_world_base) -> None:
        """Add one odometry sample: camera and base poses (4x4) in the world frame."""
        t = int(t_us)
        if self._poses.last_t_us is not None and t < self._poses.last_t_us:
            raise EventInputError(f"pose timestamps go backwards: {self._poses.last_t_us} -> {t} us")
        self._poses.append(t, check_transform("T_world_camera", T_world_camera), check_transform("T_world_base", T_world_base))

    def reset(self) -> None:
        """Forget the current throw (its detections, trajectory and median filter)."""
        self._throw.clear()
        self._forget_estimate()

    def _forget_estimate(self) -> None:
        """Drop the published trajectory and the median (a new throw has begun)."""
        self._median.reset()
        self._trajectory = self._impact_t_us = None

    def update(self, t_us) -> Estimate:
        """Process the window ending at ``t_us`` and return the current estimate."""
        t_end = int(t_us)
        if self._last_update_us is not None and t_end < self._last_update_us:
            raise EventInputError(f"update times go backwards: {self._last_update_us} -> {t_end} us")
        self._last_update_us = t_end
        t_start = t_end - self.config.window_us
        self._imager.add(self._events.window(max(t_start, self._imaged_until_us), t_end), self._camera_angle)
        self._events.drop_before(t_end)
        self._imaged_until_us = t_end
        image = self._imager.image(t_start, t_end, self._camera_angle(np.array([t_end]))[0])
        T_world_camera, T_world_base = self._poses.at(t_end)
        box_point, range_sigma = self._detect(image, t_start, t_end, T_world_camera) if self._imager.n_events >= self.config.min_events else (None, math.nan)
        point_world = None if box_point is None else T_world_camera[:3, :3] @ box_point + T_world_camera[:3, 3]
        if self._throw.record(t_end, point_world, T_world_camera, self._on_published_path, range_sigma):
            self._forget_estimate()
        detections = self._throw.arrays()  # stacked once per update: the refit and the estimate read it
        if point_world is not None and self._throw.ready:
            self._refit(detections, T_world_base)
        return self._estimate(t_end, T_world_base, detections)

    def _on_published_path(self, t_us: int) -> np.ndarray | None:
        """Where the published trajectory puts the ball at ``t_us`` (None: none published)."""
        return None if self._trajectory is None else self._trajectory.position(t_us, self.config.gravity_world)

    def _camera_angle(self, t_us: np.ndarray) -> np.ndarray:
        """The camera's cumulative rotation (N, 3) at ``t_us``, from the gyro; zero without compensation."""
        return self._imu.angle_at(t_us) if self.config.motion_compensation else np.zeros((len(t_us), 3))

    def _camera_turn(self, t_us: np.ndarray, t_end_us: int) -> np.ndarray:
        """The rotation vectors (N, 3) that turn the camera at ``t_us`` into the camera at ``t_end_us``, from the
        gyro; zero without compensation."""
        return self._imu.turn_to(t_us, t_end_us) if self.config.motion_compensation else np.zeros((len(t_us), 3))

    def _in_flight(self, t_us: int) -> bool:
        """Whether a throw is under way at ``t_us``: the ball still seen, or its published path not yet at the
        catching plane (a ball hidden mid-flight comes back as part of its throw)."""
        return not self._throw.ended or (self._impact_t_us is not None and t_us < self._impact_t_us)

    def _predicted_ball(self, t_us: int, T_world_camera: np.ndarray) -> np.ndarray | None:
        """Where the throw under way puts the ball at ``t_us``, in the camera frame: on its published path,
        else at its last detection (None: no throw under way)."""
        if not self._in_flight(t_us) or not len(self._throw):
            return None
        point = self._on_published_path(t_us)
        if point is None:
            point = self._throw.arrays().points[-1]
        return T_world_camera[:3, :3].T @ (point - T_world_camera[:3, 3])

    def _detect(self, image: TimestampImage, t_start: int, t_end: int, T_world_camera: np.ndarray) -> tuple[np.ndarray | None, float]:
        """Ball centre in the camera frame at ``t_end`` (the camera's pose then: ``T_world_camera``), or None, and its
        range's relative noise (NaN: the refit's noise model)."""
        config = self.config
        gyro = self._imu.mean_gyro(t_start, t_end) if config.motion_compensation else np.zeros(3)
        foreground = moving_mask(image, gyro, self._segmentation(t_end))
        # Flow compares two images of one frame; after a re-anchoring (rare) there is none.
        same_frame = self._previous_image is not None and self._previous_image.frame_id == image.frame_id
        previous = self._previous_image.normalised_t if same_frame else image.normalised_t
        self._previous_image = image
        if not foreground.any():
            self.last_boxes = []
            return None, math.nan
        flow_u, flow_v = foreground_flow(previous, image.normalised_t, foreground, self._flow)
        # Boxes are found in the image's (anchor) frame and measured in the current camera.
        self.last_boxes = [box.transformed(image.to_camera) for box in detect_objects(foreground, flow_u, flow_v, self._clustering)]
        point = choose_ball(self.last_boxes, self._predicted_ball(t_end, T_world_camera), config.camera, config.ball_diameter,
                            self._depth, self._ball_choice)
        return (point, math.nan) if point is None or self._rim is None else self._fit_rim(point, t_end, T_world_camera)

    def _fit_rim(self, point: np.ndarray, t_end: int, T_world_camera: np.ndarray) -> tuple[np.ndarray, float]:
        """``point`` (the mask's ball, camera frame) refined by the circle of its rim's events (rim_fit.py),
        started from the throw's detections of the window where it has them, and its range's relative noise."""
        x, y, t = self._rim.thinned(*self._imager.events_in(*self._rim.sensor_gate(point), t_end - self._rim.config.span_us, self._rim.stride))
        turn = self._camera_turn(t, t_end)
        track = self._throw.arrays()  # in time order: the window's detections are its last ones
        first = track.t_us.size if self._throw.ended else int(np.searchsorted(track.t_us, t_end - self.config.window_us, side="right"))
        track_camera = (track.points[first:] - T_world_camera[:3, 3]) @ T_world_camera[:3, :3]
        return self._rim.refine(point, x, y, t, turn, t_end, track.t_us[first:], track_camera)

    def _segmentation(self, t_us: int) -> SegmentationConfig:
        """The mask's settings for the update at ``t_us``: the acquisition's until the throw is
        established (enough detections, and still in flight)."""
        config = self.config
        if config.acquisition_segmentation is None or (len(self._throw) >= config.acquisition_detections and self._in_flight(t_us)):
            return config.segmentation
        return config.acquisition_segmentation

    def _refit(self, detections: Detections, T_world_base: np.ndarray) -> None:
        """Fit the throw's detections; publish the fit and its impact only when plausible."""
        t = detections.t_us
        trajectory, inliers = fit_trajectory(t, detections.points, detections.rotations, self.config.ransac, self._rng, self.config.gravity_world)
        if trajectory is None:
            self.last_rejection = "no trajectory"
            return
        covariance = None
        if self.config.ballistic.enabled:
            trajectory, covariance = self._gravity_refit(trajectory, detections, inliers)
        hit = impact_point(trajectory, T_world_base, self.config.gravity_world)
        impact_base, impact_after_t0_s = (None, None) if hit is None else hit
        sigma = None if covariance is None or hit is None else impact_sigma_m(trajectory, covariance, T_world_base, self.config.gravity_world)
        self.last_rejection = rejection_reason(t[inliers], impact_base, impact_after_t0_s, self.config.acceptance, sigma)
        if self.last_rejection is None:
            self._trajectory = trajectory
            self._impact_t_us = trajectory.t0_us + int(impact_after_t0_s * 1e6)
            self._median.push(impact_base)

    def _gravity_refit(self, trajectory: Trajectory, detections: Detections, inliers: np.ndarray) -> tuple[Trajectory, np.ndarray | None]:
        """The RANSAC parabola refitted to its inliers' bearings (ballistic_fit) and the refit's
        covariance of (p0, v0); the parabola unchanged and None if the refit fails."""
        tau = (detections.t_us[inliers] - trajectory.t0_us) * 1e-6
        fitted = fit_ballistic(
            tau, detections.points[inliers], detections.rotations[inliers], detections.camera_positions[inliers],
            (trajectory.p0, trajectory.v0), self.config.camera.focal_length, self.config.ballistic, self.config.gravity_world,
            detections.range_sigma[inliers],
        )
        return (trajectory, None) if fitted is None else (Trajectory(fitted.p0, fitted.v0, trajectory.t0_us), fitted.covariance)

    def _estimate(self, t_end: int, T_world_base: np.ndarray, detections: Detections) -> Estimate:
        # The impact time is taken again every update, not kept from the refit: the base moves
        # between detections, and the impact is where the ball meets the net plane of this pose.
        time_to_impact = None
        if self._trajectory is not None:
            hit = impact_point(self._trajectory, T_world_base, self.config.gravity_world)
            if hit is not None:
                time_to_impact = hit[1] - (t_end - self._trajectory.t0_us) * 1e-6
        return Estimate(
            impact_point_base=self._median.value(),
            time_to_impact_s=time_to_impact,
            trajectory=self._trajectory,
            detections=detections.points.copy(),  # the track's own storage is a view: the caller's copy cannot corrupt it
        )
