"""Figures of a trained net: predicted vs measured torque over time, and the loss curve."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend first: no display on training machines)
import numpy as np  # noqa: E402


@dataclass(frozen=True)
class PredictionTrace:
    """One joint of one run: what the net predicted and what the sensor measured."""

    name: str
    time: np.ndarray
    predicted: np.ndarray
    measured: np.ndarray


def plot_predictions(traces: Sequence[PredictionTrace], path: str | Path, window_s: float = 4.0) -> Path:
    """Predicted-vs-measured torque, one panel per trace (first ``window_s`` seconds), plus a scatter."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure, axes = plt.subplots(len(traces) + 1, 1, figsize=(10, 2.2 * (len(traces) + 1)), squeeze=False)
    for axis, trace in zip(axes[:-1, 0], traces):
        shown = trace.time - trace.time[0] <= window_s
        axis.plot(trace.time[shown], trace.measured[shown], label="measured", linewidth=1.2)
        axis.plot(trace.time[shown], trace.predicted[shown], label="net", linewidth=1.0, linestyle="--")
        rmse = np.sqrt(np.mean((trace.predicted - trace.measured) ** 2))
        axis.set_title(f"{trace.name}  (rmse {rmse:.2f} N m)", fontsize=9)
        axis.set_ylabel("torque [N m]")
    axes[0, 0].legend(loc="upper right", fontsize=8)
    axes[-2, 0].set_xlabel("time [s]")
    scatter = axes[-1, 0]
    measured = np.concatenate([t.measured for t in traces])
    predicted = np.concatenate([t.predicted for t in traces])
    scatter.scatter(measured, predicted, s=1, alpha=0.3)
    limits = [measured.min(), measured.max()]
    scatter.plot(limits, limits, color="black", linewidth=0.8)
    scatter.set_xlabel("measured torque [N m]")
    scatter.set_ylabel("predicted [N m]")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def plot_loss_curve(train_rmse: Sequence[float], val_rmse: Sequence[float], path: str | Path) -> Path:
    """Train and validation RMSE per epoch (epoch 0 is the untrained net)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure, axis = plt.subplots(figsize=(6, 3.5))
    axis.semilogy(train_rmse, label="train")
    axis.semilogy(val_rmse, label="validation")
    axis.set_xlabel("epoch")
    axis.set_ylabel("torque rmse [N m]")
    axis.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path
