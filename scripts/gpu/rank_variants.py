#!/usr/bin/env python3
"""Rank sweep variants by their reach: mean over the JSONs' offsets of the median time to the net's radius.

    python scripts/gpu/rank_variants.py outputs/reach_*.json      # prints a table, then the best variant's name

A variant whose median never got there within the hold counts hold + 1 s for that offset; worlds that fell
count against it in the tie-break. The name is the file name after "reach_".
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def score(result: dict) -> float:
    """Mean median time to the radius over the offsets (s); a never-reached offset counts hold + 1 s."""
    never = result["hold_s"] + 1.0
    times = [row["median_time_to_radius_s"] for row in result["offsets"]]
    return sum(never if t is None else t for t in times) / len(times)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("reach_json", nargs="+", type=Path, help="evaluate_reach.py --json outputs, one per variant")
    args = p.parse_args(argv)
    rows = []
    for path in args.reach_json:
        try:
            result = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as err:
            print(f"rank_variants: skipping {path}: {err}", file=sys.stderr)
            continue
        rows.append((score(result), result["dropped_worlds"], path.stem.removeprefix("reach_")))
    if not rows:
        print("rank_variants: no readable reach results", file=sys.stderr)
        return 1
    rows.sort()
    print(f"{'variant':>12} {'mean median t [s]':>18} {'fell':>5}")
    for t, fell, name in rows:
        print(f"{name:>12} {t:>18.3f} {fell:>5}")
    print(rows[0][2])
    return 0


if __name__ == "__main__":
    sys.exit(main())
