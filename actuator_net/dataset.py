"""Logs to net inputs and targets, and net predictions back onto logs.

Every joint of a run is one sample stream. The MLP sees history inputs (history.py); the LSTM
sees the current sample and carries its own memory from a zeroed state, like the runtime after a
reset, so its first ``LSTM_WARMUP_SAMPLES`` predictions are left out of losses and metrics.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from actuator_net.artifact import NetSpec
from actuator_net.history import history_weights, lagged_inputs
from actuator_net.log_format import ActuatorLog

LSTM_WARMUP_SAMPLES = 20  # 0.1 s at 200 Hz: the state forgets the zero start by then


def raw_inputs(log: ActuatorLog, spec: NetSpec) -> np.ndarray:
    """(samples, joints, 2): position error q* - q and velocity, after checking the log rate."""
    log.check_rate(spec.sample_dt_s)
    return np.stack([log.joint_pos_target - log.joint_pos, log.joint_vel], axis=-1)


def mlp_pairs(log: ActuatorLog, spec: NetSpec) -> tuple[np.ndarray, np.ndarray]:
    """Inputs (N, 2 * offsets) in the artifact's order and measured torque (N,) of one log."""
    weights = history_weights(spec.history_offsets_s, spec.sample_dt_s)
    signals = raw_inputs(log, spec)
    inputs = np.concatenate([lagged_inputs(signals[..., k], weights) for k in range(signals.shape[-1])], axis=-1)
    targets = log.joint_torque[weights.shape[1] - 1:]
    return inputs.reshape(-1, inputs.shape[-1]).astype(np.float32), targets.reshape(-1).astype(np.float32)


def predict_log(model: nn.Module, spec: NetSpec, log: ActuatorLog) -> tuple[int, np.ndarray, np.ndarray]:
    """First sample used, and predicted and measured torque (samples used, joints) of one log."""
    with torch.no_grad():
        if spec.architecture == "mlp":
            inputs, targets = mlp_pairs(log, spec)
            predicted = model(torch.from_numpy(inputs)).numpy()
            shape = (-1, log.num_joints)
            return len(log.time) - len(predicted) // log.num_joints, predicted.reshape(shape), targets.reshape(shape)
        inputs = torch.from_numpy(raw_inputs(log, spec).astype(np.float32))
        predicted, _ = model(inputs)
        first = LSTM_WARMUP_SAMPLES
        return first, predicted.numpy()[first:], log.joint_torque[first:]


def torque_metrics(predicted: np.ndarray, measured: np.ndarray) -> dict[str, float]:
    """RMSE, mean absolute and worst error in N m, and the RMSE relative to the torque range."""
    error = predicted - measured
    rmse = float(np.sqrt(np.mean(error**2)))
    span = float(measured.max() - measured.min())
    return {"rmse_nm": rmse, "mae_nm": float(np.mean(np.abs(error))), "max_error_nm": float(np.abs(error).max()),
            "rmse_of_range": rmse / span if span > 0 else float("nan")}
