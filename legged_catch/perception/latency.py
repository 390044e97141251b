"""The paper's worst-case latency model (Sec. III): time until a parabola can be fitted.

A *two-shot* method needs two consecutive 3D positions, a *one-shot* method gets position and
velocity from one measurement. ``dt_c`` is the processing time per detection and ``dt_fps``
the frame interval of a standard camera (seconds; arrays broadcast).
"""

from __future__ import annotations

import numpy as np


def frame_latency(dt_fps, dt_c):
    """Standard camera, two-shot: 2 dt_FPS + dt_c if dt_c < dt_FPS, else 3 dt_c."""
    dt_fps, dt_c = np.asarray(dt_fps, dtype=float), np.asarray(dt_c, dtype=float)
    _check_positive(dt_fps=dt_fps, dt_c=dt_c)
    return np.where(dt_c < dt_fps, 2.0 * dt_fps + dt_c, 3.0 * dt_c)


def event_latency_two_shot(dt_c):
    """Event camera, two-shot: no frame to wait for, so 3 dt_c."""
    dt_c = np.asarray(dt_c, dtype=float)
    _check_positive(dt_c=dt_c)
    return 3.0 * dt_c


def event_latency_one_shot(dt_c):
    """Event camera, one-shot (position and velocity at once): 2 dt_c."""
    dt_c = np.asarray(dt_c, dtype=float)
    _check_positive(dt_c=dt_c)
    return 2.0 * dt_c


def events_beat_frames(dt_c_events, dt_fps, dt_c_frames, one_shot: bool = False):
    """The paper's conditions for the event method to have the lower worst-case latency.

    Two-shot: dt_c^e < dt_FPS; one-shot: dt_c^e < dt_FPS + dt_c^i / 2 (both as in the paper).
    """
    dt_c_events, dt_fps, dt_c_frames = (np.asarray(v, dtype=float) for v in (dt_c_events, dt_fps, dt_c_frames))
    _check_positive(dt_c_events=dt_c_events, dt_fps=dt_fps, dt_c_frames=dt_c_frames)
    bound = dt_fps + 0.5 * dt_c_frames if one_shot else dt_fps
    return dt_c_events < bound


def _check_positive(**values) -> None:
    for name, value in values.items():
        if not np.all(np.isfinite(value)) or np.any(value <= 0):
            raise ValueError(f"{name} must be positive and finite (seconds), got {value}")
