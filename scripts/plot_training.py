#!/usr/bin/env python3
"""Learning curve of a training run from its TensorBoard events, as a PNG.

    python scripts/plot_training.py --load_run -1 --out learning_curve.png
    python scripts/plot_training.py --events path/to/events.out.tfevents.* --out curve.png
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from legged_catch.training.curves import load_run_scalars, load_scalars, plot
from legged_catch.training.runs import LOG_ROOT, find_run

def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="anymal_c_catch")
    p.add_argument("--load_run", default="-1")
    p.add_argument("--log_root", default=str(LOG_ROOT))
    p.add_argument("--events", default=None, help="an events file (instead of a run folder)")
    p.add_argument("--out", default="learning_curve.png")
    p.add_argument("--title", default=None)
    args = p.parse_args(argv)
    if args.events:
        events = Path(args.events)
        if not events.is_file():
            print(f"error: events file not found: {events}", file=sys.stderr)
            return 1
        scalars, title = load_scalars(events), events.parent.name
    else:
        run = find_run(args.task, args.load_run, root=Path(args.log_root))
        scalars, title = load_run_scalars(run), run.name  # joined with the runs it was resumed from
        if not scalars:
            print(f"error: no TensorBoard events in {run}", file=sys.stderr)
            return 1
    plot(scalars, Path(args.out), args.title or title)
    print(f"wrote {args.out} ({len(scalars)} scalar series)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
