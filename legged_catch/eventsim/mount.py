"""Where the event camera sits on the robot: read from the robot's MJCF, the one source of the mount.

The simulator and the MuJoCo robot must see the ball from the same place, so the eventsim default
is not typed twice but parsed (stdlib XML, no MuJoCo needed) from the `event_camera` element of
the base body. eventsim models a mount pitched about the base y axis only; any other rotation is
refused rather than silently dropped.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from legged_catch import RESOURCES_DIR

ROBOT_MJCF = RESOURCES_DIR / "robots" / "anymal_c" / "anymal_c.xml"
# MuJoCo cameras look along -z with y up; the event camera frame is OpenCV's (x right, y down, z forward).
MUJOCO_TO_OPENCV_CAMERA = np.diag([1.0, -1.0, -1.0])
# Camera axes expressed in the base frame (x forward, y left, z up) for a level, forward camera.
R_BASE_CAMERA_LEVEL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


@dataclass(frozen=True)
class CameraMount:
    """Camera position in the base frame (m) and its pitch up about base y (deg)."""

    position_in_base: tuple[float, float, float]
    pitch_up_deg: float


def pitched_camera_rotation(pitch_up_deg: float) -> np.ndarray:
    """R_base_camera (OpenCV camera axes) of a forward camera pitched up by `pitch_up_deg`."""
    angle = np.deg2rad(pitch_up_deg)
    pitch = np.array([[np.cos(angle), 0.0, -np.sin(angle)], [0.0, 1.0, 0.0], [np.sin(angle), 0.0, np.cos(angle)]])
    return pitch @ R_BASE_CAMERA_LEVEL


def _floats(element: ElementTree.Element, attribute: str, count: int, where: str) -> np.ndarray:
    text = element.get(attribute)
    if text is None:
        raise ValueError(f"{where}: the camera has no '{attribute}' attribute (eventsim reads pos and xyaxes)")
    try:
        values = np.array([float(v) for v in text.split()])
    except ValueError as error:
        raise ValueError(f"{where}: camera {attribute}={text!r} is not a list of numbers") from error
    if values.shape != (count,) or not np.all(np.isfinite(values)):
        raise ValueError(f"{where}: camera {attribute}={text!r} must be {count} finite numbers")
    return values


def read_camera_mount(mjcf_path: str | Path = ROBOT_MJCF, camera_name: str = "event_camera") -> CameraMount:
    """The pitch-only mount of the named camera of the MJCF's `base` body."""
    mjcf_path = Path(mjcf_path)
    if not mjcf_path.is_file():
        raise FileNotFoundError(f"robot MJCF not found: {mjcf_path}")
    where = f"{mjcf_path} camera {camera_name!r}"
    root = ElementTree.parse(mjcf_path).getroot()
    cameras = root.findall(f".//body[@name='base']/camera[@name='{camera_name}']")
    if len(cameras) != 1:
        raise ValueError(f"{mjcf_path}: expected one camera {camera_name!r} on body 'base', found {len(cameras)}")
    camera = cameras[0]
    position = _floats(camera, "pos", 3, where)
    axes = _floats(camera, "xyaxes", 6, where)
    x_axis = axes[:3] / np.linalg.norm(axes[:3])
    y_axis = axes[3:] - x_axis * (x_axis @ axes[3:])
    y_axis /= np.linalg.norm(y_axis)
    rotation = np.column_stack([x_axis, y_axis, np.cross(x_axis, y_axis)]) @ MUJOCO_TO_OPENCV_CAMERA
    forward = rotation[:, 2]
    pitch_up_deg = float(np.degrees(np.arctan2(forward[2], forward[0])))
    if not np.allclose(rotation, pitched_camera_rotation(pitch_up_deg), atol=1e-4):
        raise ValueError(f"{where} is rolled or yawed; the event simulator models a pitch-only mount")
    return CameraMount(tuple(float(v) for v in position), round(pitch_up_deg, 3))


@lru_cache(maxsize=1)
def robot_camera_mount() -> CameraMount:
    """The mount of the project's ANYmal C MJCF (read once)."""
    return read_camera_mount()
