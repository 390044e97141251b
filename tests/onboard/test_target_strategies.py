"""The runner's target strategies: a registry of named switch settings, chosen on the command line."""

from __future__ import annotations

import pytest

from legged_catch.onboard.__main__ import parse_args, runner_config
from legged_catch.onboard.net_target import NetTargetConfig
from legged_catch.onboard.runner import RunnerConfig
from legged_catch.onboard.target_strategies import DEFAULT_STRATEGY, TARGET_STRATEGIES, default_target_config, strategy_of


@pytest.mark.parametrize("name, preview, refine, refine_within_s", [("latch", False, False, None), ("preview", True, False, None),
                                                                    ("refine", True, True, None), ("refine_fast", False, True, 0.35)])
def test_each_strategy_sets_its_switches_and_keeps_the_rest(name, preview, refine, refine_within_s):
    base = NetTargetConfig(stable_latch_within_s=0.5, refine_until_s=0.1)
    config = TARGET_STRATEGIES[name].configure(base)
    assert (config.preview_before_latch, config.refine_while_latched, config.refine_latched_within_s) == (preview, refine, refine_within_s)
    assert config.stable_latch_within_s == 0.5 and config.refine_until_s == 0.1
    assert strategy_of(config) == name


def test_the_command_line_picks_a_strategy_and_defaults_to_the_configs():
    assert parse_args(["--policy", "p.onnx"]).strategy == DEFAULT_STRATEGY == "refine_fast"
    assert runner_config(parse_args(["--policy", "p.onnx"])).target == RunnerConfig().target == default_target_config()
    assert strategy_of(default_target_config()) == "refine_fast" and default_target_config().stable_latch_within_s == 0.4
    assert default_target_config().refine_latched_within_s == 0.35 and not default_target_config().preview_before_latch
    config = runner_config(parse_args(["--policy", "p.onnx", "--strategy", "refine", "--refine-until-s", "0.2",
                                       "--estimate-latency-ms", "12.5"]))
    assert config.target.refine_while_latched and config.target.preview_before_latch
    assert config.target.refine_until_s == 0.2 and config.estimate_latency_s == pytest.approx(0.0125)
    assert runner_config(parse_args(["--policy", "p.onnx", "--estimate-latency-ms", "measured"])).estimate_latency_s is None
    assert runner_config(parse_args(["--policy", "p.onnx"])).frontend_period_s == pytest.approx(0.01)
    assert runner_config(parse_args(["--policy", "p.onnx", "--frontend-rate-hz", "200"])).frontend_period_s == pytest.approx(0.005)


@pytest.mark.parametrize("argv, message", [(["--strategy", "lunge"], "invalid choice: 'lunge'"),
                                           (["--estimate-latency-ms", "-1"], "non-negative milliseconds or 'measured'"),
                                           (["--frontend-rate-hz", "0"], "must be a positive number of updates per second"),
                                           (["--latch-after-stable-updates", "0"], "must be a whole number >= 1"),
                                           (["--frontend-rate-hz", "nan"], "must be a positive number of updates per second")])
def test_bad_choices_are_one_line_errors(capsys, argv, message):
    with pytest.raises(SystemExit):
        parse_args(["--policy", "p.onnx", *argv])
    assert message in capsys.readouterr().err


def test_a_negative_refine_time_is_refused():
    from legged_catch.onboard.net_target import NetTargetSelector

    with pytest.raises(ValueError, match="refine_until_s must be a non-negative time"):
        NetTargetSelector([0.0, 0.0, 0.5], NetTargetConfig(refine_until_s=-0.1))
