"""Impact estimators the command line can pick: the event frontend, or none (stand still)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class NoEstimate:
    impact_point_base: None = None
    time_to_impact_s: None = None


class NullEstimator:
    """Never sees a ball: the policy keeps the net at its nominal position (stance tests, no camera)."""

    def push_events(self, x: np.ndarray, y: np.ndarray, t_us: np.ndarray, p: np.ndarray) -> None:
        pass

    def push_imu(self, t_us: int, gyro: np.ndarray, acc: np.ndarray) -> None:
        pass

    def push_pose(self, t_us: int, T_world_camera: np.ndarray, T_world_base: np.ndarray) -> None:
        pass

    def update(self, t_us: int) -> NoEstimate:
        return NoEstimate()

    def reset(self) -> None:
        pass


class EstimatorUnavailable(RuntimeError):
    """The requested estimator cannot be built on this install."""


def make_frontend(camera=None, ball_diameter_m: float = 0.10, noise_filter_support: int = 0, acquisition_open_px: int | None = None):
    """The event frontend for ``camera`` (a CameraModel; default: the paper's DVXplorer calibration);
    ``noise_filter_support`` > 0 drops events with fewer neighbours (perception/noise.py);
    ``acquisition_open_px``: the mask's opening until a throw is established (None: the frontend's
    default; 0: the mask's own throughout; FrontendConfig.acquisition_segmentation)."""
    try:
        from legged_catch.perception import CameraModel, Frontend, FrontendConfig
        from legged_catch.perception.frontend import ACQUISITION_SEGMENTATION, acquisition_segmentation
        from legged_catch.perception.noise import NoiseFilterConfig
    except ImportError as err:
        raise EstimatorUnavailable(f"the event frontend (legged_catch.perception.Frontend) is not available: {err}") from None
    acquisition = ACQUISITION_SEGMENTATION if acquisition_open_px is None else acquisition_segmentation(acquisition_open_px)
    return Frontend(FrontendConfig(camera=camera or CameraModel.dvxplorer_reference(), ball_diameter=ball_diameter_m,
                                   noise_filter=NoiseFilterConfig(min_support=noise_filter_support), acquisition_segmentation=acquisition))


def make_null_estimator(camera=None, **_) -> NullEstimator:
    """No estimator: the frontend's settings do not apply."""
    return NullEstimator()


# Name -> factory of the estimator for a camera (a CameraModel, or None for the reference DVXplorer)
# and the frontend's keyword settings.
ESTIMATORS = {"frontend": make_frontend, "none": make_null_estimator}
