"""play.py end to end on the CPU: train 2 iterations into a temporary log root, then play 1 s with 2 envs."""

from __future__ import annotations

import os
import subprocess
import sys

import cv2
import numpy as np
import pytest
import torch

from legged_catch import ROOT_DIR

from tests.scripts.conftest import SCRIPTS, load_script


@pytest.fixture(scope="module")
def play():
    return load_script("play")


def test_play_writes_plot_video_and_table(play, trained_root, tmp_path):
    # A child process: mujoco's GL backend is chosen at its first import, which this test process may
    # already have made without a headless backend; the child also tests the command line itself.
    video, plot = tmp_path / "play.mp4", tmp_path / "distance.png"
    cmd = [sys.executable, str(SCRIPTS / "play.py"), "--log_root", str(trained_root), "--device", "cpu",
           "--num_envs", "2", "--seconds", "1", "--video", str(video), "--plot", str(plot)]
    env = {**os.environ, "PYTHONPATH": str(ROOT_DIR)}
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=150)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    table = [line.split() for line in done.stdout.splitlines() if line.split()[:1] in (["0"], ["1"], ["all"])]
    assert [row[0] for row in table] == ["0", "1", "all"]
    for row in table:
        mean, peak = float(row[1]), float(row[2])
        assert 0.0 < mean <= peak < 5.0  # m: the net stays within a few metres of its targets
    assert plot.stat().st_size > 10_000
    assert cv2.imread(str(plot)) is not None

    if any(play.gl_backend_works(b) for b in play.HEADLESS_GL_BACKENDS):
        capture = cv2.VideoCapture(str(video))
        frames = []
        while len(frames) < 100:
            ok, frame = capture.read()
            if not ok:
                break
            frames.append(frame)
        assert len(frames) == 26  # the first frame plus every 2nd of 50 control steps (25 fps)
        assert frames[0].shape == (480, 640, 3)
        assert frames[0].std() > 10  # a scene, not a blank image
    else:
        assert "no video" in done.stdout and not video.exists()


class ScriptedEnv:
    """Two worlds whose net walks +x 1 cm per step; env 1's target jumps at step 3, env 0 resets at step 4."""
    num_envs, dt = 2, 0.02
    unhealthy_counts = {"overflow": 0, "nonfinite": 0}

    def __init__(self, nan_at: int | None = None):
        self.k, self.nan_at = 0, nan_at
        self.net_pos_w = torch.zeros(2, 3)
        self.target_pos_w = torch.tensor([[0.5, 0.0, 0.0], [0.0, 0.3, 0.0]])

    def get_observations(self):
        return {"policy": torch.zeros(2, 1)}

    def step(self, actions):
        self.k += 1
        self.net_pos_w[:, 0] += 0.01
        if self.k == 3:
            self.target_pos_w[1] = torch.tensor([0.0, -0.3, 0.0])
        if self.k == self.nan_at:
            self.net_pos_w[1] = float("nan")
        dones = torch.tensor([self.k == 4, False])
        return self.get_observations(), torch.zeros(2), dones, {}


def test_rollout_records_distances_target_changes_and_resets(play, tmp_path):
    trace = play.rollout(ScriptedEnv(), lambda obs: torch.zeros(2, 12), steps=5)
    expected_env0 = 0.5 - 0.01 * np.arange(1, 6)
    np.testing.assert_allclose(trace.distance[:, 0], expected_env0, atol=1e-6)
    np.testing.assert_allclose(trace.distance[:, 1], np.hypot(0.01 * np.arange(1, 6), 0.3), atol=1e-6)
    assert np.argwhere(trace.target_changed).tolist() == [[2, 1]]  # step 3 (row 2), env 1
    assert np.argwhere(trace.reset).tolist() == [[3, 0]]
    np.testing.assert_allclose(trace.time, 0.02 * np.arange(1, 6))
    rows = play.summary_table(trace).splitlines()
    assert rows[1].split()[:3] == ["0", f"{expected_env0.mean():.4f}", f"{expected_env0.max():.4f}"]
    assert rows[-1].split()[3:] == ["1", "1"]
    play.plot_distances(trace, tmp_path / "d.png", "scripted")
    assert cv2.imread(str(tmp_path / "d.png")) is not None


def test_rollout_rejects_non_finite_distances(play):
    with pytest.raises(FloatingPointError, match=r"not finite in envs \[1\] at t = 0.04 s"):
        play.rollout(ScriptedEnv(nan_at=2), lambda obs: torch.zeros(2, 12), steps=5)


def test_missing_checkpoint_is_a_clear_error(play, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        play.main(["--log_root", str(tmp_path), "--no_video"])
    assert exit_info.value.code == 2
    assert "no run with checkpoints" in capsys.readouterr().err


def test_corrupt_checkpoint_is_a_clear_error(play, trained_root, tmp_path, capsys):
    run = tmp_path / "anymal_c_catch" / "broken_run"
    run.mkdir(parents=True)
    (run / "model_3.pt").write_text("not a checkpoint")
    with pytest.raises(SystemExit) as exit_info:
        play.main(["--log_root", str(tmp_path), "--device", "cpu", "--num_envs", "1", "--no_video"])
    assert exit_info.value.code == 2
    assert "cannot load" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["--num_envs", "0"], "--num_envs must be >= 1"),
    (["--seconds", "-1"], "--seconds must be > 0"),
    (["--video", "out.avi"], "--video must end in .mp4"),
    (["--plot", "out.jpg"], "--plot must end in .png"),
    (["--video", "a.mp4", "--no_video"], "not allowed with argument"),
])
def test_bad_flags_are_rejected(play, argv, message, capsys):
    with pytest.raises(SystemExit):
        play.main(argv)
    assert message in capsys.readouterr().err


class NetFollowingEnv(ScriptedEnv):
    """As ScriptedEnv, but env 0's target is its own net, as in the throws task's wait."""

    def step(self, actions):
        out = super().step(actions)
        self.target_pos_w[0] = self.net_pos_w[0]
        return out


def test_a_target_that_is_the_net_itself_is_no_target_change(play):
    trace = play.rollout(NetFollowingEnv(), lambda obs: torch.zeros(2, 12), steps=5)
    np.testing.assert_allclose(trace.distance[:, 0], 0.0, atol=1e-6)
    assert np.argwhere(trace.target_changed).tolist() == [[2, 1]]  # only env 1's jump
