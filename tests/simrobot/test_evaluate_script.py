"""scripts/evaluate_catch.py: its command line and its clear errors (the full run is too long for CI)."""

from __future__ import annotations

import subprocess
import sys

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

