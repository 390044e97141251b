"""ship_policy.py packages a run: checkpoint, self-contained ONNX + metadata, metrics and curve."""

from __future__ import annotations

import json

from legged_catch.training.runs import run_lineage, shipped_origin
from tests.scripts.conftest import load_script


def test_ship_policy_writes_every_artefact(trained_root, tmp_path):
    first = next(d for d in sorted((trained_root / "anymal_c_catch").glob("*")) if d.name.endswith("_first"))
    assert load_script("ship_policy").main(["--log_root", str(trained_root), "--load_run", first.name,
                                            "--device", "cpu", "--eval_envs", "6", "--out", str(tmp_path),
                                            "--eval_task", "anymal_c_catch_flat"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["env_cfg.json", "learning_curve.png", "metrics.json",
                                                         "model.pt", "policy.json", "policy.onnx"]
    assert (tmp_path / "env_cfg.json").read_text() == (first / "env_cfg.json").read_text()  # what --init_from reads
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["onnx_max_abs_diff"] < 1e-5 and metrics["training_iterations"] == 2
    assert 0.0 <= metrics["fall_rate"] <= 1.0 and metrics["num_samples"] >= 6
    assert len(metrics["reach"]["offsets"]) == 6  # the jumps of issue 19, one world each
    assert metrics["mean_distance_m"] > 0.0
    assert (metrics["task"], metrics["eval_task"]) == ("anymal_c_catch", "anymal_c_catch_flat")
    assert json.loads((tmp_path / "policy.json").read_text())["task"] == "anymal_c_catch"


def test_training_record_adds_a_fine_tune_to_the_shipped_policy_it_continues():
    record = load_script("ship_policy").training_record
    scalars = {"Loss/value_function": ([1246, 1247], [0.3, 0.2]), "Train/mean_reward/time": ([30, 61], [5.0, 6.0])}
    origin = {"run": "shipped", "checkpoint": "model_1245.pt", "training_iterations": 1246,
              "training_wall_time_s": 599.0, "mean_distance_m": 0.05}
    tuned = record(scalars, origin)
    assert tuned["training_iterations"] == 1248 and tuned["training_wall_time_s"] == 660.0
    assert tuned["fine_tuned_from"]["training_wall_time_s"] == 599.0 and "mean_distance_m" not in tuned["fine_tuned_from"]
    assert record(scalars, None) == {"training_iterations": 1248, "training_wall_time_s": 61.0}
    # a fine-tune too short to end an episode has no time series: no total is claimed
    assert "training_wall_time_s" not in record({"Loss/value_function": ([1246], [0.3])}, origin)


def test_a_fine_tune_of_a_shipped_folder_knows_its_origin(trained_root, tmp_path):
    first = next(d for d in sorted((trained_root / "anymal_c_catch").glob("*")) if d.name.endswith("_first"))
    ship = load_script("ship_policy").main
    shipped = tmp_path / "shipped"
    assert ship(["--log_root", str(trained_root), "--load_run", first.name, "--device", "cpu",
                 "--eval_envs", "6", "--out", str(shipped)]) == 0
    logs = tmp_path / "logs"
    assert load_script("train").main(["--num_envs", "8", "--max_iterations", "1", "--device", "cpu",
                                      "--log_root", str(logs), "--resume", "--load_run", str(shipped),
                                      "--run_name", "tuned"]) == 0
    tuned = next((logs / "anymal_c_catch").glob("*_tuned"))
    assert run_lineage(tuned) == [shipped.resolve(), tuned]
    assert shipped_origin(tuned)["run"] == first.name
    out = tmp_path / "tuned_ship"
    assert ship(["--log_root", str(logs), "--load_run", tuned.name, "--device", "cpu", "--eval_envs", "6",
                 "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["fine_tuned_from"]["run"] == first.name and metrics["fine_tuned_from"]["training_iterations"] == 2
    assert metrics["training_iterations"] == 3
    assert shipped_origin(first) is None
