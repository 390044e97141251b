"""The time-to-impact observation term: in the policy contract, filled by the runner, refused where unknown."""

from __future__ import annotations

import json

import numpy as np
import pytest

from legged_catch.onboard import runner as runner_module
from legged_catch.onboard.linear_policy import write_linear_policy
from legged_catch.onboard.net_target import NetTargetConfig
from legged_catch.onboard.observation import ObservationBuilder, ObservationError
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.policy_metadata import (PAPER_OBSERVATION, ObservationTerm, PolicyMetadata,
                                                  PolicyMetadataError, load_metadata_json)
from legged_catch.onboard.runner import OnboardRunner, RunnerConfig
from tests.onboard.test_runner import ScriptedEstimator, run_steps

TIME_TO_IMPACT = ObservationTerm("time_to_impact", 1, 1.0, clip=(0.0, 1.0))
WITH_TIME = PolicyMetadata(observation=PAPER_OBSERVATION[:1] + (TIME_TO_IMPACT,) + PAPER_OBSERVATION[1:])


class Recording:
    """An ONNX policy that keeps every observation it was given."""

    def __init__(self, policy: OnnxPolicy):
        self.policy, self.metadata, self.seen = policy, policy.metadata, []

    def __call__(self, obs):
        self.seen.append(obs.copy())
        return self.policy(obs)


def test_the_clip_range_round_trips_and_a_bad_one_is_refused():
    data = WITH_TIME.to_dict()
    assert data["observation"][1] == {"name": "time_to_impact", "size": 1, "scale": 1.0, "offset": None,
                                      "noise": 0.0, "clip": [0.0, 1.0]}
    assert "clip" not in data["observation"][0]
    assert PolicyMetadata.from_dict(data) == WITH_TIME
    data["observation"][1]["clip"] = [1.0, 0.0]
    with pytest.raises(PolicyMetadataError, match=r"'time_to_impact' has clip \[1.0, 0.0\]"):
        PolicyMetadata.from_dict(data)
    data["observation"][1]["clip"] = [0.0]
    with pytest.raises(PolicyMetadataError, match=r"observation\[1\].clip must be a list of 2 numbers"):
        PolicyMetadata.from_dict(data)


def test_a_48_input_policy_of_the_older_format_still_loads_and_runs(tmp_path):
    """policy.json files written before the clip field existed have no "clip" keys."""
    old = PolicyMetadata().to_dict()
    assert all("clip" not in term for term in old["observation"])
    path = tmp_path / "old.json"
    path.write_text(json.dumps(old))
    metadata = load_metadata_json(path)
    assert metadata.obs_size == 48
    runner = OnboardRunner(OnnxPolicy(write_linear_policy(tmp_path / "old.onnx", metadata)), ScriptedEstimator())
    answers = run_steps(runner, metadata, 100_000)
    assert answers and all(np.all(np.isfinite(a.joint_pos_target)) for a in answers)


def test_no_ball_is_the_clip_and_nan_is_refused():
    builder = ObservationBuilder(WITH_TIME)
    values = {term.name: np.zeros(term.size) for term in WITH_TIME.observation}
    values["dof_pos"] = np.asarray(WITH_TIME.default_joint_pos)
    for given, seen in ((np.inf, 1.0), (0.25, 0.25), (3.0, 1.0), (-0.1, 0.0)):
        values["time_to_impact"] = np.array([given])
        assert builder.build(values)[0, builder.slice_of("time_to_impact")][0] == pytest.approx(seen)
    values["time_to_impact"] = np.array([np.nan])
    with pytest.raises(ObservationError, match="'time_to_impact' is not finite"):
        builder.build(values)


def test_the_runner_fills_the_time_to_the_latched_impact(tmp_path):
    """No ball: the clip (1 s); latched at 230 ms on an impact 0.4 s ahead: counts down to 0 at 630 ms and
    stays 0 until the release 1 s after the impact; then no ball again."""
    policy = Recording(OnnxPolicy(write_linear_policy(tmp_path / "ttg.onnx", WITH_TIME)))
    config = RunnerConfig(target=NetTargetConfig(stable_latch_within_s=None))
    estimator = ScriptedEstimator(ball_from_us=200_000)
    runner = OnboardRunner(policy, estimator, config)
    answers = []
    for start in range(0, 2_000_000, 100_000):
        if start == 700_000:
            estimator.ball_from_us = None  # the ball is gone after its impact
        answers += run_steps(runner, WITH_TIME, start + 100_000, t_start_us=start)
    at = ObservationBuilder(WITH_TIME).slice_of("time_to_impact")
    seen = {a.t_us: float(obs[0, at][0]) for a, obs in zip(answers, policy.seen)}
    assert runner.target.latch_t_us == 230_000
    impact_us = 230_000 + 400_000
    for t_us, value in seen.items():
        if t_us < 240_000 or t_us >= impact_us + 1_000_000:
            assert value == 1.0, t_us
        else:
            assert value == pytest.approx(max(impact_us - t_us, 0) / 1e6, abs=1e-6), t_us
    assert runner.target.release_count == 1


def test_a_runner_that_cannot_fill_the_term_refuses_the_policy(tmp_path, monkeypatch):
    sources = {k: v for k, v in runner_module.TERM_SOURCES.items() if k != "time_to_impact"}
    monkeypatch.setattr(runner_module, "TERM_SOURCES", sources)
    policy = OnnxPolicy(write_linear_policy(tmp_path / "ttg.onnx", WITH_TIME))
    with pytest.raises(PolicyMetadataError, match=r"cannot provide: \['time_to_impact'\]"):
        OnboardRunner(policy, ScriptedEstimator())
