"""play.py end to end on the CPU: train 2 iterations into a temporary log root, then play 1 s with 2 envs."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import cv2
import pytest

from legged_catch import ROOT_DIR

SCRIPTS = ROOT_DIR / "scripts"


def load_script(name: str):
    spec = importlib.util.spec_from_file_location(f"scripts_{name}", SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def play():
    return load_script("play")


@pytest.fixture(scope="module")
def trained_root(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("logs")
    assert load_script("train").main(["--num_envs", "8", "--max_iterations", "2", "--device", "cpu",
                                      "--log_root", str(root)]) == 0
    return root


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
