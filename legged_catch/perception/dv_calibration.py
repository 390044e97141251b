"""DV calibration files (iniVation's XML or JSON) read through ``dv_processing.camera.CalibrationSet``.

DV's calibration module writes one file per rig: the intrinsics of each camera and, for a camera
with an IMU, the IMU's extrinsics to the camera and the offset of its clock. The frontend needs
both: the intrinsics for its undistortion lookup, and the gyro in the camera frame and on the
event clock for its motion compensation.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


class CalibrationError(ValueError):
    """A calibration file that cannot be read or does not fit the camera it is used for."""


@dataclass(frozen=True)
class ImuToCamera:
    """Maps IMU samples into the camera frame and onto the camera's clock.

    DV's convention: ``p_camera = R_camera_imu @ p_imu`` and ``t_camera = t_imu - time_offset_us``.
    The accelerometer is rotated only (the lever arm between IMU and optical centre is ignored:
    the frontend uses the gyro).
    """

    rotation_camera_imu: np.ndarray  # (3, 3)
    time_offset_us: int = 0

    def __post_init__(self) -> None:
        rotation = np.asarray(self.rotation_camera_imu, dtype=float)
        if rotation.shape != (3, 3) or not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-4) \
                or np.linalg.det(rotation) < 0:
            raise CalibrationError(f"IMU-to-camera rotation is not a proper 3x3 rotation: {rotation.tolist()}")
        object.__setattr__(self, "rotation_camera_imu", rotation)

    def apply(self, t_us: np.ndarray, gyro: np.ndarray, acc: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, gyro, acc) of IMU samples, (N,), (N, 3), (N, 3), in the camera frame and clock."""
        rotation_t = self.rotation_camera_imu.T
        return np.asarray(t_us) - self.time_offset_us, np.asarray(gyro) @ rotation_t, np.asarray(acc) @ rotation_t


@dataclass(frozen=True)
class DvCameraCalibration:
    """One camera of a DV calibration file, in the units the file gives (pixels)."""

    name: str
    width: int
    height: int
    focal_length: tuple[float, float]
    principal_point: tuple[float, float]
    distortion: tuple[float, ...]
    distortion_model: str  # DV's name: "radialTangential", "equidistant" or "none"
    imu: ImuToCamera | None  # None: the file has no IMU calibration for this camera


def read_dv_calibration(path: str | Path, camera_name: str | None = None) -> DvCameraCalibration:
    """The calibration of ``camera_name`` (e.g. ``DVXplorer_DXA00093``), or of the file's only camera."""
    calibrations = _load(Path(path))
    cameras = calibrations.getCameraCalibrations()  # designation ("C0", ...) -> calibration
    names = sorted(camera.name for camera in cameras.values())
    if camera_name is None:
        if len(cameras) != 1:
            raise CalibrationError(f"{path}: holds {len(cameras)} cameras {names}; name the one to use")
        designation, camera = next(iter(cameras.items()))
    else:
        matches = [(designation, camera) for designation, camera in cameras.items() if camera.name == camera_name]
        if not matches:
            raise CalibrationError(f"{path}: no calibration for camera {camera_name!r} (the file has {names})")
        designation, camera = matches[0]
    width, height = (int(v) for v in camera.resolution)
    return DvCameraCalibration(
        name=camera.name, width=width, height=height,
        focal_length=tuple(float(v) for v in camera.focalLength),
        principal_point=tuple(float(v) for v in camera.principalPoint),
        distortion=tuple(float(v) for v in camera.distortion),
        distortion_model=_distortion_model_name(camera.distortionModel),
        imu=_imu_to_camera(calibrations, designation, camera),
    )


def _load(path: Path):
    try:
        import dv_processing
    except ImportError as err:
        raise ImportError("reading DV calibration files needs dv-processing: pip install dv-processing") from err
    if not path.is_file():
        raise FileNotFoundError(f"calibration file not found: {path}")
    if path.suffix.lower() not in (".xml", ".json"):
        raise CalibrationError(f"{path}: a DV calibration file ends in .xml (DV 1.x) or .json, not {path.suffix!r}")
    try:
        return dv_processing.camera.CalibrationSet.LoadFromFile(str(path))
    except RuntimeError as err:  # dv-processing's message starts with its source location; keep the reason
        reason = str(err).strip().splitlines()
        raise CalibrationError(f"{path}: not a readable DV calibration file ({reason[-1] if reason else err})") from None


def _distortion_model_name(model) -> str:
    import dv_processing

    return dv_processing.camera.distortionModelToString(model)


def _imu_to_camera(calibrations, designation: str, camera) -> ImuToCamera | None:
    """DV names a camera's IMU ``IMU_<camera name>``; older files pair them by index (C0 with S0)."""
    imu = calibrations.getImuCalibrationByName(f"IMU_{camera.name}") or \
        calibrations.getImuCalibration("S" + designation.removeprefix("C"))
    if imu is None:
        return None
    # Both transforms map into the rig's reference camera C0: p_C0 = T_imu p_imu = T_camera p_camera.
    rotation_c0_imu = np.asarray(imu.transformationToC0.getTransform(), dtype=float)[:3, :3]
    rotation_c0_camera = np.asarray(camera.transformationToC0.getTransform(), dtype=float)[:3, :3]
    return ImuToCamera(rotation_c0_camera.T @ rotation_c0_imu, int(round(imu.timeOffsetMicros)))
