"""The shipped catching policy (anymal_c_catch_throws), run as ONNX on the throws task on the CPU, reaches
a 0.5 m sideways jump in time; its artefacts name the time-to-impact input the runner must fill."""

from __future__ import annotations

import json

import torch

from legged_catch import RESOURCES_DIR
from legged_catch.registry import task_registry
from legged_catch.training.policies import load_checkpoint_policy, load_onnx_policy
from legged_catch.training.reach import step_response
from legged_catch.training.runs import find_checkpoint

CATCHER = RESOURCES_DIR / "policies" / "anymal_c_catch_throws"


def test_catcher_artefacts_are_complete_and_name_the_time_to_impact():
    names = {"model.pt", "policy.onnx", "policy.json", "metrics.json", "learning_curve.png", "env_cfg.json"}
    assert names <= {p.name for p in CATCHER.iterdir()}
    meta = json.loads((CATCHER / "policy.json").read_text())
    assert meta["task"] == "anymal_c_catch_throws"
    terms = [term["name"] for term in meta["observation"]]
    assert "time_to_impact" in terms and sum(term["size"] for term in meta["observation"]) == 49
    metrics = json.loads((CATCHER / "metrics.json").read_text())
    assert metrics["onnx_max_abs_diff"] < 1e-5 and metrics["health"]["overflow"] == 0
    assert metrics["fine_tuned_from"]["run"]  # warm-started from the tracker: the record says from what


def test_catcher_checkpoint_and_onnx_agree(throws_env):
    _, runner_cfg = task_registry.make_cfgs("anymal_c_catch_throws")
    checkpoint = find_checkpoint(CATCHER)
    torch_policy = load_checkpoint_policy(throws_env, runner_cfg, checkpoint, "cpu")
    obs = throws_env.get_observations()["policy"]
    onnx_policy = load_onnx_policy(CATCHER / "policy.onnx", obs.shape[1])
    with torch.no_grad():
        assert torch.max(torch.abs(torch_policy(obs) - onnx_policy(obs))).item() < 1e-5


def test_catcher_gets_the_net_to_a_half_metre_sideways_jump_within_a_quarter_second(throws_env):
    # ship_policy.py on 1024 GPU worlds: 98-99 % inside the net's radius 0.25 s after a 0.5 m jump announced
    # 0.15 s ahead; the tracker it started from needed 0.32-0.34 s.
    env = throws_env
    policy = load_onnx_policy(CATCHER / "policy.onnx", env.get_observations()["policy"].shape[1])
    torch.manual_seed(0)
    env.gen.manual_seed(0)
    env.reset_idx(torch.arange(env.num_envs))
    env._refresh_state()
    env.obs = env._compute_observations()
    result = step_response(env, policy, [(0.0, 0.5, 0.0), (0.0, -0.5, 0.0)], settle_s=0.5, hold_s=0.5,
                           times_s=(0.25, 0.5), time_to_impact_s=0.15)
    print(json.dumps(result["offsets"]))
    assert result["dropped_worlds"] == 0
    for row in result["offsets"]:
        assert row["worlds"] == 4
        assert row["within_radius_share"]["0.25"] >= 0.75 and row["mean_distance_m"]["0.5"] < 0.10
