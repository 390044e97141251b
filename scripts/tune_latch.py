#!/usr/bin/env python3
"""Tune when the onboard runner latches the net target, offline, on recorded throws.

Each recording is replayed once through the event frontend at 100 Hz (built by
legged_catch.perception.recorded, as for the other replay scripts), and the per-update outputs the
runner hands ``NetTargetSelector`` (base-frame impact point, time to impact, detection count,
world-from-base pose) are cached as one npz per throw with
the truth of that instant. Every candidate ``NetTargetConfig`` of the grid then runs on the cached
updates exactly as the runner's ``_frontend_update`` feeds it, and the first latch of each throw is
scored per speed bin: latched share, latched within the net radius of the true impact on the
catching plane, median latched error, time left to the impact, delay after the ball is first in
view, and "usable" (within the net radius with at least --min-time-left s to move the net).
Before the latch the robot stands still, so replayed recordings are a valid test bed.

    PYTHONPATH=$PWD python scripts/tune_latch.py --data /work/wt/vision6/outputs/std --stable-within-s none 0.4
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
from tqdm import tqdm

from legged_catch.eventsim.recording import Recording
from legged_catch.eventsim.replay import NET_RADIUS, replay
from legged_catch.onboard.frames import to_frame
from legged_catch.onboard.net_target import NetTargetConfig, NetTargetSelector, parse_optional_seconds
from legged_catch.perception.recorded import frontend_for
from legged_catch.simrobot.ball_view import first_ball_view_us
from legged_catch.simrobot.catch_trial import SPEED_BINS


SPEED_EDGES = (SPEED_BINS[0][1][0], *(upper for _, (_, upper), _ in SPEED_BINS))  # the catch evaluation's bins
CACHE_VERSION = 1


@dataclass
class ThrowUpdates:
    """One throw's frontend updates as the runner sees them, and the truth of each update's instant."""

    t_us: np.ndarray  # (U,) update times
    impact_point_b: np.ndarray  # (U, 3) median-filtered impact point, NaN where None
    time_to_impact_s: np.ndarray  # (U,) NaN where None
    num_detections: np.ndarray  # (U,) detections of the current throw
    T_world_base: np.ndarray  # (U, 4, 4) newest pose pushed before the update
    truth_point_b: np.ndarray  # (U, 3) true impact on that pose's catching plane, base frame
    truth_impact_t_us: np.ndarray  # (U,) when the ball crosses that plane
    net_center_b: np.ndarray  # (3,)
    crossing_t_us: int
    first_view_t_us: int  # ball centre first in the image (-1: never)
    speed: float
    seed: int

    def __post_init__(self) -> None:
        count = len(self.t_us)
        shapes = {"impact_point_b": (count, 3), "time_to_impact_s": (count,), "num_detections": (count,),
                  "T_world_base": (count, 4, 4), "truth_point_b": (count, 3), "truth_impact_t_us": (count,), "net_center_b": (3,)}
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"ThrowUpdates.{name} has shape {np.shape(getattr(self, name))}, expected {shape}")
        for name in ("T_world_base", "truth_point_b", "net_center_b"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"ThrowUpdates.{name} holds NaN or inf")
        if count > 1 and np.any(np.diff(self.t_us) <= 0):
            raise ValueError("ThrowUpdates.t_us must increase")

    def save(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(path, cache_version=CACHE_VERSION, **asdict(self))

    @classmethod
    def load(cls, path: Path) -> "ThrowUpdates":
        with np.load(path) as data:
            if "cache_version" not in data or int(data["cache_version"]) != CACHE_VERSION:
                raise ValueError(f"{path} is not a version {CACHE_VERSION} latch cache; delete it to rebuild")
            missing = [f.name for f in fields(cls) if f.name not in data]
            if missing:
                raise ValueError(f"{path} lacks {missing}")
            values = {f.name: data[f.name] for f in fields(cls)}
        for name in ("crossing_t_us", "first_view_t_us", "seed"):
            values[name] = int(values[name])
        values["speed"] = float(values["speed"])
        return cls(**values)


class UpdateRecorder:
    """Wraps a frontend for replay(): passes everything on and keeps what the runner would hand the selector."""

    def __init__(self, frontend) -> None:
        self.frontend = frontend
        self.T_world_base: np.ndarray | None = None
        self.rows: list[tuple[int, np.ndarray, float, int, np.ndarray]] = []

    def push_events(self, x, y, t_us, p) -> None:
        self.frontend.push_events(x, y, t_us, p)

    def push_imu(self, t_us, gyro_rad_s, acc_m_s2) -> None:
        self.frontend.push_imu(t_us, gyro_rad_s, acc_m_s2)

    def push_pose(self, t_us, T_world_camera, T_world_base) -> None:
        self.frontend.push_pose(t_us, T_world_camera, T_world_base)
        self.T_world_base = np.asarray(T_world_base, dtype=np.float64)

    def update(self, t_us):
        estimate = self.frontend.update(t_us)
        if self.T_world_base is None:
            raise ValueError(f"frontend update at {t_us} us before any pose")
        point = np.full(3, np.nan) if estimate.impact_point_base is None else np.asarray(estimate.impact_point_base, dtype=np.float64)
        time_to_impact = np.nan if estimate.time_to_impact_s is None else float(estimate.time_to_impact_s)
        self.rows.append((int(t_us), point, time_to_impact, len(estimate.detections), self.T_world_base.copy()))
        return estimate


def record_updates(recording: Recording, rate_hz: float = 100.0) -> ThrowUpdates:
    """Replay ``recording`` through a fresh frontend and keep every update the runner would feed the selector."""
    recorder = UpdateRecorder(frontend_for(recording))
    result = replay(recording, recorder, rate_hz)
    t_us, points, times, detections, poses = (np.array(column) for column in zip(*recorder.rows))
    pose_index = np.maximum(np.searchsorted(recording.pose_t_us, result.update_t_us, side="right") - 1, 0)  # as replay() scores
    first_view = first_ball_view_us(recording, 0)
    return ThrowUpdates(t_us, points, times, detections, poses, recording.impact_point_base[pose_index],
                        recording.impact_time_us[pose_index], recording.net_center_base, int(recording.crossing_t_us),
                        -1 if first_view is None else first_view, float(recording.speed), int(recording.seed))


def cached_updates(path: Path, cache_dir: Path, rate_hz: float) -> ThrowUpdates:
    """The throw's updates from ``cache_dir`` (replayed and written there on the first call)."""
    cache = cache_dir / f"{path.stem}_{rate_hz:g}hz.npz"
    if cache.exists():
        return ThrowUpdates.load(cache)
    updates = record_updates(Recording.load(path), rate_hz)
    updates.save(cache)
    return updates


@dataclass(frozen=True)
class LatchOutcome:
    """The first latch of one throw (NaN fields: no latch before the ball reached the catching plane)."""

    latched: bool
    error_m: float
    time_left_s: float
    delay_after_view_s: float


def first_latch(updates: ThrowUpdates, config: NetTargetConfig) -> LatchOutcome:
    """Feed the updates before the crossing to a fresh selector as the runner does; score its first latch."""
    selector = NetTargetSelector(updates.net_center_b, config)
    for index in np.flatnonzero(updates.t_us < updates.crossing_t_us):
        point, time_to_impact = updates.impact_point_b[index], updates.time_to_impact_s[index]
        t_us = int(updates.t_us[index])
        selector.observe(t_us, None if np.isnan(point).any() else point, None if np.isnan(time_to_impact) else float(time_to_impact),
                         int(updates.num_detections[index]), updates.T_world_base[index])
        if selector.latched:
            point_b = to_frame(updates.T_world_base[index], selector.latched_world)
            delay = (t_us - updates.first_view_t_us) * 1e-6 if updates.first_view_t_us >= 0 else np.nan
            return LatchOutcome(True, float(np.linalg.norm(point_b - updates.truth_point_b[index])),
                                (int(updates.truth_impact_t_us[index]) - t_us) * 1e-6, delay)
    return LatchOutcome(False, np.nan, np.nan, np.nan)


def usable_ceiling(updates: ThrowUpdates, min_time_left_s: float, net_radius_m: float = NET_RADIUS) -> bool:
    """Could any latch rule have been usable: an estimate within the radius with ``min_time_left_s`` to go?"""
    time_left_s = (updates.truth_impact_t_us - updates.t_us) * 1e-6
    errors = np.linalg.norm(updates.impact_point_b - updates.truth_point_b, axis=1)  # NaN where none
    return bool(np.any((time_left_s >= min_time_left_s) & (updates.t_us < updates.crossing_t_us) & (errors < net_radius_m)))


def ceiling_by_bin(throws: list[ThrowUpdates], edges: tuple[float, ...], min_time_left_s: float) -> dict[str, float]:
    """Share of each bin's throws (and of all binned ones) that any latch rule could have made usable."""
    reachable = [[usable_ceiling(updates, min_time_left_s) for updates in group] for group in by_speed_bin(throws, edges)]
    groups = {**dict(zip(speed_bin_labels(edges), reachable)), "all": [r for group in reachable for r in group]}
    return {label: float(np.mean(group)) if group else float("nan") for label, group in groups.items()}


def _median(values: list[float]) -> float:
    return float(np.median(values)) if values else float("nan")


def summarise(outcomes: list[LatchOutcome], min_time_left_s: float, net_radius_m: float = NET_RADIUS) -> dict:
    """Shares and medians of one group of throws (medians over the latched throws)."""
    latched = [o for o in outcomes if o.latched]
    within = [o for o in latched if o.error_m < net_radius_m]
    count = max(len(outcomes), 1)
    return {
        "throws": len(outcomes),
        "latched": len(latched) / count,
        "within": len(within) / count,
        "usable": sum(o.time_left_s >= min_time_left_s for o in within) / count,
        "median_error_m": _median([o.error_m for o in latched]),
        "median_time_left_s": _median([o.time_left_s for o in latched]),
        "median_delay_s": _median([o.delay_after_view_s for o in latched if np.isfinite(o.delay_after_view_s)]),
    }


def speed_bin_labels(edges: tuple[float, ...]) -> list[str]:
    return [f"<{upper:g}" for upper in edges[1:]]


def speed_bin(speed: float, edges: tuple[float, ...]) -> int | None:
    """Index of the bin [edges[i], edges[i + 1]) holding ``speed``; None outside all bins."""
    index = int(np.searchsorted(edges, speed, side="right")) - 1
    return index if 0 <= index < len(edges) - 1 else None


def by_speed_bin(throws: list[ThrowUpdates], edges: tuple[float, ...]) -> list[list[ThrowUpdates]]:
    """The throws of each speed bin, in order (throws outside all bins are left out)."""
    groups: list[list[ThrowUpdates]] = [[] for _ in edges[1:]]
    for updates in throws:
        index = speed_bin(updates.speed, edges)
        if index is not None:
            groups[index].append(updates)
    return groups


def evaluate(throws: list[ThrowUpdates], config: NetTargetConfig, edges: tuple[float, ...], min_time_left_s: float) -> dict:
    """Summary per speed bin and over all binned throws for one config."""
    groups = [[first_latch(updates, config) for updates in group] for group in by_speed_bin(throws, edges)]
    bins = {label: summarise(group, min_time_left_s) for label, group in zip(speed_bin_labels(edges), groups)}
    return {"bins": bins, "all": summarise([o for group in groups for o in group], min_time_left_s)}


def config_grid(args: argparse.Namespace) -> list[NetTargetConfig]:
    """Every combination of the swept NetTargetConfig fields (the other fields keep their defaults)."""
    swept = {"latch_after_stable_updates": args.stable_updates, "stability_tolerance_m": args.tolerance_m,
             "commit_time_to_impact_s": args.commit_s, "stable_latch_within_s": args.stable_within_s}
    configs = [NetTargetConfig(**dict(zip(swept, values))) for values in itertools.product(*swept.values())]
    for config in configs:
        try:
            NetTargetSelector(np.zeros(3), config)  # its own checks, before any replay
        except ValueError as err:
            raise SystemExit(f"bad grid value: {err}") from None
    return configs


def config_label(config: NetTargetConfig) -> str:
    default = NetTargetConfig()
    changed = {f.name: getattr(config, f.name) for f in fields(config) if getattr(config, f.name) != getattr(default, f.name)}
    return ", ".join(f"{name}={value}" for name, value in changed.items()) or "defaults"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, nargs="+", required=True, help="folders of recorded throws (*.npz)")
    parser.add_argument("--cache", type=Path, default=Path("outputs/latch_cache"), help="per-throw update cache (one npz per throw and rate)")
    parser.add_argument("--rate-hz", type=float, default=100.0, help="frontend update rate (paper: 100 Hz)")
    parser.add_argument("--limit", type=int, default=None, help="use only the first N throws of each folder")
    parser.add_argument("--min-time-left", type=float, default=0.25, help="s a policy needs to move the net (the 'usable' column)")
    parser.add_argument("--speed-edges", type=float, nargs="+", default=list(SPEED_EDGES), help="speed bin edges, m/s")
    sweep = parser.add_argument_group("grid (every combination; one value each: a single config)")
    sweep.add_argument("--stable-updates", type=int, nargs="+", default=[NetTargetConfig.latch_after_stable_updates],
                       help="latch_after_stable_updates: settled updates in a row")
    sweep.add_argument("--tolerance-m", type=float, nargs="+", default=[NetTargetConfig.stability_tolerance_m],
                       help="stability_tolerance_m: how far a settled median may move per new detection")
    sweep.add_argument("--commit-s", type=float, nargs="+", default=[NetTargetConfig.commit_time_to_impact_s],
                       help="commit_time_to_impact_s: latch unsettled once the impact is this near")
    sweep.add_argument("--stable-within-s", type=parse_optional_seconds, nargs="+", default=[NetTargetConfig.stable_latch_within_s],
                       help="stable_latch_within_s: a settled median latches only this near the impact ('none': any time)")
    parser.add_argument("--top", type=int, default=10, help="print the per-bin table of the best N configs (by usable share, then time left, then within the net radius)")
    parser.add_argument("--json", type=Path, default=None, help="write every config's summary here")
    args = parser.parse_args(argv)
    if len(args.speed_edges) < 2 or np.any(np.diff(args.speed_edges) <= 0):
        parser.error(f"--speed-edges must be at least 2 increasing values, got {args.speed_edges}")
    if args.limit is not None and args.limit < 1:
        parser.error("--limit must be at least 1")
    if args.rate_hz <= 0 or args.min_time_left < 0:
        parser.error("--rate-hz must be positive and --min-time-left non-negative")
    return args


def load_throws(folders: list[Path], cache_root: Path, rate_hz: float, limit: int | None) -> list[ThrowUpdates]:
    paths = []
    for folder in folders:
        found = sorted(folder.glob("*.npz"))
        if not found:
            raise SystemExit(f"no .npz recordings in {folder}")
        paths += [(folder, path) for path in found[:limit]]
    return [cached_updates(path, cache_root / folder.name, rate_hz) for folder, path in tqdm(paths, desc="throws", unit="throw")]


def print_table(label: str, result: dict) -> None:
    print(f"\n{label}")
    print(f"{'speed':>6} {'n':>4} {'latched':>8} {'<0.15 m':>8} {'usable':>7} {'med err m':>9} {'left s':>7} {'delay s':>8}")
    for name, row in [*result["bins"].items(), ("all", result["all"])]:
        print(f"{name:>6} {row['throws']:>4} {row['latched']:>8.0%} {row['within']:>8.0%} {row['usable']:>7.0%} "
              f"{row['median_error_m']:>9.3f} {row['median_time_left_s']:>7.3f} {row['median_delay_s']:>8.3f}")


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    edges = tuple(args.speed_edges)
    configs = config_grid(args)
    throws = load_throws(args.data, args.cache, args.rate_hz, args.limit)
    started = time.perf_counter()
    results = [(config, evaluate(throws, config, edges, args.min_time_left)) for config in tqdm(configs, desc="configs", unit="config")]
    print(f"{len(configs)} configs on {len(throws)} throws in {time.perf_counter() - started:.1f} s")
    ceiling = ceiling_by_bin(throws, edges, args.min_time_left)
    print(f"usable ceiling (any estimate within {NET_RADIUS} m with >= {args.min_time_left} s left): "
          + ", ".join(f"{label} {share:.0%}" for label, share in ceiling.items()))
    # Ties on the usable share go to more time left: the policy's net error shrinks with every extra 0.1 s.
    ranked = sorted(results, key=lambda item: (-item[1]["all"]["usable"], -item[1]["all"]["median_time_left_s"], -item[1]["all"]["within"]))
    print(f"\n{'usable':>7} {'<0.15 m':>8} {'latched':>8} {'left s':>7}  config (all bins, best first)")
    for config, result in ranked:
        row = result["all"]
        print(f"{row['usable']:>7.1%} {row['within']:>8.1%} {row['latched']:>8.1%} {row['median_time_left_s']:>7.3f}  {config_label(config)}")
    for config, result in ranked[:args.top]:
        print_table(config_label(config), result)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        payload = {"data": [str(d) for d in args.data], "rate_hz": args.rate_hz, "min_time_left_s": args.min_time_left,
                   "speed_edges": edges, "throws": len(throws), "usable_ceiling": ceiling, "configs": [{"config": asdict(c), **r} for c, r in results]}
        args.json.write_text(json.dumps(payload, indent=1))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
