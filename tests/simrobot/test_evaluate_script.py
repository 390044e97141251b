"""scripts/evaluate_catch.py: its command line and its clear errors (the full run is too long for CI)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from legged_catch import ROOT_DIR

SCRIPT = ROOT_DIR / "scripts/evaluate_catch.py"


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=120,
                          cwd=ROOT_DIR, env={"PYTHONPATH": str(ROOT_DIR), "PATH": "/usr/bin:/bin"})


def test_help_names_the_issue_flags():
    result = _run("--help")
    assert result.returncode == 0
    for flag in ("--throws-per-bin", "--seed", "--json", "--policy"):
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
    monkeypatch.setattr(sys, "argv", ["evaluate_catch.py", "--preview-before-latch", "on",
                                      "--stable-latch-within-s", "none", "--commit-time-to-impact-s", "0.45"])
    flags = evaluate.runner_args(evaluate.parse_args())
    runner = runner_parse_args(["--policy", "policy.onnx", *flags])
    assert runner.preview_before_latch == "on" and runner.refine_while_latched == "off"
    assert runner.stable_latch_within_s is None and runner.commit_time_to_impact_s == 0.45
    monkeypatch.setattr(sys, "argv", ["evaluate_catch.py"])
    defaults = runner_parse_args(["--policy", "policy.onnx", *evaluate.runner_args(evaluate.parse_args())])
    assert defaults.stable_latch_within_s == 0.4 and defaults.preview_before_latch == "off"


@pytest.mark.parametrize("flag", ["--stable-latch-within-s", "--commit-time-to-impact-s"])
def test_a_bad_latch_value_is_refused_before_anything_starts(monkeypatch, capsys, flag):
    from tests.scripts.conftest import load_script

    evaluate = load_script("evaluate_catch")
    monkeypatch.setattr(sys, "argv", ["evaluate_catch.py", flag, "soon"])
    with pytest.raises(SystemExit):
        evaluate.parse_args()
    assert f"argument {flag}" in capsys.readouterr().err


def test_the_truth_runner_in_this_process_takes_the_same_latch_flags(monkeypatch):
    from tests.scripts.conftest import load_script

    evaluate = load_script("evaluate_catch")
    monkeypatch.setattr(sys, "argv", ["evaluate_catch.py", "--estimator", "truth", "--stable-latch-within-s", "none"])
    args = evaluate.parse_args()
    endpoint, runner, announce = evaluate.in_process_runner(evaluate.TRAINED_POLICY, evaluate.runner_args(args))
    assert runner.target.config.stable_latch_within_s is None and runner.target.config.commit_time_to_impact_s == 0.3
    assert announce == runner.estimator.announce and endpoint.runner is runner
    assert evaluate.runner_stats(runner)["dropped"] == {}
