"""Training on a small generated set learns; the split is by run; the LSTM option trains too."""

from __future__ import annotations

import pytest

from actuator_net.evaluate import evaluate_logs
from actuator_net.train import TrainConfig, split_by_run, train


def test_mlp_training_lowers_validation_loss(small_training):
    assert small_training.val_rmse[-1] < 0.7 * small_training.val_rmse[0]
    assert small_training.train_rmse[-1] < 0.7 * small_training.train_rmse[0]


def test_split_is_by_whole_runs(small_logs, small_training):
    assert set(small_training.train_runs).isdisjoint(small_training.val_runs)
    assert sorted(small_training.train_runs + small_training.val_runs) == sorted(log.name for log in small_logs)
    with pytest.raises(ValueError, match="at least 2 runs"):
        split_by_run(small_logs[:1], 0.2, 0)


def test_scales_come_from_the_training_runs(small_training):
    spec = small_training.spec
    assert spec.architecture == "mlp" and spec.history_offsets_s == (0.0, 0.0075, 0.015)
    assert all(scale > 0 for scale in spec.input_scale) and spec.output_scale_nm > 1.0


def test_lstm_option_lowers_validation_loss(small_logs):
    result = train(TrainConfig(architecture="lstm", hidden_sizes=(8, 8), epochs=4, batch_size=4,
                               lstm_chunk_samples=100, learning_rate=2e-2, seed=0), small_logs, progress=False)
    assert result.val_rmse[-1] < 0.75 * result.val_rmse[0]
    metrics, traces = evaluate_logs(result.model, result.spec, small_logs[:2])
    assert metrics["all"]["rmse_nm"] > 0 and len(traces) == 2
