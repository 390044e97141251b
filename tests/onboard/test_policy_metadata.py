"""The policy.json contract: round trips, clear one-line errors, ONNX graph checks."""

from __future__ import annotations

import json

import numpy as np
import pytest

from legged_catch.onboard.linear_policy import write_linear_policy
from legged_catch.onboard.observation import ObservationBuilder, ObservationError
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.policy_metadata import (
    PAPER_OBSERVATION,
    PolicyMetadata,
    PolicyMetadataError,
    load_metadata,
)


def test_paper_layout_is_48_values_in_paper_order(metadata):
    assert metadata.obs_size == 48
    assert [t.name for t in metadata.observation] == [
        "impact_point_b", "projected_gravity", "base_lin_vel", "base_ang_vel", "dof_pos", "dof_vel", "actions"]
    assert metadata.joint_names[:3] == ("LF_HAA", "LF_HFE", "LF_KFE")
    assert metadata.joint_names[-1] == "RH_KFE"


def test_json_and_embedded_metadata_round_trip(policy_path, metadata):
    assert load_metadata(policy_path.with_suffix(".json")) == metadata
    assert load_metadata(policy_path) == metadata


def test_joint_targets_scale_and_clip(metadata):
    action = np.zeros(12)
    action[1] = 1000.0
    targets = metadata.joint_targets(action)
    assert targets[1] == pytest.approx(metadata.default_joint_pos[1] + 0.5 * metadata.clip_actions)
    assert targets[0] == metadata.default_joint_pos[0]


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.pop("action_scale"), "missing field 'action_scale'"),
    (lambda d: d.update(format_version=2), "format_version 2 is not supported"),
    (lambda d: d["default_joint_pos"].pop(), "default_joint_pos must be a list of 12 numbers"),
    (lambda d: d["observation"][0].update(size="3"), "observation[0].size must be an integer"),
    (lambda d: d["observation"][4].update(offset="zero"), "unknown offset 'zero'"),
    (lambda d: d["observation"].append(dict(d["observation"][0])), "observation term names repeat"),
    (lambda d: d.update(control_dt=float("nan")), "control_dt must be a finite number"),
    (lambda d: d["joint_pos_limits"].update(lower=d["joint_pos_limits"]["upper"]), "lower limit must be below"),
])
def test_malformed_metadata_gives_one_line_error(tmp_path, metadata, mutate, message):
    data = metadata.to_dict()
    mutate(data)
    path = tmp_path / "policy.json"
    path.write_text(json.dumps(data))
    with pytest.raises(PolicyMetadataError) as err:
        load_metadata(path)
    assert message in str(err.value) and "\n" not in str(err.value)
    assert str(path) in str(err.value)


def test_not_json(tmp_path):
    path = tmp_path / "policy.json"
    path.write_text("{not json")
    with pytest.raises(PolicyMetadataError, match="not valid JSON"):
        load_metadata(path)


def test_missing_policy_file(tmp_path):
    with pytest.raises(PolicyMetadataError, match="policy file not found"):
        OnnxPolicy(tmp_path / "nope.onnx")


def test_garbage_onnx_file(tmp_path):
    path = tmp_path / "policy.onnx"
    path.write_bytes(b"definitely not protobuf")
    with pytest.raises(PolicyMetadataError, match="not a loadable ONNX model"):
        OnnxPolicy(path)


def test_wrong_input_size(tmp_path, metadata):
    path = write_linear_policy(tmp_path / "policy.onnx", metadata, obs_size=45)
    with pytest.raises(PolicyMetadataError, match="ONNX input has 45 values but .* sum to 48"):
        OnnxPolicy(path)


def test_missing_metadata(tmp_path, metadata):
    path = write_linear_policy(tmp_path / "policy.onnx", metadata, embed_metadata=False, write_sidecar=False)
    with pytest.raises(PolicyMetadataError, match="ONNX metadata has no 'legged_catch' entry"):
        OnnxPolicy(path)


def test_sidecar_is_used_when_nothing_is_embedded(tmp_path, metadata):
    path = write_linear_policy(tmp_path / "policy.onnx", metadata, embed_metadata=False)
    assert OnnxPolicy(path).metadata == metadata


def test_builder_follows_the_metadata_order_not_fixed_indices():
    reordered = PolicyMetadata(observation=tuple(reversed(PAPER_OBSERVATION)))
    builder = ObservationBuilder(reordered)
    values = {t.name: np.full(t.size, 1.0) for t in reordered.observation}
    values["base_lin_vel"] = np.array([1.0, 2.0, 3.0])
    obs = builder.build(values)
    assert obs.shape == (1, 48) and obs.dtype == np.float32
    np.testing.assert_allclose(obs[0, builder.slice_of("base_lin_vel")], [2.0, 4.0, 6.0])
    assert builder.slice_of("actions") == slice(0, 12)
    dof = obs[0, builder.slice_of("dof_pos")]
    np.testing.assert_allclose(dof, 1.0 - np.asarray(reordered.default_joint_pos), rtol=1e-6)


def test_builder_rejects_missing_wrong_size_and_nan(metadata):
    builder = ObservationBuilder(metadata)
    values = {t.name: np.zeros(t.size) for t in metadata.observation}
    with pytest.raises(ObservationError, match="missing"):
        builder.build({k: v for k, v in values.items() if k != "dof_vel"})
    with pytest.raises(ObservationError, match="'dof_vel' has 11 values"):
        builder.build({**values, "dof_vel": np.zeros(11)})
    with pytest.raises(ObservationError, match="'base_ang_vel' is not finite"):
        builder.build({**values, "base_ang_vel": np.array([0.0, np.nan, 0.0])})


def test_observations_are_clipped(metadata):
    values = {t.name: np.zeros(t.size) for t in metadata.observation}
    values["dof_vel"] = np.full(12, 1e6)
    obs = ObservationBuilder(metadata).build(values)
    assert obs.max() == pytest.approx(metadata.clip_observations)
