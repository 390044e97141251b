"""ship_policy.py packages a run: checkpoint, self-contained ONNX + metadata, metrics and curve."""

from __future__ import annotations

import json

from tests.scripts.conftest import load_script


def test_ship_policy_writes_every_artefact(trained_root, tmp_path):
    first = next(d for d in sorted((trained_root / "anymal_c_catch").glob("*")) if d.name.endswith("_first"))
    assert load_script("ship_policy").main(["--log_root", str(trained_root), "--load_run", first.name,
                                            "--device", "cpu", "--eval_envs", "4", "--out", str(tmp_path),
                                            "--eval_task", "anymal_c_catch_agile"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["learning_curve.png", "metrics.json", "model.pt",
                                                         "policy.json", "policy.onnx"]
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["onnx_max_abs_diff"] < 1e-5 and metrics["training_iterations"] == 2
    assert 0.0 <= metrics["fall_rate"] <= 1.0 and metrics["num_samples"] >= 4
    assert metrics["mean_distance_m"] > 0.0
    assert (metrics["task"], metrics["eval_task"]) == ("anymal_c_catch", "anymal_c_catch_agile")
    assert json.loads((tmp_path / "policy.json").read_text())["task"] == "anymal_c_catch"
