"""The AEDAT4 test recording (iniVation's writer) that the DV stream tests serve
(``legged_catch.perception.dv_serve``): a DVXplorer-sized event stream and a 1 kHz IMU."""

from __future__ import annotations

from pathlib import Path

from legged_catch.perception.event_io import write_aedat4
from legged_catch.perception.synthetic import uniform_recording

CAMERA_NAME = "DVXplorer_DXA00093"
T0_US = 1_766_000_000_000_000  # live DV cameras stamp events in microseconds since the epoch


def write_test_recording(path: Path, duration_us: int = 400_000, events_per_ms: int = 150, seed: int = 0) -> Path:
    """Random events in 1 ms packets plus a 1 kHz IMU (0.1 g sideways, 30 deg/s about y)."""
    write_aedat4(path, uniform_recording(duration_us, events_per_ms, seed=seed, t0_us=T0_US), CAMERA_NAME)
    return path
