"""The shipped net agrees with the drive model: small-signal stiffness, damping, saturation, accuracy."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from actuator_net import evaluate
from actuator_net.artifact import DEFAULT_WEIGHTS, FORMAT_VERSION, load_net
from actuator_net.datagen import DataGenConfig, generate_logs
from actuator_net.drive_model import DriveParams, steady_state_torque

DRIVE = DriveParams()
LOG_DT = 0.005


@pytest.fixture(scope="module")
def shipped():
    return load_net(DEFAULT_WEIGHTS)


def _held_input_torque(shipped, pos_error, velocity) -> np.ndarray:
    """Net torque when error and velocity have been constant over the whole history."""
    model, spec, _ = shipped
    offsets = len(spec.history_offsets_s)
    inputs = np.concatenate([np.repeat(np.atleast_1d(pos_error)[:, None], offsets, axis=1),
                             np.repeat(np.atleast_1d(velocity)[:, None], offsets, axis=1)], axis=1)
    with torch.no_grad():
        return model(torch.tensor(inputs, dtype=torch.float32)).numpy()


def _model_torque(pos_error, velocity) -> np.ndarray:
    return steady_state_torque(DRIVE, np.asarray(pos_error, float), np.asarray(velocity, float), command_age=LOG_DT)


def test_json_describes_the_inputs(shipped):
    _, spec, meta = shipped
    assert meta["format_version"] == FORMAT_VERSION
    assert spec.architecture == "mlp" and spec.hidden_sizes == (32, 32) and spec.activation == "softsign"
    assert spec.history_offsets_s == (0.0, 0.0075, 0.015) and spec.sample_dt_s == LOG_DT


def test_small_signal_stiffness(shipped):
    errors = np.linspace(-0.1, 0.1, 21)
    net_slope = np.polyfit(errors, _held_input_torque(shipped, errors, 0 * errors), 1)[0]
    model_slope = np.polyfit(errors, _model_torque(errors, 0 * errors), 1)[0]
    assert model_slope == pytest.approx(85.0)
    assert net_slope == pytest.approx(model_slope, rel=0.1)


def test_small_signal_damping(shipped):
    speeds = np.linspace(-1.0, 1.0, 21)
    net_slope = np.polyfit(speeds, _held_input_torque(shipped, 0 * speeds, speeds), 1)[0]
    model_slope = np.polyfit(speeds, _model_torque(0 * speeds, speeds), 1)[0]
    assert model_slope == pytest.approx(-(5.0 + 85.0 * LOG_DT))
    assert net_slope == pytest.approx(model_slope, rel=0.2)


def test_saturation_at_the_current_limit(shipped):
    errors = np.array([-2.0, -1.5, -1.2, 1.2, 1.5, 2.0])
    np.testing.assert_allclose(_held_input_torque(shipped, errors, 0 * errors), _model_torque(errors, 0 * errors), atol=3.0)
    np.testing.assert_allclose(_model_torque(errors, 0 * errors), [-80, -80, -80, 80, 80, 80])


def test_torque_drops_along_the_speed_torque_line(shipped):
    # Driving at 4 rad/s: the line allows 120 (1 - 4/7.5) = 56 N m minus friction, not 80.
    errors, speeds = np.array([1.5, -1.5]), np.array([4.0, -4.0])
    net = _held_input_torque(shipped, errors, speeds)
    np.testing.assert_allclose(net, _model_torque(errors, speeds), atol=10.0)
    assert np.all(np.abs(net) < 70.0)


def test_held_out_rmse_below_goal(shipped):
    model, spec, _ = shipped
    logs = generate_logs(DataGenConfig(runs_per_excitation=1, duration_s=4.0, seed=11))
    metrics, _ = evaluate.evaluate_logs(model, spec, logs)
    assert metrics["all"]["rmse_nm"] < 2.4


def test_evaluate_cli_prints_rmse_and_writes_plot(tmp_path, capsys):
    plot = tmp_path / "eval.png"
    evaluate.main(["--runs-per-excitation", "1", "--duration", "2", "--seed", "12", "--plot", str(plot)])
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1].startswith("rmse_nm: ") and float(lines[-1].split()[1]) < 2.4
    assert plot.stat().st_size > 10_000


def test_evaluate_refuses_the_training_seed():
    with pytest.raises(SystemExit):
        evaluate.main(["--seed", "0", "--runs-per-excitation", "1", "--duration", "1"])
