"""History offsets of the net inputs, as interpolation weights over past samples.

Hwangbo et al. (2019) feed the position error and velocity at 0, 7.5 and 15 ms. At the 200 Hz
simulation rate 7.5 ms falls between two samples, so each offset becomes a linear interpolation
of its neighbouring samples (7.5 ms = the mean of the samples 5 and 10 ms back). The same weights
build the training inputs from logs and the runtime inputs from the ring buffer, so both agree.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def history_weights(offsets_s: Sequence[float], dt: float) -> np.ndarray:
    """Weights (offsets, lags): input i = sum over lag l of weights[i, l] * signal[t - l]."""
    lags = np.asarray(offsets_s, dtype=float) / dt
    if lags.ndim != 1 or len(lags) == 0 or not np.all(np.isfinite(lags)) or np.any(lags < 0):
        raise ValueError(f"history offsets must be a non-empty list of times >= 0 s, got {list(offsets_s)}")
    buffer_length = int(np.floor(lags.max() + 1e-9)) + 1
    weights = np.zeros((len(lags), buffer_length))
    for row, lag in enumerate(lags):
        below = min(int(np.floor(lag + 1e-9)), buffer_length - 1)
        fraction = lag - below if below + 1 < buffer_length else 0.0
        weights[row, below] += 1.0 - fraction
        if fraction > 1e-9:
            weights[row, below + 1] += fraction
    return weights


def lagged_inputs(signal: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """History inputs (samples - lags + 1, joints, offsets) of a (samples, joints) signal.

    Sample t of the output is log sample t + lags - 1: the first samples lack a full history.
    """
    buffer_length = weights.shape[1]
    samples = signal.shape[0] - buffer_length + 1
    if samples < 1:
        raise ValueError(f"need at least {buffer_length} samples for this history, got {signal.shape[0]}")
    stacked = np.stack([signal[buffer_length - 1 - lag: buffer_length - 1 - lag + samples]
                        for lag in range(buffer_length)])
    return np.einsum("ol,ltj->tjo", weights, stacked)
