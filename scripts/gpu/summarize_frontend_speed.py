#!/usr/bin/env python3
"""The frontend_speed.sh runs against the speed goals of issue 21: per run the median CPU ms per 5 ms update at
about 2 Mev/s and at about 24 Mev/s with its real-time factor, then how many runs meet each goal.

    python scripts/gpu/summarize_frontend_speed.py outputs/frontend_speed/run_*.json

Goals: a median of at most 2 ms at 2 Mev/s; a real-time factor of at least 1 at 24 Mev/s.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

GOAL_MEDIAN_MS = 2.0  # at 2 Mev/s
GOAL_REAL_TIME_FACTOR = 1.0  # at 24 Mev/s


def row_near(rows: list[dict], rate_mev_s: float) -> dict:
    """The row whose simulated rate is nearest ``rate_mev_s`` (the streams land within a few % of the asked rate)."""
    return min(rows, key=lambda row: abs(row["rate_mev_s"] - rate_mev_s))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path, help="benchmark_frontend.py --rates 2 24 --json outputs, one per run")
    args = parser.parse_args(argv)
    slow, fast = [], []
    print("| run | 2 Mev/s median ms | 24 Mev/s median ms | 24 Mev/s real-time factor |")
    print("|---|---:|---:|---:|")
    for path in args.runs:
        try:
            rows = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as error:
            raise SystemExit(f"{path}: not a benchmark_frontend.py --json output ({error})")
        if not (isinstance(rows, list) and rows and all(isinstance(row, dict) and {"rate_mev_s", "cpu_median_ms", "real_time_factor"} <= row.keys() for row in rows)):
            raise SystemExit(f"{path}: not a benchmark_frontend.py --json output (no rows with a rate, a median and a real-time factor)")
        slow.append(row_near(rows, 2.0))
        fast.append(row_near(rows, 24.0))
        print(f"| {path.stem} | {slow[-1]['cpu_median_ms']:.2f} | {fast[-1]['cpu_median_ms']:.2f} | {fast[-1]['real_time_factor']:.2f} |")
    met_slow = sum(row["cpu_median_ms"] <= GOAL_MEDIAN_MS for row in slow)
    met_fast = sum(row["real_time_factor"] >= GOAL_REAL_TIME_FACTOR for row in fast)
    print(f"2 Mev/s: median of the runs {statistics.median(r['cpu_median_ms'] for r in slow):.2f} ms, "
          f"at most {GOAL_MEDIAN_MS:g} ms in {met_slow} of {len(slow)} runs")
    print(f"24 Mev/s: median real-time factor {statistics.median(r['real_time_factor'] for r in fast):.2f}, "
          f"at least {GOAL_REAL_TIME_FACTOR:g} in {met_fast} of {len(fast)} runs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
