"""A frontend set up for a recorded (or simulated) throw: its camera, its ball, chosen settings.

Scripts that replay recordings (vision evaluation, latch tuning, ball-size study) build their
frontend here, so that they all run the same one. The recording is read by its fields only
(``camera_size``, ``camera_intrinsics``, ``camera_distortion``, ``ball_diameter``): perception does
not depend on the event simulator.
"""

from __future__ import annotations

from typing import Any

from legged_catch.perception.acceptance import AcceptanceConfig
from legged_catch.perception.ballistic_fit import BallisticFitConfig
from legged_catch.perception.camera import CameraModel
from legged_catch.perception.depth import DepthConfig
from legged_catch.perception.frontend import Frontend, FrontendConfig
from legged_catch.perception.noise import NoiseFilterConfig
from legged_catch.perception.segmentation import SegmentationConfig
from legged_catch.perception.throw import ThrowConfig
from legged_catch.perception.trajectory import RansacConfig


def frontend_for(recording: Any, refit: str = "euclidean", size_estimator: str = DepthConfig.size_estimator,
                 sigma_z2: float = RansacConfig.sigma_z2, ballistic: BallisticFitConfig = BallisticFitConfig(),
                 centre: str = DepthConfig.centre, acceptance: AcceptanceConfig = AcceptanceConfig(),
                 min_size_px: float = DepthConfig.min_size_px,
                 noise_filter: NoiseFilterConfig = NoiseFilterConfig(), throw: ThrowConfig = ThrowConfig(),
                 segmentation: SegmentationConfig = SegmentationConfig(), **frontend_settings: Any) -> Frontend:
    """A fresh frontend with the recording's camera and ball and the given settings (defaults: ours);
    ``frontend_settings``: other FrontendConfig fields by name."""
    width, height = (int(v) for v in recording.camera_size)
    camera = CameraModel(width, height, *(float(v) for v in recording.camera_intrinsics),
                         dist=tuple(float(v) for v in recording.camera_distortion))
    return Frontend(FrontendConfig(camera=camera, ball_diameter=float(recording.ball_diameter),
                                   depth=DepthConfig(size_estimator=size_estimator, centre=centre, min_size_px=min_size_px),
                                   ransac=RansacConfig(refit_metric=refit, sigma_z2=sigma_z2), ballistic=ballistic, acceptance=acceptance,
                                   noise_filter=noise_filter, throw=throw, segmentation=segmentation,
                                   **frontend_settings))
