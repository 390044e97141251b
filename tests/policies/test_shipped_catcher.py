"""The shipped catching policy (anymal_c_catch_throws), run as ONNX on the throws task on the CPU, reaches
a 0.5 m sideways jump in time; its artefacts name the time-to-impact input the runner must fill."""

from __future__ import annotations

import json

from legged_catch import RESOURCES_DIR
from legged_catch.training.policies import load_onnx_policy
from legged_catch.training.reach import step_response
from tests.policies.conftest import SHIPPED_FILES, assert_checkpoint_and_onnx_agree, reset_seeded

CATCHER = RESOURCES_DIR / "policies" / "anymal_c_catch_throws"


def test_catcher_artefacts_are_complete_and_name_the_time_to_impact():
    assert SHIPPED_FILES <= {p.name for p in CATCHER.iterdir()}
    meta = json.loads((CATCHER / "policy.json").read_text())
    assert meta["task"] == "anymal_c_catch_throws"
    terms = [term["name"] for term in meta["observation"]]
    assert "time_to_impact" in terms and sum(term["size"] for term in meta["observation"]) == 49
    metrics = json.loads((CATCHER / "metrics.json").read_text())
    assert metrics["onnx_max_abs_diff"] < 1e-5 and metrics["health"]["overflow"] == 0
    assert metrics["fine_tuned_from"]["run"]  # warm-started from the tracker: the record says from what


def test_catcher_checkpoint_and_onnx_agree(throws_env):
    assert_checkpoint_and_onnx_agree(throws_env, "anymal_c_catch_throws", CATCHER)


def test_catcher_gets_the_net_to_a_half_metre_sideways_jump_within_a_quarter_second(throws_env):
    # ship_policy.py on 1024 GPU worlds: 94-98 % inside the net's radius 0.25 s after a 0.5 m jump announced
    # 0.15 s ahead; the tracker (where its fine-tuning began) needed 0.32-0.34 s.
    env = throws_env
    policy = load_onnx_policy(CATCHER / "policy.onnx", env.get_observations()["policy"].shape[1])
    reset_seeded(env)
    result = step_response(env, policy, [(0.0, 0.5, 0.0), (0.0, -0.5, 0.0)], settle_s=0.5, hold_s=0.5,
                           times_s=(0.25, 0.5), time_to_impact_s=0.15)
    print(json.dumps(result["offsets"]))
    assert result["dropped_worlds"] == 0
    for row in result["offsets"]:
        assert row["worlds"] == 4
        assert row["within_radius_share"]["0.25"] >= 0.75 and row["mean_distance_m"]["0.5"] < 0.10
