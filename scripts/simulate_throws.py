#!/usr/bin/env python3
"""Write a data set of simulated throws (one eventsim npz per throw) from a seed.

Example: PYTHONPATH=$PWD python scripts/simulate_throws.py --out outputs/throws --count 4 --seed 0
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

from tqdm import tqdm

from legged_catch.eventsim.simulator import SimulationConfig, simulate_throw


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("outputs/throws"), help="folder for the npz files")
    parser.add_argument("--count", type=int, default=2, help="number of throws")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first throw (throw i uses seed + i)")
    parser.add_argument("--speed", type=float, nargs=2, default=None, metavar=("MIN", "MAX"), help="release speed range, m/s (default 5 15)")
    parser.add_argument("--deviation-max", type=float, default=None, help="largest aim offset from the net centre, m (default 0.6)")
    return parser.parse_args()


def main() -> None:
    args = parse_args()
    if args.count < 1:
        raise SystemExit("--count must be at least 1")
    config = SimulationConfig()
    throw = config.throw
    if args.speed is not None:
        throw = replace(throw, speed_range=tuple(args.speed))
    if args.deviation_max is not None:
        throw = replace(throw, deviation_max=args.deviation_max)
    config = replace(config, throw=throw)
    rows = []
    for seed in tqdm(range(args.seed, args.seed + args.count), desc="throws", unit="throw"):
        tic = time.process_time()
        recording, stats = simulate_throw(config, seed)
        cpu = time.process_time() - tic
        path = recording.save(args.out / f"throw_{seed:06d}.npz")
        rows.append(
            {
                "file": path.name,
                "seed": seed,
                "speed_m_s": float(recording.speed),
                "deviation_m": recording.crossing_deviation,
                "duration_s": recording.duration_s,
                "events": int(stats.event_count),
                "full_frames": stats.full_frames,
                "ball_samples": stats.ball_samples,
                "cpu_s": cpu,
            }
        )
    (args.out / "index.json").write_text(json.dumps(rows, indent=1))
    print(f"\n{'seed':>6} {'speed m/s':>9} {'dev m':>6} {'dur s':>6} {'Mev':>6} {'frames':>6} {'cpu s':>6} {'cpu s per sim s':>15}")
    for row in rows:
        print(
            f"{row['seed']:>6} {row['speed_m_s']:>9.2f} {row['deviation_m']:>6.2f} {row['duration_s']:>6.3f} {row['events'] / 1e6:>6.2f}"
            f" {row['full_frames']:>6} {row['cpu_s']:>6.1f} {row['cpu_s'] / row['duration_s']:>15.1f}"
        )
    print(f"wrote {len(rows)} throws to {args.out}")


if __name__ == "__main__":
    main()
