"""DV calibration files written by dv-processing's own CalibrationSet, read back into the frontend's camera."""

from __future__ import annotations

import numpy as np
import pytest

from legged_catch.perception import CameraModel
from legged_catch.perception.dv_calibration import CalibrationError, ImuToCamera, read_dv_calibration

dv = pytest.importorskip("dv_processing")

NAME = "DVXplorer_DXA00093"
DIST = (-0.4566, 0.5762, -0.0022, -0.0015, 0.0)
# The IMU's axes in the camera frame: IMU x = camera y, IMU y = -camera x (a 90 deg turn about z).
R_CAMERA_IMU = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def dv_transform(rotation=np.eye(3)):
    return dv.kinematics.Transformationf(0, np.zeros((3, 1), np.float32), np.asarray(rotation, np.float32))


def camera_calibration(name=NAME, resolution=(640, 480), model=dv.camera.DistortionModel.RADIAL_TANGENTIAL, dist=DIST):
    return dv.camera.calibrations.CameraCalibration(name, "left", True, resolution, (317.64, 228.07), (593.41, 593.07),
                                                    list(dist), model, dv_transform(), None)


def imu_calibration(name=NAME, time_offset_us=1500.0):
    return dv.camera.calibrations.IMUCalibration(f"IMU_{name}", 34.9, 156.9, (0, 0, 0), (0, 0, 0), 0, 0, 0, 0, 0, 0,
                                                 time_offset_us, dv_transform(R_CAMERA_IMU), None)


def write_calibration(path, cameras, imus=()):
    calibrations = dv.camera.CalibrationSet()
    for camera in cameras:
        calibrations.addCameraCalibration(camera)
    for imu in imus:
        calibrations.addImuCalibration(imu)
    calibrations.writeToFile(str(path))
    return path


def test_camera_and_imu_from_a_dv_file(tmp_path):
    path = write_calibration(tmp_path / "calibration.json", [camera_calibration()], [imu_calibration()])
    camera = CameraModel.from_dv_calibration(path)
    assert (camera.width, camera.height) == (640, 480)
    np.testing.assert_allclose([camera.fx, camera.fy, camera.cx, camera.cy], [593.41, 593.07, 317.64, 228.07], rtol=1e-6)
    np.testing.assert_allclose(camera.dist, DIST, atol=1e-7)
    assert CameraModel.from_dv_calibration(path, NAME) == camera
    imu = read_dv_calibration(path, NAME).imu
    np.testing.assert_allclose(imu.rotation_camera_imu, R_CAMERA_IMU)
    t_us, gyro, acc = imu.apply(np.array([10_000]), np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 9.8, 0.0]]))
    assert t_us.tolist() == [8500]  # DV: t_camera = t_imu - offset
    np.testing.assert_allclose(gyro, [[0.0, 1.0, 0.0]])  # a turn about IMU x is one about camera y
    np.testing.assert_allclose(acc, [[-9.8, 0.0, 0.0]])


def test_a_camera_without_imu_calibration(tmp_path):
    path = write_calibration(tmp_path / "calibration.json", [camera_calibration()])
    assert read_dv_calibration(path).imu is None


def test_camera_choice_and_mismatches_are_clear(tmp_path):
    rig = write_calibration(tmp_path / "rig.json", [camera_calibration("DVXplorer_A"), camera_calibration("DVXplorer_B", resolution=(320, 240))])
    with pytest.raises(CalibrationError, match=r"holds 2 cameras \['DVXplorer_A', 'DVXplorer_B'\]; name the one"):
        CameraModel.from_dv_calibration(rig)
    assert CameraModel.from_dv_calibration(rig, "DVXplorer_B").width == 320
    with pytest.raises(CalibrationError, match=r"no calibration for camera 'DVXplorer_C' \(the file has"):
        CameraModel.from_dv_calibration(rig, "DVXplorer_C")
    fisheye = write_calibration(tmp_path / "fisheye.json", [camera_calibration(model=dv.camera.DistortionModel.EQUIDISTANT, dist=(0.1, 0, 0, 0))])
    with pytest.raises(CalibrationError, match="uses the 'equidistant' distortion model"):
        CameraModel.from_dv_calibration(fisheye)


def test_unreadable_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="calibration file not found"):
        CameraModel.from_dv_calibration(tmp_path / "missing.json")
    (tmp_path / "broken.json").write_text("{not json")
    with pytest.raises(CalibrationError, match=r"broken.json: not a readable DV calibration file \(.*\)$"):
        CameraModel.from_dv_calibration(tmp_path / "broken.json")
    (tmp_path / "calibration.yaml").write_text("")
    with pytest.raises(CalibrationError, match="ends in .xml"):
        CameraModel.from_dv_calibration(tmp_path / "calibration.yaml")


def test_imu_rotation_must_be_proper():
    with pytest.raises(CalibrationError, match="not a proper 3x3 rotation"):
        ImuToCamera(np.diag([1.0, 1.0, -1.0]))
