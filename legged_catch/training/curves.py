"""Learning curves of a run, read from its TensorBoard events and drawn as a PNG."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator  # noqa: E402

from legged_catch.training.runs import run_lineage  # noqa: E402

PANELS = [("Train/mean_reward", "mean episode reward"), ("Episode_Reward/tracking", "tracking reward / s (max 4)"),
          ("Train/mean_episode_length", "mean episode length [steps]"), ("Policy/mean_std", "action std")]


def load_scalars(events: Path) -> dict[str, tuple[list[int], list[float]]]:
    acc = EventAccumulator(str(events), size_guidance={"scalars": 0})
    acc.Reload()
    return {tag: ([e.step for e in acc.Scalars(tag)], [e.value for e in acc.Scalars(tag)])
            for tag in acc.Tags()["scalars"]}


def load_run_scalars(run_dir: Path) -> dict[str, tuple[list[int], list[float]]]:
    """Scalars of a run joined with those of the runs it resumed from, so one curve covers the whole training.

    Iteration-indexed series continue where the earlier run stopped (its points from the resume iteration on
    are dropped); rsl-rl's ``.../time`` series restart at 0 in each run and are shifted by the earlier runs' time.
    """
    merged: dict[str, tuple[list, list]] = {}
    for run in run_lineage(run_dir):
        for events in sorted(Path(run).glob("events.out.tfevents*")):
            for tag, (steps, values) in load_scalars(events).items():
                old_steps, old_values = merged.get(tag, ([], []))
                if tag.endswith("/time"):
                    offset = old_steps[-1] if old_steps else 0
                    steps = [offset + s for s in steps]
                elif steps:
                    keep = [i for i, s in enumerate(old_steps) if s < steps[0]]
                    old_steps, old_values = [old_steps[i] for i in keep], [old_values[i] for i in keep]
                merged[tag] = (old_steps + list(steps), old_values + list(values))
    return merged


def iterations_trained(scalars: dict[str, tuple[list[int], list[float]]]) -> int:
    """Iterations that ``load_run_scalars`` covers: every iteration logs its losses, while the Train/*
    series begin only once an episode has ended (a short fine-tune may end none)."""
    return 1 + int(max((steps[-1] for tag, (steps, _) in scalars.items() if steps and not tag.endswith("/time")),
                       default=-1))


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
