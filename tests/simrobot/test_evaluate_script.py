"""scripts/evaluate_catch.py: its command line and its clear errors (the full run is too long for CI)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from legged_catch import ROOT_DIR
from legged_catch.onboard.__main__ import runner_config
from legged_catch.onboard.reach_gain import ReachGainConfig
from legged_catch.onboard.target_strategies import default_target_config

SCRIPT = ROOT_DIR / "scripts/evaluate_catch.py"


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=120,
                          cwd=ROOT_DIR, env={"PYTHONPATH": str(ROOT_DIR), "PATH": "/usr/bin:/bin"})


def test_help_names_the_issue_flags():
    result = _run("--help")
    assert result.returncode == 0
    for flag in ("--throws-per-bin", "--seed", "--json", "--policy", "--events", "--latency-ms", "--strategy", "--drop",
                 "--jitter-ms", "--bins"):
        assert flag in result.stdout


def test_missing_policy_is_a_one_line_error(tmp_path):
    result = _run("--policy", str(tmp_path / "missing.onnx"))
    assert result.returncode != 0
    assert result.stderr.strip() == f"error: policy file not found: {tmp_path / 'missing.onnx'}"



def test_latch_flags_reach_the_runner_command_line(monkeypatch):
    """What evaluate_catch sets is what the runner parses (the rest keep the runner's defaults)."""
    from legged_catch.onboard.__main__ import parse_args as runner_parse_args
    from tests.scripts.conftest import load_script

    evaluate = load_script("evaluate_catch")
    monkeypatch.setattr(sys, "argv", ["evaluate_catch.py", "--strategy", "refine", "--refine-until-s", "0.15",
                                      "--stable-latch-within-s", "none", "--commit-time-to-impact-s", "0.45",
                                      "--latency-ms", "measured", "--noise-filter-support", "2", "--acquisition-open-px", "2", "--frontend-rate-hz", "200",
                                      "--latch-after-stable-updates", "6", "--reach-gain", "2", "--reach-gain-within-m", "0.3"])
    flags = evaluate.runner_args(evaluate.parse_args())
    assert runner_parse_args(["--policy", "policy.onnx", *flags]).noise_filter_support == 2
    assert runner_parse_args(["--policy", "policy.onnx", *flags]).acquisition_open_px == 2
    config = runner_config(runner_parse_args(["--policy", "policy.onnx", *flags]))
    assert config.target.preview_before_latch and config.target.refine_while_latched
    assert config.target.refine_until_s == 0.15 and config.estimate_latency_s is None
    assert config.target.stable_latch_within_s is None and config.target.commit_time_to_impact_s == 0.45
    assert config.frontend_period_s == pytest.approx(0.005) and config.target.latch_after_stable_updates == 6
    assert config.reach_gain == ReachGainConfig(gain=2.0, within_m=0.3)
    monkeypatch.setattr(sys, "argv", ["evaluate_catch.py"])
    defaults = runner_config(runner_parse_args(["--policy", "policy.onnx", *evaluate.runner_args(evaluate.parse_args())]))
    assert defaults.estimate_latency_s == 0.01  # the paper's 10 ms budget
    assert defaults.frontend_period_s == 0.01  # the paper's 100 Hz
    assert defaults.target == default_target_config()  # the runner's own strategy and latch rule
    assert defaults.reach_gain == ReachGainConfig()


@pytest.mark.parametrize("flag, value", [("--stable-latch-within-s", "soon"), ("--commit-time-to-impact-s", "soon"),
                                         ("--latency-ms", "-3"), ("--drop", "1.5"), ("--jitter-ms", "nan"),
                                         ("--strategy", "lunge"), ("--events", "replayed"), ("--bins", "<20"),
                                         ("--frontend-rate-hz", "-5"), ("--latch-after-stable-updates", "0"),
                                         ("--reach-gain", "0.9"), ("--reach-gain-within-m", "0")])
def test_a_bad_value_is_refused_before_anything_starts(monkeypatch, capsys, flag, value):
    from tests.scripts.conftest import load_script

    evaluate = load_script("evaluate_catch")
    monkeypatch.setattr(sys, "argv", ["evaluate_catch.py", flag, value])
    with pytest.raises(SystemExit):
        evaluate.parse_args()
    assert f"argument {flag}" in capsys.readouterr().err


def test_faults_on_the_wire_need_live_events(monkeypatch, capsys):
    from tests.scripts.conftest import load_script

    evaluate = load_script("evaluate_catch")
    monkeypatch.setattr(sys, "argv", ["evaluate_catch.py", "--events", "rehearsed", "--drop", "0.1"])
    with pytest.raises(SystemExit):
        evaluate.parse_args()
    assert "--drop and --jitter-ms need --events live" in capsys.readouterr().err


def test_blind_events_are_for_estimators_that_ignore_them(monkeypatch, capsys):
    from tests.scripts.conftest import load_script

    evaluate = load_script("evaluate_catch")
    monkeypatch.setattr(sys, "argv", ["evaluate_catch.py", "--events", "blind"])
    with pytest.raises(SystemExit):
        evaluate.parse_args()
    assert "use it with --estimator truth or none" in capsys.readouterr().err


def test_the_truth_runner_in_this_process_takes_the_same_latch_flags(monkeypatch):
    from legged_catch.eventsim.camera import CameraConfig
    from tests.scripts.conftest import load_script

    evaluate = load_script("evaluate_catch")
    monkeypatch.setattr(sys, "argv", ["evaluate_catch.py", "--estimator", "truth", "--stable-latch-within-s", "none"])
    args = evaluate.parse_args()
    endpoint, runner, announce = evaluate.in_process_runner(evaluate.TRAINED_POLICY, evaluate.runner_args(args),
                                                            CameraConfig())
    assert runner.target.config.stable_latch_within_s is None and runner.target.config.commit_time_to_impact_s == 0.3
    assert runner.config.estimate_latency_s == 0.01
    assert announce == runner.estimator.announce and endpoint.runner is runner
    assert evaluate.runner_stats(runner)["dropped"] == {}
