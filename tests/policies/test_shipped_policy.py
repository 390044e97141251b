"""The shipped ONNX policy, fed with the env's own observations on the CPU, holds the net on fixed targets."""

from __future__ import annotations

import json

import pytest
import torch

from legged_catch import RESOURCES_DIR
from legged_catch.training.policies import load_onnx_policy
from legged_catch.training.reach import step_response
from legged_catch.training.tracking import evaluate
from tests.policies.conftest import SHIPPED_FILES, assert_checkpoint_and_onnx_agree, reset_seeded
from tests.scripts.conftest import load_script

SHIPPED = RESOURCES_DIR / "policies" / "anymal_c_catch"


def test_shipped_artefacts_are_complete_and_consistent():
    assert SHIPPED_FILES <= {p.name for p in SHIPPED.iterdir()}
    metrics = json.loads((SHIPPED / "metrics.json").read_text())
    assert metrics["onnx_max_abs_diff"] < 1e-5 and metrics["num_samples"] > 1000
    assert metrics["health"]["overflow"] == 0 and metrics["health"]["nonfinite"] == 0
    meta = json.loads((SHIPPED / "policy.json").read_text())
    assert sum(term["size"] for term in meta["observation"]) == 48


def test_shipped_onnx_keeps_net_on_fixed_targets(rough_env, monkeypatch):
    # The training configuration (rough terrain, noise) with targets that never change after the reset.
    env = rough_env
    monkeypatch.setattr(env.cfg.targets, "resample_probability", 0.0)
    monkeypatch.setattr(env.cfg.domain_rand, "push_robots", False)
    policy = load_onnx_policy(SHIPPED / "policy.onnx", env.get_observations()["policy"].shape[1])
    tracked = _mean_distance(env, policy)
    standing = _mean_distance(env, lambda obs: torch.zeros(obs.shape[0], env.num_actions))
    print(f"mean net-to-target distance over 4 s: policy {tracked:.3f} m, nominal stance {standing:.3f} m")
    assert tracked < 0.10
    assert standing > 3 * tracked  # the targets are far enough that holding still does not pass


def _mean_distance(env, policy) -> float:
    """Mean over 8 worlds and 4 s (from the reset, so the approach counts) of the net-to-target distance."""
    reset_seeded(env)
    result = evaluate(env, policy, delay_s=1.0, seconds=4.0)
    assert result["fall_rate"] == 0.0
    assert set(result["reach_mean_distance_m"]) == {"0.25", "0.5"}
    trace = result["mean_distance_trace_m"]
    return sum(trace) / len(trace)


def test_shipped_checkpoint_and_onnx_agree(rough_env):
    assert_checkpoint_and_onnx_agree(rough_env, "anymal_c_catch", SHIPPED)


def test_evaluate_tracking_script_on_the_shipped_onnx(tmp_path, capsys):
    out = tmp_path / "tracking.json"
    assert load_script("evaluate_tracking").main(["--onnx", str(SHIPPED / "policy.onnx"), "--num_envs", "4",
                                                  "--seconds", "1.5", "--device", "cpu", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    # At most one sample per world, 1 s after the reset (none where the target is resampled at that step).
    assert result["num_envs"] == 4 and 0 < result["num_samples"] <= 4
    assert set(result["reach_mean_distance_m"]) == {"0.25", "0.5"}
    printed = capsys.readouterr().out
    assert "at 0.25 s [m]" in printed and "falls by body that touched the ground" in printed
    assert set(result["falls_by_body"]) == {"base", "LF_THIGH", "LH_THIGH", "RF_THIGH", "RH_THIGH"}


def test_shipped_onnx_gets_the_net_to_a_sideways_jump_within_half_a_second(rough_env, monkeypatch):
    # scripts/evaluate_reach.py on 120 CPU worlds: a 0.3 m jump is inside the net's radius after 0.13 s.
    monkeypatch.setattr(rough_env.cfg.domain_rand, "push_robots", False)
    policy = load_onnx_policy(SHIPPED / "policy.onnx", rough_env.get_observations()["policy"].shape[1])
    reset_seeded(rough_env)
    result = step_response(rough_env, policy, [(0.0, 0.3, 0.0), (0.0, -0.3, 0.0)], settle_s=0.5, hold_s=1.0)
    for row in result["offsets"]:
        assert row["worlds"] >= 3
        assert row["within_radius_share"]["0.5"] >= 0.75 and row["mean_distance_m"]["1"] < 0.10


def test_evaluate_reach_script_on_the_shipped_onnx(tmp_path, capsys):
    out = tmp_path / "reach.json"
    script = load_script("evaluate_reach")
    assert script.main(["--onnx", str(SHIPPED / "policy.onnx"), "--num_envs", "4", "--lateral", "0.2",
                        "--settle", "0.2", "--device", "cpu", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert [row["offset_b_m"] for row in result["offsets"]] == [[0.0, 0.2, 0.0], [0.0, -0.2, 0.0]]
    assert all(row["worlds"] + result["dropped_worlds"] >= 2 for row in result["offsets"])
    printed = capsys.readouterr().out
    assert "in@0.4s" in printed and "median t" in printed
    with pytest.raises(SystemExit):
        script.main(["--num_envs", "1", "--lateral", "0.2", "--device", "cpu"])  # 2 offsets, 1 world
    assert "fewer than the 2 offsets" in capsys.readouterr().err
