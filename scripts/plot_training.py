#!/usr/bin/env python3
"""Learning curve of a training run from its TensorBoard events, as a PNG.

    python scripts/plot_training.py --load_run -1 --out learning_curve.png
    python scripts/plot_training.py --events path/to/events.out.tfevents.* --out curve.png
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator  # noqa: E402

from legged_catch.training.runs import LOG_ROOT, find_run  # noqa: E402

PANELS = [("Train/mean_reward", "mean episode reward"), ("Episode_Reward/tracking", "tracking reward / s (max 4)"),
          ("Train/mean_episode_length", "mean episode length [steps]"), ("Policy/mean_std", "action std")]


def load_scalars(events: Path) -> dict[str, tuple[list[int], list[float]]]:
    acc = EventAccumulator(str(events), size_guidance={"scalars": 0})
    acc.Reload()
    return {tag: ([e.step for e in acc.Scalars(tag)], [e.value for e in acc.Scalars(tag)])
            for tag in acc.Tags()["scalars"]}


def plot(scalars: dict, out: Path, title: str) -> None:
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5))
    for ax, (tag, label) in zip(axes.flat, PANELS):
        if tag in scalars:
            ax.plot(*scalars[tag])
        ax.set_title(label)
        ax.set_xlabel("iteration")
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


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
    else:
        run = find_run(args.task, args.load_run, root=Path(args.log_root))
        found = sorted(run.glob("events.out.tfevents*"))
        if not found:
            print(f"error: no TensorBoard events in {run}", file=sys.stderr)
            return 1
        events = found[-1]
    if not events.is_file():
        print(f"error: events file not found: {events}", file=sys.stderr)
        return 1
    scalars = load_scalars(events)
    plot(scalars, Path(args.out), args.title or events.parent.name)
    print(f"wrote {args.out} ({len(scalars)} scalar series)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
