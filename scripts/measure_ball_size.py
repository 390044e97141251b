#!/usr/bin/env python3
"""Depth-from-size error per detection on recorded throws, for each ball-size estimator.

Replays eventsim recordings (npz) into the frontend and, at every update that found a box, asks
each `DepthConfig.size_estimator` for the ball's position from that same box (boxes it rejects
count as missing); the ratio of its distance to the true distance (from the recording's ball and
camera poses) is 1 when the size is right and below 1 when the box reads too large (too close). Prints the median, the median
absolute deviation and the share of detections more than 10 % off, by time since release, by the
ball's true image size and by its off-axis angle.

Example: PYTHONPATH=$PWD python scripts/measure_ball_size.py --data outputs/throws --limit 20
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from tqdm import tqdm

from legged_catch.eventsim.recording import Recording
from legged_catch.eventsim.replay import replay
from legged_catch.perception.depth import DepthConfig, ball_in_camera
from legged_catch.perception.recorded import frontend_for

ESTIMATORS = ("long_side", "short_side", "across_motion")


class BoxRecorder:
    """Wraps a frontend; after each update keeps the newest top box with the update time."""

    def __init__(self, frontend):
        self.frontend, self.boxes, self._last = frontend, [], None

    def __getattr__(self, name):
        return getattr(self.frontend, name)

    def update(self, t_us):
        estimate = self.frontend.update(t_us)
        boxes = self.frontend.last_boxes
        if boxes and boxes[0] is not self._last:
            self._last = boxes[0]
            self.boxes.append((int(t_us), boxes[0]))
        return estimate


def true_ball_in_camera(recording: Recording, t_us: int) -> np.ndarray:
    """Ball centre in the camera frame at ``t_us`` (poses interpolated linearly / nearest)."""
    times = recording.pose_t_us
    i = int(np.clip(np.searchsorted(times, t_us), 1, times.size - 1))
    a = (t_us - times[i - 1]) / (times[i] - times[i - 1])
    ball = (1 - a) * recording.ball_position_world[i - 1] + a * recording.ball_position_world[i]
    T = recording.T_world_camera[i if a > 0.5 else i - 1]
    return T[:3, :3].T @ (ball - T[:3, 3])


def measure(recording: Recording) -> list[dict]:
    """One row per detection: time since release, off-axis angle, distance ratio per estimator."""
    frontend = frontend_for(recording)
    recorder = BoxRecorder(frontend)
    replay(recording, recorder)
    camera, diameter = frontend.config.camera, frontend.config.ball_diameter
    rows = []
    for t_us, box in recorder.boxes:
        truth = true_ball_in_camera(recording, t_us)
        row = {"true_size_px": float(frontend.config.camera.focal_length * diameter / np.linalg.norm(truth)), "since_release_s": (t_us - int(recording.release_t_us)) * 1e-6,
               "off_axis_deg": float(np.degrees(np.arccos(truth[2] / np.linalg.norm(truth))))}
        for name in ESTIMATORS:
            config = DepthConfig(size_estimator=name)
            point = ball_in_camera(box, camera, diameter, config)
            row[name] = np.nan if point is None else float(np.linalg.norm(point) / np.linalg.norm(truth))
        rows.append(row)
    return rows


def summary(ratios: np.ndarray) -> str:
    r = ratios[np.isfinite(ratios)]
    if r.size == 0:
        return f"{'-':>30}"
    median = np.median(r)
    return f"{median:6.3f} {np.median(np.abs(r - median)):6.3f} {100 * np.mean(r < 0.9):5.1f} {100 * np.mean(r > 1.1):5.1f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, required=True, help="folder of eventsim .npz recordings")
    parser.add_argument("--limit", type=int, default=None, help="use only the first N recordings")
    args = parser.parse_args()
    paths = sorted(args.data.glob("*.npz"))[: args.limit]
    if not paths:
        raise SystemExit(f"no .npz recordings in {args.data}")
    rows = [row for path in tqdm(paths, desc="throws", unit="throw") for row in measure(Recording.load(path))]
    if not rows:
        raise SystemExit(f"the frontend found no ball box in the {len(paths)} recordings of {args.data}")
    columns = {key: np.array([row[key] for row in rows]) for key in rows[0]}
    groups = [("all", np.ones(len(rows), bool)), ("< 0.06 s after release", columns["since_release_s"] < 0.06),
              ("later", columns["since_release_s"] >= 0.06)]
    groups += [(f"true size {lo}-{hi} px", (columns["true_size_px"] >= lo) & (columns["true_size_px"] < hi)) for lo, hi in ((0, 20), (20, 30), (30, 200))]
    groups += [(f"off axis {lo}-{hi} deg", (columns["off_axis_deg"] >= lo) & (columns["off_axis_deg"] < hi)) for lo, hi in ((0, 10), (10, 20), (20, 40))]
    print(f"\n{len(rows)} detections in {len(paths)} throws; distance ratio estimate / truth: median, MAD, % < 0.9 (too close), % > 1.1 (too far)")
    print(f"{'detections':>24} {'n':>5} | " + " | ".join(f"{name:^27}" for name in ESTIMATORS))
    for label, mask in groups:
        print(f"{label:>24} {mask.sum():>5} | " + " | ".join(summary(columns[name][mask]) for name in ESTIMATORS))


if __name__ == "__main__":
    main()
