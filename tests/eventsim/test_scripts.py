"""The two scripts run end to end on a tiny data set and print their tables."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _run(*args: str) -> str:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_evaluate_vision_scores_stored_recordings(small_recording, tmp_path):
    small_recording.save(tmp_path / "data" / "throw.npz")
    out = _run("scripts/evaluate_vision.py", "--data", str(tmp_path / "data"), "--json", str(tmp_path / "vision.json"))
    assert "paper 93.3 %" in out and "paper 50.3 %" in out
    payload = json.loads((tmp_path / "vision.json").read_text())
    assert len(payload["throws"]) == 1 and len(payload["cells"]) == 4


def test_evaluate_vision_sets_the_throw_fit_and_refuses_a_bad_one(small_recording, tmp_path):
    small_recording.save(tmp_path / "data" / "throw.npz")
    _run("scripts/evaluate_vision.py", "--data", str(tmp_path / "data"), "--min-points-for-fit", "3", "--median-window", "1",
         "--json", str(tmp_path / "vision.json"))
    payload = json.loads((tmp_path / "vision.json").read_text())
    assert payload["throw"]["min_points_for_fit"] == 3 and payload["throw"]["median_window"] == 1
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "scripts/evaluate_vision.py", "--data", str(tmp_path / "data"), "--min-points-for-fit", "1"],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode != 0 and "min_points_for_fit" in done.stderr and "Traceback" not in done.stderr


def test_measure_ball_size_prints_the_distance_ratios(small_recording, tmp_path):
    small_recording.save(tmp_path / "data" / "throw.npz")
    out = _run("scripts/measure_ball_size.py", "--data", str(tmp_path / "data"))
    assert "detections in 1 throws" in out and "across_motion" in out and "long_side" in out


def test_scripts_explain_themselves():
    help_text = _run("scripts/evaluate_vision.py", "--help")
    assert "--throws-per-cell" in help_text and "--size-estimator" in help_text and "--sigma-z2" in help_text
    assert "--limit" in _run("scripts/measure_ball_size.py", "--help")
    assert "--count" in _run("scripts/simulate_throws.py", "--help")
