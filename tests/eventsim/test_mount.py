"""The simulator's default camera mount is the robot MJCF's event camera."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from legged_catch.eventsim.camera import CameraConfig
from legged_catch.eventsim.mount import MUJOCO_TO_OPENCV_CAMERA, ROBOT_MJCF, read_camera_mount


def test_default_mount_matches_compiled_mjcf_camera():
    model = mujoco.MjModel.from_xml_path(str(ROBOT_MJCF))
    camera = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "event_camera")
    assert model.cam_bodyid[camera] == mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "base")
    rotation = np.empty(9)
    mujoco.mju_quat2Mat(rotation, model.cam_quat[camera])
    T_base_camera = CameraConfig().T_base_camera
    np.testing.assert_allclose(T_base_camera[:3, 3], model.cam_pos[camera], atol=1e-9)
    np.testing.assert_allclose(T_base_camera[:3, :3], rotation.reshape(3, 3) @ MUJOCO_TO_OPENCV_CAMERA, atol=1e-4)


def test_default_camera_looks_forward_and_up():
    forward = CameraConfig().T_base_camera[:3, 2]
    assert forward[0] > 0.9 and forward[2] > 0.3 and abs(forward[1]) < 1e-12


def _mjcf(tmp_path, camera: str):
    path = tmp_path / "robot.xml"
    path.write_text(f'<mujoco><worldbody><body name="base">{camera}</body></worldbody></mujoco>')
    return path


@pytest.mark.parametrize(
    "camera, message",
    [
        ('<camera name="event_camera" pos="0.4 0 0" xyaxes="1 0 0 0 0 1"/>', "rolled or yawed"),
        ('<camera name="other" pos="0.4 0 0" xyaxes="0 -1 0 0 0 1"/>', "found 0"),
        ('<camera name="event_camera" pos="0.4 0" xyaxes="0 -1 0 0 0 1"/>', "3 finite numbers"),
        ('<camera name="event_camera" pos="0.4 0 0" quat="1 0 0 0"/>', "no 'xyaxes'"),
        ('<camera name="event_camera" pos="0.4 x 0" xyaxes="0 -1 0 0 0 1"/>', "not a list of numbers"),
    ],
)
def test_bad_mount_is_refused(tmp_path, camera, message):
    with pytest.raises(ValueError, match=message):
        read_camera_mount(_mjcf(tmp_path, camera))


def test_pitched_mjcf_camera_is_read(tmp_path):
    mount = read_camera_mount(_mjcf(tmp_path, '<camera name="event_camera" pos="0.3 0.1 0.02" xyaxes="0 -1 0 -0.5 0 0.8660254"/>'))
    assert mount.position_in_base == (0.3, 0.1, 0.02)
    assert mount.pitch_up_deg == pytest.approx(30.0, abs=1e-3)


def test_missing_mjcf_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="robot MJCF not found"):
        read_camera_mount(tmp_path / "absent.xml")
