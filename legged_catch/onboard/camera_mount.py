"""The event camera's mount on the base (T_base_camera, OpenCV camera axes) for a live event source.

With events from the camera itself the robot reports only its base pose, so the runner places
the camera: from a JSON file (``{"T_base_camera": 4x4}`` or the bare 4x4 list), or by default
from the robot MJCF's ``event_camera``, the mount the simulated robot and eventsim use too.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from legged_catch.eventsim.mount import pitched_camera_rotation, robot_camera_mount
from legged_catch.perception.events import check_transform


def mjcf_camera_mount() -> np.ndarray:
    """T_base_camera of the project's ANYmal C MJCF."""
    mount = robot_camera_mount()
    transform = np.eye(4)
    transform[:3, :3] = pitched_camera_rotation(mount.pitch_up_deg)
    transform[:3, 3] = mount.position_in_base
    return transform


def read_camera_mount_json(path: str | Path) -> np.ndarray:
    """T_base_camera from a JSON file; ValueError naming the file when it is not a rigid 4x4."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"camera mount file not found: {path}")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not JSON ({err})") from None
    matrix = data.get("T_base_camera") if isinstance(data, dict) else data
    if matrix is None:
        raise ValueError(f"{path}: expected a 4x4 list or an object with 'T_base_camera', got keys {sorted(data)}")
    try:
        return check_transform(f"{path}: T_base_camera", matrix)
    except (TypeError, ValueError) as err:
        raise ValueError(str(err) if str(path) in str(err) else f"{path}: {err}") from None
