#!/usr/bin/env python3
"""Time the event frontend per update at 640x480 for several event rates (default config, 5 ms steps).

The stream is the analytic test scene (camera swaying over a sharp-edged texture, a ball
crossing the view), simulated for each rate with a texture fine enough to produce it. Each
timed step is ``push_events`` of the newest events plus ``update`` on one core: OpenCV runs
with ``cv2.setNumThreads(1)`` and the BLAS / OpenMP pools are limited to one thread before
numpy loads. CPU time (``time.thread_time``) is reported next to wall time because on a shared
machine the wall time also counts the time the process waits for a core. The real-time
factor is the step length over the mean CPU time per step (>= 1: the frontend keeps up).

Each rate's stream is timed ``--repeat`` times after ``--warmup`` untimed passes, a fresh frontend each pass, and
the table pools the timed ones.

Example: PYTHONPATH=$PWD taskset -c 1 python scripts/benchmark_frontend.py --rates 0.5 2 5 24
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import time
from collections.abc import Iterator
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from legged_catch.perception import CameraModel, Frontend, FrontendConfig  # noqa: E402
from legged_catch.perception.ballistic_fit import MASK_RANGE_NOISE, BallisticFitConfig  # noqa: E402
from legged_catch.perception.rim_fit import RimFitConfig  # noqa: E402
from legged_catch.perception.synthetic import SyntheticScene, simulate_events  # noqa: E402


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rates", type=float, nargs="+", default=[0.5, 2.0, 5.0, 24.0], help="event rates in Mev/s")
    parser.add_argument("--windows-ms", type=float, nargs="+", default=[FrontendConfig.window_us * 1e-3], help="event window lengths (default: the frontend's)")
    parser.add_argument("--step-ms", type=float, default=5.0, help="time between updates (200 Hz reference)")
    parser.add_argument("--duration-s", type=float, default=0.25, help="simulated stream length")
    parser.add_argument("--gyro", type=float, nargs=3, default=[0.05, 0.12, 0.03], help="camera rate (rad/s, camera frame): body sway")
    parser.add_argument("--gravity-fit", choices=("on", "off"), default="on" if BallisticFitConfig.enabled else "off", help="refit to the bearings with gravity (perception/ballistic_fit.py)")
    parser.add_argument("--rim-fit", choices=("on", "off"), default="on" if RimFitConfig.enabled else "off", help="refine each detection by its rim's events (perception/rim_fit.py)")
    parser.add_argument("--repeat", type=int, default=3, help="passes over each stream, each with a fresh frontend; the statistics pool their updates "
                        "(one pass of the 0.25 s stream times 43 updates, and its median moves by tenths of a ms between runs)")
    parser.add_argument("--warmup", type=int, default=1, help="untimed passes over each stream first (the pass right after the stream's "
                        "simulation ran up to half again slower: cold caches, first touches of the frontend's buffers)")
    parser.add_argument("--threads", type=int, default=1, help="OpenCV threads (1 = the one-core number)")
    parser.add_argument("--scale", type=float, default=1.0, help="camera resolution relative to 640x480 (small for a quick check)")
    parser.add_argument("--profile", type=int, default=0, metavar="N", help="after the timing, one more pass over each stream under cProfile, "
                        "printing the N functions with the most own time per update (each compiled kernel and OpenCV call counts as one; "
                        "the profiler slows the Python between them; 0: none)")
    parser.add_argument("--json", type=Path, default=None, help="also write the table's rows here (with the per-pass medians)")
    return parser.parse_args(argv)


def make_stream(args: argparse.Namespace, camera: CameraModel, rate_ev_s: float, probes: dict):
    """Simulate the scene with a background texture fine enough to give about ``rate_ev_s``.

    ``probes`` caches the streams simulated per texture frequency, shared between rates.
    """
    print(f"simulating {args.duration_s:.2f} s at {camera.width}x{camera.height} for {rate_ev_s / 1e6:.1f} Mev/s ...", flush=True)
    scene = SyntheticScene(
        camera, duration_s=args.duration_s, gyro_rad_s=tuple(args.gyro),
        ball_p0=(-1.2, -0.2, 2.5), ball_v0=(6.0, 0.5, -1.0), gravity=(0.0, 9.81, 0.0), step_s=5e-4,
        ball_brightness=0.2,  # a grey ball: a black one alone fires about 1 Mev/s at this speed
    )
    # The rate is about a + b * (edges per radian), the ball alone giving the floor a: secant
    # steps find the texture for the target rate (or the floor, if that is above it).
    streams = {}

    def simulate_rate(frequency: float) -> float:
        if frequency not in probes:
            probes[frequency] = simulate_events(SyntheticScene(**{**scene.__dict__, "texture_frequency": frequency}))
        events = probes[frequency]
        print(f"  texture {frequency:.0f} /rad -> {events.rate_ev_s / 1e6:.2f} Mev/s", flush=True)
        streams[abs(events.rate_ev_s - rate_ev_s)] = events
        return events.rate_ev_s

    frequencies = [scene.texture_frequency, 2.0 * scene.texture_frequency]
    rates = [simulate_rate(f) for f in frequencies]
    while min(streams) > 0.05 * rate_ev_s and len(rates) < 6:
        slope = (rates[-1] - rates[-2]) / (frequencies[-1] - frequencies[-2])
        frequencies.append(max(1.0, frequencies[-1] + (rate_ev_s - rates[-1]) / max(slope, 1e-9)))
        rates.append(simulate_rate(frequencies[-1]))
    return streams[min(streams)]


def timed_steps(events, window_us: int, step_us: int, camera: CameraModel, gravity_fit: bool, rim_fit: bool = RimFitConfig.enabled
                ) -> Iterator[tuple[int, float, float, bool]]:
    """One fresh frontend stepped over ``events``: per step its time (us), the wall and CPU time (s) of
    push_events + update, and whether that update detected the ball itself (its window gave a new detection).

    CPU time (``time.thread_time``) is the one-core cost even when other processes share the
    machine; wall time includes being descheduled. A detection is counted only in the update
    that made it: ``estimate.detections`` keeps the throw's points for several updates after
    the ball was last seen, so a non-empty list does not mean the ball was found in this window.
    """
    x, y, t, p = events.x, events.y, events.t_us, events.p
    range_noise = {} if rim_fit else MASK_RANGE_NOISE  # without the rim fit, the mask's ranges and their noise model
    frontend = Frontend(FrontendConfig(camera=camera, window_us=window_us, ballistic=BallisticFitConfig(enabled=gravity_fit, **range_noise),
                                       rim_fit=RimFitConfig(enabled=rim_fit)))
    frontend.push_pose(0, np.eye(4), np.eye(4))
    last_point = None
    bounds = np.searchsorted(t, np.arange(0, t[-1] + step_us, step_us), side="right")
    for k in range(1, bounds.size):
        t_now = k * step_us
        frontend.push_imu(t_now, events.gyro_rad_s, (0.0, -9.81, 0.0))
        start, start_cpu = time.perf_counter(), time.thread_time()
        frontend.push_events(x[bounds[k - 1] : bounds[k]], y[bounds[k - 1] : bounds[k]], t[bounds[k - 1] : bounds[k]], p[bounds[k - 1] : bounds[k]])
        estimate = frontend.update(t_now)
        elapsed, elapsed_cpu = time.perf_counter() - start, time.thread_time() - start_cpu
        point = estimate.detections[-1] if len(estimate.detections) else None
        yield t_now, elapsed, elapsed_cpu, point is not None and (last_point is None or not np.array_equal(point, last_point))
        last_point = point


def time_updates(events, window_us: int, step_us: int, camera: CameraModel, gravity_fit: bool, rim_fit: bool = RimFitConfig.enabled):
    """Per-step wall and CPU time (s) and whether the step detected the ball (:func:`timed_steps`), full windows only."""
    steps = [step[1:] for step in timed_steps(events, window_us, step_us, camera, gravity_fit, rim_fit) if step[0] >= window_us]
    wall, cpu, detected = zip(*steps) if steps else ((), (), ())
    return np.asarray(wall), np.asarray(cpu), np.asarray(detected, dtype=bool)


def print_profile(events, window_us: int, step_us: int, camera: CameraModel, gravity_fit: bool, rim_fit: bool, top: int) -> None:
    """One pass of :func:`timed_steps` under cProfile: the ``top`` functions by own time, per update (every update
    of the pass, the first partial windows too)."""
    profiler = cProfile.Profile()
    updates = len(profiler.runcall(lambda: list(timed_steps(events, window_us, step_us, camera, gravity_fit, rim_fit))))
    stats = pstats.Stats(profiler).stats  # (file, line, function) -> (primitive calls, calls, own s, cumulative s, callers)
    print(f"\nprofile of one pass at {events.rate_ev_s / 1e6:.1f} Mev/s ({updates} updates, {window_us / 1e3:g} ms window), by own time:")
    print("| function | where | own ms per update | calls per update |")
    print("|---|---|---:|---:|")
    for (file, line, function), (_, calls, own_s, _, _) in sorted(stats.items(), key=lambda item: -item[1][2])[:top]:
        where = "built-in" if file == "~" else f"{Path(file).parent.name}/{Path(file).name}:{line}"
        print(f"| {function} | {where} | {own_s / updates * 1e3:.3f} | {calls / updates:.1f} |")


def benchmark_camera(scale: float) -> CameraModel:
    """The reference DVXplorer calibration, scaled in resolution."""
    if not 0 < scale <= 1:
        raise SystemExit(f"--scale must be in (0, 1], got {scale}")
    c = CameraModel.dvxplorer_reference()
    return CameraModel(round(c.width * scale), round(c.height * scale), c.fx * scale, c.fy * scale, c.cx * scale, c.cy * scale, c.dist)


def main(argv: list[str] | None = None) -> list[dict]:
    """Run the benchmark, print its table and return its rows."""
    args = parse_args(argv)
    if args.repeat < 1 or args.warmup < 0 or args.profile < 0:
        raise SystemExit(f"--repeat must be at least 1, --warmup and --profile at least 0, got {args.repeat}, {args.warmup}, {args.profile}")
    cv2.setNumThreads(args.threads)
    camera = benchmark_camera(args.scale)
    rows, probes = [], {}
    step_ms = args.step_ms
    for rate in args.rates:
        events = make_stream(args, camera, rate * 1e6, probes)
        print(f"stream: {events.t_us.size} events, {events.rate_ev_s / 1e6:.2f} Mev/s", flush=True)
        for window_ms in args.windows_ms:
            passes = [time_updates(events, int(window_ms * 1e3), int(step_ms * 1e3), camera, args.gravity_fit == "on", args.rim_fit == "on")
                      for _ in range(args.warmup + args.repeat)][args.warmup:]
            wall, cpu, detected = (np.concatenate(column) for column in zip(*passes))
            row = {
                "rate_mev_s": events.rate_ev_s / 1e6, "window_ms": window_ms, "events_per_window": events.rate_ev_s * window_ms * 1e-3,
                "cpu_median_ms": np.median(cpu) * 1e3, "cpu_p95_ms": np.percentile(cpu, 95) * 1e3,
                "cpu_median_found_ms": np.median(cpu[detected]) * 1e3 if detected.any() else float("nan"),
                "wall_median_ms": np.median(wall) * 1e3, "real_time_factor": step_ms / (np.mean(cpu) * 1e3),
                "found": detected.mean(), "updates": cpu.size, "pass_medians_ms": [float(np.median(c) * 1e3) for _, c, _ in passes],
            }
            rows.append(row)
            print(f"  {rate:.1f} Mev/s, {window_ms:.0f} ms window: median CPU {row['cpu_median_ms']:.2f} ms, p95 {row['cpu_p95_ms']:.2f} ms"
                  f" (per pass: {', '.join(f'{m:.2f}' for m in row['pass_medians_ms'])})", flush=True)
            if args.profile:
                print_profile(events, int(window_ms * 1e3), int(step_ms * 1e3), camera, args.gravity_fit == "on", args.rim_fit == "on", args.profile)
    print(f"\n{camera.width}x{camera.height}, a step every {step_ms:g} ms, CPU time per step (push_events + update) on one thread")
    print("| rate Mev/s | window ms | events/window | CPU median ms | CPU p95 ms | CPU median, ball found ms | wall median ms | real-time factor | ball found | updates |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['rate_mev_s']:.1f} | {r['window_ms']:.0f} | {r['events_per_window']:.0f} | {r['cpu_median_ms']:.2f} | {r['cpu_p95_ms']:.2f} | {r['cpu_median_found_ms']:.2f} |"
              f" {r['wall_median_ms']:.2f} | {r['real_time_factor']:.2f} | {r['found']:.0%} | {r['updates']} |")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(rows, indent=1))  # numpy's float64 is a float
    return rows


if __name__ == "__main__":
    main()
