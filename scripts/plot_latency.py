#!/usr/bin/env python3
"""Draw the paper's worst-case latency comparison (Sec. III, Fig. 2) and print it as a table.

Standard camera (two-shot) over a frame-rate range against event cameras (two-shot and
one-shot) for given processing times; the default event time is the paper's 100 Hz frontend.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from legged_catch.perception.latency import event_latency_one_shot, event_latency_two_shot, frame_latency


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--event-proc-ms", type=float, default=10.0, help="event frontend time per detection")
    parser.add_argument("--frame-proc-ms", type=float, default=10.0, help="image pipeline time per frame")
    parser.add_argument("--fps-min", type=float, default=10.0)
    parser.add_argument("--fps-max", type=float, default=240.0)
    parser.add_argument("--out", type=Path, default=Path("outputs/latency.png"), help="figure path (.png, .pdf)")
    args = parser.parse_args()
    if not 0 < args.fps_min < args.fps_max:
        parser.error("need 0 < --fps-min < --fps-max")
    if args.event_proc_ms <= 0 or args.frame_proc_ms <= 0:
        parser.error("processing times must be positive")
    return args


def main() -> None:
    args = parse_args()
    fps = np.geomspace(args.fps_min, args.fps_max, 200)
    dt_c_events, dt_c_frames = args.event_proc_ms * 1e-3, args.frame_proc_ms * 1e-3
    frames_ms = frame_latency(1.0 / fps, dt_c_frames) * 1e3
    two_shot_ms = float(event_latency_two_shot(dt_c_events)) * 1e3
    one_shot_ms = float(event_latency_one_shot(dt_c_events)) * 1e3

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(fps, frames_ms, label=f"standard camera, two-shot ({args.frame_proc_ms:g} ms/frame)")
    ax.axhline(two_shot_ms, color="C1", label=f"events, two-shot ({args.event_proc_ms:g} ms)")
    ax.axhline(one_shot_ms, color="C2", linestyle="--", label=f"events, one-shot ({args.event_proc_ms:g} ms)")
    ax.set_xscale("log")
    ax.set_xlabel("camera frame rate (Hz)")
    ax.set_ylabel("worst-case latency (ms)")
    ax.set_title("Worst-case latency to a parabola estimate")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(args.out, dpi=150)
    print(f"wrote {args.out}")

    print("| frame rate Hz | frames ms | events two-shot ms | events one-shot ms |")
    print("|---:|---:|---:|---:|")
    for rate in np.unique(np.clip([args.fps_min, 30, 60, 120, args.fps_max], args.fps_min, args.fps_max)):
        frames = float(frame_latency(1.0 / rate, dt_c_frames)) * 1e3
        print(f"| {rate:.0f} | {frames:.1f} | {two_shot_ms:.1f} | {one_shot_ms:.1f} |")


if __name__ == "__main__":
    main()
