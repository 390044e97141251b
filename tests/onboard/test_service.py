"""The runner over loopback UDP, the stance on robot silence, the CLI and the import boundary."""

from __future__ import annotations

import subprocess
import sys
import threading
import time

import numpy as np

from legged_catch.onboard.estimators import NullEstimator
from legged_catch.onboard.linear_policy import write_linear_policy
from legged_catch.onboard.messages import JointTargets, TargetFlags, decode
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.runner import OnboardRunner
from legged_catch.onboard.service import serve
from legged_catch.onboard.transport import UdpAddress, UdpEndpoint
from tests.onboard.test_runner import pose, state

LOOPBACK = UdpAddress("127.0.0.1", 0)


def _collect(robot: UdpEndpoint, until: float) -> list[JointTargets]:
    answers = []
    while time.monotonic() < until:
        answers += [decode(d)[1] for d in robot.receive(0.01)]
    return answers


def test_loopback_round_trip_and_stance_on_silence(policy_path, metadata):
    runner = OnboardRunner(OnnxPolicy(policy_path), NullEstimator())
    stop = threading.Event()
    with UdpEndpoint(LOOPBACK) as robot, UdpEndpoint(LOOPBACK) as runner_socket:
        runner_socket.peer = robot.address
        robot.peer = runner_socket.address
        thread = threading.Thread(target=serve, args=(runner, runner_socket, 0.1, 10.0, stop.is_set))
        thread.start()
        try:
            for t in range(0, 200_000, 20_000):
                robot.sock.sendto(pose(t), (robot.peer.host, robot.peer.port))
                robot.sock.sendto(state(t, metadata), (robot.peer.host, robot.peer.port))
            robot.sock.sendto(b"not a message", (robot.peer.host, robot.peer.port))
            answers = _collect(robot, time.monotonic() + 0.5)  # robot silent from here on
        finally:
            stop.set()
            thread.join(timeout=5)
    live = [a for a in answers if a.flags == TargetFlags.NONE]
    held = [a for a in answers if a.flags == TargetFlags.HOLDING_STANCE]
    assert [a.t_us for a in live] == list(range(0, 200_000, 20_000))
    assert len(held) >= 3 and all(np.allclose(a.joint_pos_target, metadata.default_joint_pos) for a in held)
    assert runner.drops.counts == {"malformed": 1} and runner.holds["state_timeout"] >= len(held)


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "legged_catch.onboard", *args], capture_output=True, text=True,
                          timeout=60)


def test_cli_missing_policy_is_one_line_error(tmp_path):
    result = _cli("--policy", str(tmp_path / "missing.onnx"))
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [f"error: policy file not found: {tmp_path / 'missing.onnx'}"]


def test_cli_wrong_input_size_and_missing_metadata(tmp_path, metadata):
    wrong = write_linear_policy(tmp_path / "wrong.onnx", metadata, obs_size=40)
    bare = write_linear_policy(tmp_path / "bare.onnx", metadata, embed_metadata=False, write_sidecar=False)
    for path, message in ((wrong, "ONNX input has 40 values"), (bare, "ONNX metadata has no 'legged_catch' entry")):
        result = _cli("--policy", str(path), "--estimator", "none")
        assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
        assert message in result.stderr


def test_cli_runs_and_stops_by_itself(policy_path, tmp_path):
    stats = tmp_path / "stats.json"
    result = _cli("--policy", str(policy_path), "--estimator", "none", "--bind", "127.0.0.1:0",
                  "--duration-s", "0.3", "--stats-json", str(stats))
    assert result.returncode == 0, result.stderr
    assert "listening on 127.0.0.1:" in result.stdout and stats.is_file()


def test_onboard_and_its_frontend_never_import_torch_or_warp():
    code = ("import sys, pkgutil, importlib, legged_catch.onboard as o\n"
            "for m in pkgutil.iter_modules(o.__path__): importlib.import_module('legged_catch.onboard.' + m.name)\n"
            "from legged_catch.onboard.estimators import make_frontend; make_frontend()  # the runtime's perception\n"
            "print(sorted(n for n in sys.modules if n.split('.')[0] in ('torch', 'warp', 'mujoco_warp')))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"
