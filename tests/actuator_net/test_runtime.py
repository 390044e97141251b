"""The env-side runtime: batched CPU inference, reset per world, and clear errors on bad files."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import torch

from actuator_net.artifact import DEFAULT_WEIGHTS, ActuatorNetFileError, NetSpec, json_path, load_net, save_net
from actuator_net.dataset import predict_log
from actuator_net.log_format import SIGNALS, ActuatorLog
from legged_catch.actuators import make_actuator
from legged_catch.actuators.net import NetActuator


def _as_tensors(logs, num_joints):
    """Stack single-joint logs into (samples, envs, joints) tensors of target, position, velocity."""
    def stack(field):
        values = np.stack([getattr(log, field)[:, 0] for log in logs], axis=1)
        return torch.tensor(values.reshape(len(values), -1, num_joints), dtype=torch.float32)
    return stack("joint_pos_target"), stack("joint_pos"), stack("joint_vel")


def _first_samples(log, count=150):
    return ActuatorLog(log.name, log.time[:count], *(getattr(log, field)[:count] for field in SIGNALS))


def _run(actuator, targets, positions, velocities):
    return torch.stack([actuator.compute(t, p, v) for t, p, v in zip(targets, positions, velocities)])


def _copy_weights(tmp_path, source=DEFAULT_WEIGHTS, name="net.pt"):
    weights = tmp_path / name
    shutil.copy(source, weights)
    shutil.copy(json_path(source), json_path(weights))
    return weights


@pytest.mark.parametrize("architecture", ["mlp", "lstm"])
def test_batched_runtime_matches_offline_prediction(tmp_path, small_logs, architecture):
    if architecture == "mlp":
        weights = DEFAULT_WEIGHTS
    else:
        spec = NetSpec(architecture="lstm", hidden_sizes=(8, 8), history_offsets_s=(0.0,), input_scale=(0.2, 2.0))
        torch.manual_seed(0)
        weights = tmp_path / "lstm.pt"
        save_net(spec.build_model(), spec, weights)
    logs = [_first_samples(log) for log in small_logs[:6]]
    actuator = make_actuator("net", num_envs=3, num_joints=2, device="cpu", weights=weights)
    torques = _run(actuator, *_as_tensors(logs, num_joints=2)).reshape(-1, 6).numpy()
    model, spec, _ = load_net(weights)
    for column, log in enumerate(logs):
        first, predicted, _ = predict_log(model, spec, log)
        np.testing.assert_allclose(torques[first:, column], predicted[:, 0], atol=1e-3)


@pytest.mark.parametrize("architecture", ["mlp", "lstm"])
def test_reset_forgets_only_the_given_worlds(tmp_path, architecture):
    weights = DEFAULT_WEIGHTS
    if architecture == "lstm":
        spec = NetSpec(architecture="lstm", hidden_sizes=(8, 8), history_offsets_s=(0.0,))
        weights = tmp_path / "lstm.pt"
        save_net(spec.build_model(), spec, weights)
    generator = torch.Generator().manual_seed(0)
    history = [torch.randn(3, 4, 12, generator=generator) * 0.3 for _ in range(5)]
    kept, reset, fresh = (NetActuator(4, 12, "cpu", weights=weights) for _ in range(3))
    for inputs in history:
        kept.compute(*inputs)
        reset.compute(*inputs)
    reset.reset(torch.tensor([1, 3]))
    probe = torch.randn(3, 4, 12, generator=generator) * 0.3
    after_reset, continued, from_zero = reset.compute(*probe), kept.compute(*probe), fresh.compute(*probe)
    torch.testing.assert_close(after_reset[[1, 3]], from_zero[[1, 3]])
    torch.testing.assert_close(after_reset[[0, 2]], continued[[0, 2]])
    assert not torch.allclose(continued[[1, 3]], from_zero[[1, 3]])
    kept.reset(torch.tensor([False, True, False, True]))  # a boolean mask works like the indices
    torch.testing.assert_close(kept.compute(*probe)[[1, 3]], from_zero[[1, 3]])


def test_output_shape_dtype_and_no_grad():
    actuator = NetActuator(8, 12, "cpu")
    target = torch.zeros(8, 12, dtype=torch.float64, requires_grad=True)
    torque = actuator.compute(target, torch.zeros(8, 12), torch.zeros(8, 12))
    assert torque.shape == (8, 12) and torque.dtype == torch.float32 and not torque.requires_grad
    torque.clamp_(-80, 80)  # a normal tensor: the env may modify it in place


def test_wrong_input_shape_or_device_is_named():
    actuator = NetActuator(4, 12, "cpu")
    with pytest.raises(ValueError, match=r"qd must have shape \(4, 12\)"):
        actuator.compute(torch.zeros(4, 12), torch.zeros(4, 12), torch.zeros(4, 11))
    with pytest.raises(ValueError, match="q is on meta but the actuator net runs on cpu"):
        actuator.compute(torch.zeros(4, 12), torch.zeros(4, 12, device="meta"), torch.zeros(4, 12))


def test_missing_files(tmp_path):
    with pytest.raises(ActuatorNetFileError, match="does not exist"):
        NetActuator(1, 1, "cpu", weights=tmp_path / "absent.pt")
    weights = _copy_weights(tmp_path)
    json_path(weights).unlink()
    with pytest.raises(ActuatorNetFileError, match="net.json does not exist"):
        NetActuator(1, 1, "cpu", weights=weights)


def test_corrupt_weights(tmp_path):
    weights = _copy_weights(tmp_path)
    data = bytearray(weights.read_bytes())
    data[len(data) // 2] ^= 0xFF
    weights.write_bytes(bytes(data))
    with pytest.raises(ActuatorNetFileError, match="SHA-256 differs"):
        NetActuator(1, 1, "cpu", weights=weights)


def test_corrupt_or_foreign_json(tmp_path):
    weights = _copy_weights(tmp_path)
    json_path(weights).write_text("{not json")
    with pytest.raises(ActuatorNetFileError, match="not valid JSON"):
        NetActuator(1, 1, "cpu", weights=weights)
    meta = json.loads(json_path(DEFAULT_WEIGHTS).read_text())
    json_path(weights).write_text(json.dumps({**meta, "format_version": 99}))
    with pytest.raises(ActuatorNetFileError, match="format_version 99"):
        NetActuator(1, 1, "cpu", weights=weights)


def test_weights_that_do_not_fit_the_json_architecture(tmp_path):
    weights = _copy_weights(tmp_path)
    other = NetSpec(hidden_sizes=(16, 16))
    save_net(other.build_model(), other, tmp_path / "small.pt")
    meta = json.loads(json_path(tmp_path / "small.pt").read_text())
    meta["net"]["hidden_sizes"] = [32, 32]  # JSON claims the shipped architecture, weights are 16-wide
    shutil.copy(tmp_path / "small.pt", weights)
    json_path(weights).write_text(json.dumps(meta))
    with pytest.raises(ActuatorNetFileError, match="do not fit the architecture"):
        NetActuator(1, 1, "cpu", weights=weights)


def test_net_trained_at_another_rate_is_refused():
    with pytest.raises(ActuatorNetFileError, match="trained at dt 0.005"):
        NetActuator(1, 1, "cpu", sim_dt=0.0025)
