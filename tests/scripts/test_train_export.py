"""train.py writes checkpoints and resumes from them; export_onnx.py matches torch."""

from __future__ import annotations

import json

import onnx
import torch

from legged_catch.training.curves import iterations_trained, load_run_scalars
from legged_catch.training.runs import run_lineage
from tests.scripts.conftest import load_script


def _run_dirs(root):
    return sorted((root / "anymal_c_catch").glob("*"))


def test_training_writes_configs_checkpoints_and_events(trained_root):
    run = next(d for d in _run_dirs(trained_root) if d.name.endswith("_first"))
    assert (run / "model_1.pt").is_file()
    assert json.loads((run / "env_cfg.json").read_text())["env"]["num_envs"] == 8
    assert json.loads((run / "runner_cfg.json").read_text())["algorithm"]["class_name"] == "PPO"
    assert list(run.glob("events.out.tfevents*"))


def test_resume_continues_iterations_and_optimizer_state(trained_root):
    first = next(d for d in _run_dirs(trained_root) if d.name.endswith("_first"))
    saved = torch.load(first / "model_1.pt", weights_only=False)
    assert load_script("train").main(["--num_envs", "8", "--max_iterations", "2", "--device", "cpu",
                                      "--log_root", str(trained_root), "--resume", "--load_run", first.name,
                                      "--run_name", "resumed"]) == 0
    resumed = next(d for d in _run_dirs(trained_root) if d.name.endswith("_resumed"))
    assert sorted(p.name for p in resumed.glob("model_*.pt")) == ["model_3.pt"]
    after = torch.load(resumed / "model_3.pt", weights_only=False)
    assert after["iter"] == 3
    # Adam's step count carries on from the loaded state: 2 iterations x 5 epochs x 4 minibatches more.
    step = lambda ckpt: next(iter(ckpt["optimizer_state_dict"]["state"].values()))["step"]
    assert float(step(after)) == float(step(saved)) + 2 * 5 * 4
    # The resumed run knows its origin, so its learning curve covers the whole training.
    assert run_lineage(resumed) == [first, resumed]
    steps, _ = load_run_scalars(resumed)["Train/mean_reward"]
    assert steps == [0, 1, 2, 3]
    assert iterations_trained(load_run_scalars(resumed)) == 4


def test_iterations_count_from_any_iteration_series_not_from_the_time_ones():
    # a short run that ended no episode has losses but no Train/mean_reward; /time series count seconds
    scalars = {"Loss/value_function": ([1247, 1248, 1249], [0.4, 0.3, 0.2]), "Perf/total_fps/time": ([640], [1.0])}
    assert iterations_trained(scalars) == 1250
    assert iterations_trained({}) == 0


def test_export_matches_torch_and_embeds_metadata(trained_root, tmp_path, capsys):
    first = next(d for d in _run_dirs(trained_root) if d.name.endswith("_first"))
    assert load_script("export_onnx").main(["--log_root", str(trained_root), "--load_run", first.name,
                                            "--device", "cpu", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    diff = float(out.split("max abs difference onnxruntime vs torch:")[1].split()[0])
    assert diff < 1e-5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["policy.json", "policy.onnx"]  # self-contained
    meta = json.loads((tmp_path / "policy.json").read_text())
    model = onnx.load(str(tmp_path / "policy.onnx"))
    embedded = {p.key: p.value for p in model.metadata_props}
    assert json.loads(embedded["legged_catch"]) == meta
    assert sum(t["size"] for t in meta["observation"]) == 48
    assert meta["joint_names"][:3] == ["LF_HAA", "LF_HFE", "LF_KFE"] and meta["action_scale"] == 0.5
    assert meta["control_dt"] == 0.02 and meta["net_offset_b"] == [0.0, 0.0, 0.5]


def test_time_budget_stops_training_and_saves_a_checkpoint(tmp_path, capsys):
    assert load_script("train").main(["--num_envs", "8", "--max_iterations", "100000", "--device", "cpu",
                                      "--log_root", str(tmp_path), "--run_name", "budget",
                                      "--max_minutes", "0.05"]) == 0
    assert "time budget reached" in capsys.readouterr().out
    run = next((tmp_path / "anymal_c_catch").glob("*_budget"))
    saved = sorted(run.glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))
    last = torch.load(saved[-1], weights_only=False)
    # Stopped by the clock, not by the iteration count (on a loaded machine the first iteration may
    # already use up the 3 s budget, so iteration 0 is a valid stop too).
    assert 0 <= last["iter"] < 1000
    # The events of the last iterations were flushed: every iteration before the stopped one logged its losses.
    assert iterations_trained(load_run_scalars(run)) >= last["iter"]


def test_time_budget_must_be_positive(capsys):
    import pytest

    with pytest.raises(SystemExit):
        load_script("train").main(["--max_minutes", "0"])
    assert "--max_minutes must be > 0" in capsys.readouterr().err


def test_init_from_and_resume_exclude_each_other_and_the_folder_must_exist(capsys):
    import pytest

    train = load_script("train")
    with pytest.raises(SystemExit):
        train.main(["--resume", "--init_from", "resources/policies/anymal_c_catch"])
    assert "give one" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        train.main(["--init_from", "/no/such/run"])
    assert "--init_from /no/such/run: no such folder" in capsys.readouterr().err


def test_wall_budget_counts_the_time_before_training_and_the_tighter_limit_wins():
    import argparse

    budget = load_script("train").training_budget_s
    args = lambda minutes, wall: argparse.Namespace(max_minutes=minutes, max_wall_minutes=wall)  # noqa: E731
    assert budget(args(None, None), 100.0) is None
    assert budget(args(5.0, None), 100.0) == 300.0
    assert budget(args(5.0, 4.0), 100.0) == 140.0   # the build took 100 s of the 240 s
    assert budget(args(1.0, 10.0), 100.0) == 60.0
    assert budget(args(None, 1.0), 100.0) == 0.001  # past the limit already: stop at once, with a checkpoint


def test_wall_budget_must_be_positive(capsys):
    import pytest

    with pytest.raises(SystemExit):
        load_script("train").main(["--max_wall_minutes", "-1"])
    assert "--max_wall_minutes must be > 0" in capsys.readouterr().err
