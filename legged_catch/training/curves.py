"""Learning curves of a run, read from its TensorBoard events and drawn as a PNG."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator  # noqa: E402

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
