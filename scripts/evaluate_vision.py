#!/usr/bin/env python3
"""Vision evaluation (paper Table II): run the event frontend on simulated throws per grid cell.

Cells: aim deviation from the net centre < 0.4 / < 0.6 m x release speed < 9 / < 15 m/s (speeds
from 5 m/s). A throw succeeds when its last impact estimate before the ball reaches the catching
plane lies within the net radius (0.15 m) of the truth. Throws are simulated on the fly (seeded)
or read from --data (npz files written by simulate_throws.py, binned by their speed and aim).

Example: PYTHONPATH=$PWD python scripts/evaluate_vision.py --throws-per-cell 10 --seed 0 --json outputs/vision.json
"""

from __future__ import annotations

import argparse
import json
import re
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from legged_catch.eventsim.recording import Recording
from legged_catch.eventsim.replay import NET_RADIUS, ReplayResult, replay
from legged_catch.eventsim.event_model import EventModelConfig
from legged_catch.eventsim.simulator import SimulationConfig, simulate_throw
from legged_catch.perception.acceptance import AcceptanceConfig
from legged_catch.perception.ball_choice import BallChoiceConfig
from legged_catch.perception.ballistic_fit import MASK_RANGE_NOISE, BallisticFitConfig
from legged_catch.perception.recorded import frontend_for
from legged_catch.perception.rim_fit import RimFitConfig
from legged_catch.perception.depth import DepthConfig
from legged_catch.perception.noise import NoiseFilterConfig
from legged_catch.perception.frontend import ACQUISITION_SEGMENTATION, FrontendConfig, acquisition_segmentation
from legged_catch.perception.segmentation import SegmentationConfig
from legged_catch.perception.throw import ThrowConfig
from legged_catch.perception.trajectory import RansacConfig

MIN_SPEED = 5.0


@dataclass(frozen=True)
class Cell:
    """One cell of the paper's vision table and its published success rate."""

    deviation_max: float
    speed_max: float
    paper_success: float


PAPER_TABLE = (Cell(0.4, 9.0, 0.933), Cell(0.4, 15.0, 0.889), Cell(0.6, 9.0, 0.737), Cell(0.6, 15.0, 0.503))


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--throws-per-cell", type=int, default=2, help="simulated throws per grid cell")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first throw")
    parser.add_argument("--data", type=Path, default=None, help="evaluate these recordings instead of simulating")
    parser.add_argument("--rate-hz", type=float, default=100.0, help="frontend update rate (paper: 100 Hz; its public code: 200 Hz)")
    parser.add_argument("--json", type=Path, default=None, help="write per-throw results and the table here")
    parser.add_argument("--refit", choices=("euclidean", "lambda"), default="euclidean", help="frontend trajectory refit metric (paper: euclidean)")
    parser.add_argument("--size-estimator", choices=("across_motion", "long_side", "short_side"), default=DepthConfig.size_estimator, help="ball size in the image (paper: long_side)")
    parser.add_argument("--centre", choices=("box", "leading_edge"), default=DepthConfig.centre, help="ball centre in the box (paper: box)")
    parser.add_argument("--sigma-z2", type=float, default=RansacConfig.sigma_z2, help="RANSAC depth variance relative to the bearing's (paper: 5)")
    gravity = parser.add_argument_group("gravity refit (perception/ballistic_fit.py)")
    gravity.add_argument("--gravity-fit", choices=("on", "off"), default="on" if BallisticFitConfig.enabled else "off", help="refit the parabola to the bearings, gravity fixing the scale")
    gravity.add_argument("--bearing-sigma-px", type=float, default=BallisticFitConfig.bearing_sigma_px, help="box-centre noise in pixels")
    gravity.add_argument("--depth-noise-sigma", type=float, default=None, help="independent relative noise of each size-based range "
                         f"(default {BallisticFitConfig.depth_noise_sigma}, with --rim-fit off {MASK_RANGE_NOISE['depth_noise_sigma']})")
    gravity.add_argument("--depth-far-sigma", type=float, default=None, help="relative noise of ranges that read farther than the fit "
                         f"(default {BallisticFitConfig.depth_far_sigma}, with --rim-fit off {MASK_RANGE_NOISE['depth_far_sigma']})")
    gravity.add_argument("--depth-bias-sigma", type=float, default=BallisticFitConfig.depth_bias_sigma, help="prior on the relative size bias shared by a throw's detections")
    gravity.add_argument("--loss", choices=("linear", "soft_l1", "huber", "cauchy"), default=BallisticFitConfig.loss, help="robust loss of the refit")
    gates = parser.add_argument_group("publication gates (perception/acceptance.py) and the size gate")
    gates.add_argument("--min-inliers", type=int, default=AcceptanceConfig.min_inliers, help="RANSAC inliers a published fit needs")
    gates.add_argument("--min-span-s", type=float, default=AcceptanceConfig.min_span_s, help="time between its first and last inlier")
    gates.add_argument("--early-max-impact-sigma-m", type=float, default=AcceptanceConfig.early_max_impact_sigma_m, help="publish a refit with fewer inliers when its impact std is this small (0: off)")
    gates.add_argument("--early-min-inliers", type=int, default=AcceptanceConfig.early_min_inliers, help="inliers an early fit needs")
    gates.add_argument("--early-min-span-s", type=float, default=AcceptanceConfig.early_min_span_s, help="time an early fit's inliers span")
    gates.add_argument("--noise-filter-support", type=int, default=NoiseFilterConfig.min_support, help="drop events with fewer events in their 8 neighbouring pixels (0: off; perception/noise.py)")
    gates.add_argument("--min-points-for-fit", type=int, default=ThrowConfig.min_points_for_fit, help="detections of a throw before the first trajectory fit")
    gates.add_argument("--median-window", type=int, default=ThrowConfig.median_window, help="published impacts the median runs over")
    gates.add_argument("--theta0", type=float, default=SegmentationConfig.theta0, help="moving-pixel threshold on rho at rest (perception/segmentation.py)")
    gates.add_argument("--open-px", type=int, default=SegmentationConfig.open_px, help="opening kernel of the moving mask, pixels")
    gates.add_argument("--rim-fit", choices=("on", "off"), default="on" if RimFitConfig.enabled else "off", help="refine each detected ball by the circle of its rim's events (perception/rim_fit.py); off also takes the mask's range noise model unless --depth-*-sigma are given")
    gates.add_argument("--range-sigma-scale", type=float, default=RimFitConfig.range_sigma_scale,
                       help="each rim-fitted range's noise in the gravity refit: the fit's own relative std times this "
                            "(0: the refit's fixed --depth-*-sigma for every detection)")
    gates.add_argument("--ball-choice", choices=("on", "off"), default="on" if BallChoiceConfig.enabled else "off", help="prefer the box near the throw's predicted ball to the largest (perception/ball_choice.py)")
    gates.add_argument("--acquisition-open-px", type=int, default=ACQUISITION_SEGMENTATION.open_px, help="opening kernel of the mask until a throw is established, pixels (0: the mask's own; FrontendConfig.acquisition_segmentation)")
    gates.add_argument("--acquisition-detections", type=int, default=FrontendConfig.acquisition_detections, help="detections that establish a throw")
    gates.add_argument("--min-size-px", type=float, default=DepthConfig.min_size_px, help="smallest ball box (pixels at the reference focal length)")
    parser.add_argument("--lead-speed-min", type=float, default=10.0, help="report the lead of the first usable estimate over throws at least this fast, m/s")
    parser.add_argument("--save", type=Path, default=None, help="also write the simulated recordings here (replay them later with --data)")
    parser.add_argument("--ego-motion-scale", type=float, default=1.0, help="multiply the robot's scripted body motion (0: still)")
    sensor = parser.add_argument_group("simulated sensor (throws simulated here; --data recordings keep theirs)")
    sensor.add_argument("--speed-min", type=float, default=MIN_SPEED, help="slowest release speed of every cell, m/s")
    sensor.add_argument("--hfov-deg", type=float, default=None, help="horizontal field of view of an undistorted lens (default: the reference DVXplorer lens, about 57 deg)")
    sensor.add_argument("--noise-rate-hz", type=float, default=EventModelConfig.noise_rate_hz, help="background activity per pixel (0.5 Hz = 150 kev/s at 640x480)")
    sensor.add_argument("--hot-pixel-fraction", type=float, default=EventModelConfig.hot_pixel_fraction, help="share of pixels that fire on their own")
    sensor.add_argument("--hot-pixel-rate-hz", type=float, default=EventModelConfig.hot_pixel_rate_hz, help="rate of each hot pixel")
    return parser.parse_args()


def simulation_config(args: argparse.Namespace) -> SimulationConfig:
    """The simulator with the sensor the options ask for."""
    base = SimulationConfig()
    camera = base.camera
    if args.hfov_deg is not None:
        if not 10.0 < args.hfov_deg < 170.0:
            raise SystemExit(f"--hfov-deg must be in (10, 170), got {args.hfov_deg}")
        focal = 0.5 * camera.width / np.tan(np.radians(0.5 * args.hfov_deg))
        camera = replace(camera, fx=focal, fy=focal, cx=0.5 * camera.width, cy=0.5 * camera.height, dist=(0.0, 0.0, 0.0, 0.0, 0.0))
    event_model = replace(base.event_model, noise_rate_hz=args.noise_rate_hz, hot_pixel_fraction=args.hot_pixel_fraction, hot_pixel_rate_hz=args.hot_pixel_rate_hz)
    return replace(base, camera=camera, event_model=event_model, ego_motion=base.ego_motion.scaled(args.ego_motion_scale))


def simulated_recordings(cells, per_cell: int, seed: int, base: SimulationConfig, speed_min: float, save: Path | None):
    """Yield ([cell index], recording) for per_cell fresh throws in each cell (saved as cell<i>_seed<s>.npz)."""
    for index, cell in enumerate(cells):
        config = replace(base, throw=replace(base.throw, speed_range=(speed_min, cell.speed_max), deviation_max=cell.deviation_max))
        for offset in range(per_cell):
            recording, _ = simulate_throw(config, seed + index * per_cell + offset)
            if save is not None:
                recording.save(save / f"cell{index}_seed{int(recording.seed)}.npz")
            yield [index], recording


def stored_recordings(folder: Path, cells):
    """Yield (cell indices, recording) for the npz files in ``folder``: the cell named in the file name
    (as --save writes them), else every cell the throw's speed and aim fall into."""
    paths = sorted(folder.glob("*.npz"))
    if not paths:
        raise SystemExit(f"no .npz recordings in {folder}")
    for path in paths:
        recording = Recording.load(path)
        named = re.match(r"cell(\d+)_", path.name)
        if named and int(named.group(1)) < len(cells):
            yield [int(named.group(1))], recording
            continue
        inside = [i for i, c in enumerate(cells) if float(recording.speed) < c.speed_max and float(recording.aim_deviation) < c.deviation_max]
        yield inside, recording


def error_at_distance(recording: Recording, result: ReplayResult, distance_m: float) -> float:
    """Error of the estimate the frontend had when the ball came within ``distance_m`` of the
    catching plane (inf: none by then)."""
    R_wb = recording.T_world_base[:, :3, :3]
    gravity_base = np.einsum("nji,j->ni", R_wb, [0.0, 0.0, -9.81])
    normal_base = np.cross([0.0, 1.0, 0.0], gravity_base)
    normal_base /= np.linalg.norm(normal_base, axis=1, keepdims=True)
    ball_base = np.einsum("nji,nj->ni", R_wb, recording.ball_position_world - recording.T_world_base[:, :3, 3])
    ahead = np.einsum("ni,ni->n", ball_base, normal_base)  # distance in front of the plane
    close = np.flatnonzero((recording.pose_t_us >= recording.release_t_us) & (np.abs(ahead) <= distance_m))
    if not close.size:
        return float("inf")
    seen = np.flatnonzero(result.update_t_us <= recording.pose_t_us[close[0]])
    error = result.errors[seen[-1]] if seen.size else np.nan
    return float(error) if np.isfinite(error) else float("inf")


def first_lead_s(result: ReplayResult, usable: bool) -> float:
    """Time from the first estimate (usable: within the net radius) to the ball's crossing (NaN: none)."""
    ok = result.before_crossing & np.isfinite(result.errors) & (result.update_t_us >= result.release_t_us)
    if usable:
        ok &= result.errors < NET_RADIUS
    first = np.flatnonzero(ok)
    return float(result.crossing_t_us - result.update_t_us[first[0]]) * 1e-6 if first.size else float("nan")


def summarise(results: list[ReplayResult]) -> dict:
    finals = np.array([r.final_error for r in results])
    finite = finals[np.isfinite(finals)]
    delays = np.array([r.first_estimate_delay_s for r in results])
    fractions = np.array([r.estimate_success_fraction for r in results])
    processing = np.concatenate([r.processing_s for r in results]) if results else np.zeros(0)
    return {
        "throws": len(results),
        "success": float(np.mean(finals < 0.15)) if results else float("nan"),
        "no_estimate": int(np.sum(~np.isfinite(finals))),
        "mean_final_error_m": float(finite.mean()) if finite.size else float("nan"),
        "median_final_error_m": float(np.median(finite)) if finite.size else float("nan"),
        "estimate_success_fraction": float(np.nanmean(fractions)) if np.isfinite(fractions).any() else float("nan"),
        "first_estimate_delay_s": float(np.nanmean(delays)) if np.isfinite(delays).any() else float("nan"),
        "processing_ms_mean": float(processing.mean() * 1e3) if processing.size else float("nan"),
        "processing_ms_p95": float(np.percentile(processing, 95) * 1e3) if processing.size else float("nan"),
    }


def main() -> None:
    args = parse_args()
    if args.throws_per_cell < 1:
        raise SystemExit("--throws-per-cell must be at least 1")
    if not args.range_sigma_scale >= 0:
        raise SystemExit(f"--range-sigma-scale must be >= 0 (0: the refit's fixed noise), got {args.range_sigma_scale}")
    cells = PAPER_TABLE
    range_noise = {**({} if args.rim_fit == "on" else MASK_RANGE_NOISE),
                   **{name: value for name, value in (("depth_noise_sigma", args.depth_noise_sigma), ("depth_far_sigma", args.depth_far_sigma)) if value is not None}}
    ballistic = BallisticFitConfig(enabled=args.gravity_fit == "on", bearing_sigma_px=args.bearing_sigma_px, depth_bias_sigma=args.depth_bias_sigma,
                                   loss=args.loss, **range_noise)
    acceptance = AcceptanceConfig(min_inliers=args.min_inliers, min_span_s=args.min_span_s, early_max_impact_sigma_m=args.early_max_impact_sigma_m,
                                  early_min_inliers=args.early_min_inliers, early_min_span_s=args.early_min_span_s)
    noise_filter = NoiseFilterConfig(min_support=args.noise_filter_support)
    try:
        throw = ThrowConfig(min_points_for_fit=args.min_points_for_fit, median_window=args.median_window)
    except ValueError as error:
        raise SystemExit(f"--min-points-for-fit / --median-window: {error}") from None
    if args.acquisition_detections < 1:
        raise SystemExit(f"--acquisition-detections must be >= 1, got {args.acquisition_detections}")
    try:
        segmentation = SegmentationConfig(theta0=args.theta0, open_px=args.open_px)
        acquisition = {"acquisition_segmentation": acquisition_segmentation(args.acquisition_open_px, segmentation),
                       "acquisition_detections": args.acquisition_detections}
    except ValueError as error:
        raise SystemExit(f"--theta0 / --open-px / --acquisition-open-px: {error}") from None
    source = stored_recordings(args.data, cells) if args.data else simulated_recordings(cells, args.throws_per_cell, args.seed, simulation_config(args), args.speed_min, args.save)
    total = None if args.data else len(cells) * args.throws_per_cell
    per_cell: list[list[ReplayResult]] = [[] for _ in cells]
    rows = []
    simulate_s = frontend_s = 0.0
    tic = time.perf_counter()
    for indices, recording in tqdm(source, total=total, desc="throws", unit="throw"):
        simulate_s += time.perf_counter() - tic
        tic = time.perf_counter()
        frontend = frontend_for(recording, args.refit, args.size_estimator, args.sigma_z2, ballistic, args.centre, acceptance, args.min_size_px,
                                noise_filter, throw, segmentation, ball_choice=BallChoiceConfig(enabled=args.ball_choice == "on"),
                                rim_fit=RimFitConfig(enabled=args.rim_fit == "on", range_sigma_scale=args.range_sigma_scale or None), **acquisition)
        result = replay(recording, frontend, args.rate_hz)
        frontend_s += time.perf_counter() - tic
        for index in indices:
            per_cell[index].append(result)
        rows.append(
            {
                "seed": int(recording.seed),
                "cells": indices,
                "speed_m_s": float(recording.speed),
                "aim_deviation_m": float(recording.aim_deviation),
                "crossing_deviation_m": recording.crossing_deviation,
                "final_error_m": result.final_error,
                "success": result.success,
                "first_estimate_delay_s": result.first_estimate_delay_s,
                "estimate_success_fraction": result.estimate_success_fraction,
                "first_estimate_lead_s": first_lead_s(result, usable=False),
                "first_usable_lead_s": first_lead_s(result, usable=True),
                "error_at_1p5m_m": error_at_distance(recording, result, 1.5),
            }
        )
        tic = time.perf_counter()
    summaries = [summarise(results) for results in per_cell]
    overall = summarise([result for results in per_cell for result in results])

    print("\nVision success (final impact estimate within 0.15 m), ours vs paper Table II")
    print(f"{'deviation':>10} | {'speed < 9 m/s':>22} | {'speed < 15 m/s':>22}")
    for deviation in (0.4, 0.6):
        cells_in_row = [(c, s) for c, s in zip(cells, summaries) if c.deviation_max == deviation]
        text = " | ".join(f"{100 * s['success']:5.1f} % (paper {100 * c.paper_success:4.1f} %) n={s['throws']:<3}" for c, s in cells_in_row)
        print(f"{'< ' + str(deviation) + ' m':>10} | {text}")
    print(f"\n{'cell':>14} {'mean err m':>10} {'median m':>9} {'none':>5} {'est ok %':>9} {'first est s':>11} {'fe ms':>6} {'p95 ms':>7}")
    for cell, s in zip(cells, summaries):
        label = f"<{cell.deviation_max} m,<{cell.speed_max:g}"
        print(
            f"{label:>14} {s['mean_final_error_m']:>10.3f} {s['median_final_error_m']:>9.3f} {s['no_estimate']:>5} {100 * s['estimate_success_fraction']:>9.1f}"
            f" {s['first_estimate_delay_s']:>11.3f} {s['processing_ms_mean']:>6.1f} {s['processing_ms_p95']:>7.1f}"
        )
    print(f"{'all':>14} {overall['mean_final_error_m']:>10.3f} {overall['median_final_error_m']:>9.3f} {overall['no_estimate']:>5} {100 * overall['estimate_success_fraction']:>9.1f}"
          f" {overall['first_estimate_delay_s']:>11.3f} {overall['processing_ms_mean']:>6.1f} {overall['processing_ms_p95']:>7.1f}   success {100 * overall['success']:.1f} % of {overall['throws']}")
    at_1p5 = np.array([r["error_at_1p5m_m"] for r in rows])
    print(f"estimate within {NET_RADIUS} m when the ball was 1.5 m from the catching plane: {int(np.sum(at_1p5 < NET_RADIUS))} of {len(rows)} throws"
          f" ({int(np.sum(~np.isfinite(at_1p5)))} without any estimate by then)")
    fast = [r for r in rows if r["speed_m_s"] >= args.lead_speed_min]
    if fast:
        estimate_leads = np.array([r["first_estimate_lead_s"] for r in fast])
        usable_leads = np.array([r["first_usable_lead_s"] for r in fast])
        # A throw without a usable estimate counts as no lead at all (0 s) in the median.
        print(f"throws >= {args.lead_speed_min:g} m/s ({len(fast)}): first estimate {np.nanmedian(estimate_leads) if np.isfinite(estimate_leads).any() else float('nan'):.3f} s"
              f" before the crossing (median), first usable (< {NET_RADIUS} m) {np.median(np.nan_to_num(usable_leads, nan=0.0)):.3f} s (median, none = 0; {int(np.isnan(usable_leads).sum())} without)")
    print(f"simulation {simulate_s:.0f} s, frontend replay {frontend_s:.0f} s ({len(rows)} throws)")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        payload = {"cells": [{**vars(c), **s} for c, s in zip(cells, summaries)], "overall": overall, "throws": rows, "rate_hz": args.rate_hz, "ego_motion_scale": args.ego_motion_scale, "seed": args.seed, "refit": args.refit,
                   "size_estimator": args.size_estimator, "sigma_z2": args.sigma_z2, "centre": args.centre, "gravity_fit": vars(ballistic),
                   "throw": vars(throw), "segmentation": vars(segmentation),
                   "acquisition_detections": args.acquisition_detections, "acquisition_open_px": args.acquisition_open_px}
        args.json.write_text(json.dumps(payload, indent=1))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
