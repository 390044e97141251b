"""The committed GPU jobs, dry-run on the CPU with a few worlds: sweep.sh trains every variant and hands its
run back under $OUT; finish.sh ranks them by reach, continues the best, ships it with the reach recorded."""

from __future__ import annotations

import json
import os
import subprocess

from legged_catch import ROOT_DIR

VARIANTS = ("base", "envs8k", "eager", "loose")


def test_sweep_then_finish_dry_run_on_the_cpu(tmp_path):
    env = {**os.environ, "OUT": str(tmp_path / "out"), "SWEEP_LOGS": str(tmp_path / "logs")}
    sweep = subprocess.run(["bash", "scripts/gpu/sweep.sh", "5", "4", "cpu", "1"], cwd=ROOT_DIR, env=env,
                           capture_output=True, text=True, timeout=900)
    assert sweep.returncode == 0, sweep.stdout + sweep.stderr
    for name in VARIANTS:
        (run,) = (tmp_path / "out" / "runs" / name).iterdir()
        assert [p.name for p in run.glob("model_*.pt")] == ["model_0.pt"] and (run / "env_cfg.json").is_file()
    cfg = json.loads(next((tmp_path / "out" / "runs" / "eager").iterdir()).joinpath("env_cfg.json").read_text())
    assert cfg["rewards"]["scales"]["catch_bonus"] == 6  # the variant's --cfg reached the run
    assert json.loads(next((tmp_path / "out" / "runs" / "envs8k").iterdir()).joinpath("env_cfg.json")
                      .read_text())["env"]["num_envs"] == 8

    finish = subprocess.run(["bash", "scripts/gpu/finish.sh", "5", "12", "cpu", "1"], cwd=ROOT_DIR, env=env,
                            capture_output=True, text=True, timeout=900)
    assert finish.returncode == 0, finish.stdout + finish.stderr
    ranking = (tmp_path / "out" / "ranking.txt").read_text().split()
    assert ranking[-1] in VARIANTS
    shipped = tmp_path / "out" / "shipped"
    metrics = json.loads((shipped / "metrics.json").read_text())
    assert metrics["task"] == "anymal_c_catch_throws" and metrics["eval_task"] == "anymal_c_catch"
    assert [row["offset_b_m"] for row in metrics["reach"]["offsets"]][-2:] == [[0.0, 0.0, 0.1], [0.0, 0.0, -0.2]]
    policy = json.loads((shipped / "policy.json").read_text())
    assert [t["name"] for t in policy["observation"]][:2] == ["impact_point_b", "time_to_impact"]
    assert policy["observation"][1]["clip"] == [0.0, 1.0]
    assert (shipped / "policy.onnx").is_file() and (shipped / "learning_curve.png").is_file()
