"""The runner with ``--events``: a recording end to end, a DV stream that stops and comes back, clear refusals."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from legged_catch.onboard.__main__ import main
from legged_catch.onboard.camera_mount import mjcf_camera_mount
from legged_catch.onboard.estimators import NullEstimator
from legged_catch.onboard.event_feed import EventFeed
from legged_catch.onboard.messages import TargetFlags, decode
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.runner import OnboardRunner, RunnerConfig
from legged_catch.onboard.service import serve
from legged_catch.onboard.transport import UdpAddress, UdpEndpoint
from legged_catch.perception.event_io import Recording, write_npz
from legged_catch.perception.sources import open_event_source
from tests.onboard.test_runner import pose, state
from legged_catch.perception.dv_serve import free_port, start_server
from tests.perception.dv_streams import CAMERA_NAME, write_test_recording
from tests.perception.test_dv_calibration import camera_calibration, imu_calibration, write_calibration

LOOPBACK = UdpAddress("127.0.0.1", 0)


@pytest.fixture(scope="module")
def recording_path(tmp_path_factory) -> Path:
    return write_test_recording(tmp_path_factory.mktemp("dv") / "throw.aedat4")


def _drive(robot: UdpEndpoint, runner_port: int, metadata, seconds: float, until=lambda answers: False,
           origin: float | None = None):
    """A robot on wall-clock time since ``origin``: a pose and a state every ~10 ms; returns the answers."""
    answers, started = [], time.monotonic()
    origin = started if origin is None else origin
    while time.monotonic() - started < seconds and not until(answers):
        t_us = int((time.monotonic() - origin) * 1e6)
        robot.sock.sendto(pose(t_us), ("127.0.0.1", runner_port))
        robot.sock.sendto(state(t_us, metadata), ("127.0.0.1", runner_port))
        answers += [decode(d)[1] for d in robot.receive(0.01)]
    return answers


def _assert_safe(answers, metadata):
    targets = np.array([a.joint_pos_target for a in answers])
    assert np.isfinite(targets).all()
    assert (targets >= np.array(metadata.joint_pos_lower) - 1e-6).all()
    assert (targets <= np.array(metadata.joint_pos_upper) + 1e-6).all()


def test_cli_runs_on_a_recording_end_to_end(recording_path, policy_path, metadata, tmp_path):
    """Recording -> source -> frontend with a DV calibration -> policy -> targets over UDP; stance after its end."""
    calibration = write_calibration(tmp_path / "calibration.json", [camera_calibration()], [imu_calibration()])
    stats_path = tmp_path / "stats.json"
    with UdpEndpoint(LOOPBACK) as robot:
        process = subprocess.Popen(
            [sys.executable, "-m", "legged_catch.onboard", "--policy", str(policy_path), "--events", str(recording_path),
             "--calibration", str(calibration), "--bind", "127.0.0.1:0", "--robot", f"127.0.0.1:{robot.address.port}",
             "--duration-s", "2.5", "--stats-json", str(stats_path)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        banner = process.stdout.readline()
        assert "listening on 127.0.0.1:" in banner, process.communicate(timeout=30)
        runner_port = int(banner.split("listening on 127.0.0.1:")[1].split(",")[0])
        assert "events from" in process.stdout.readline()
        answers = _drive(robot, runner_port, metadata, 1.2)
        out, err = process.communicate(timeout=30)
    assert process.returncode == 0 and "Traceback" not in err, err
    stats = json.loads(stats_path.read_text())
    reference_packets = 400  # 400 ms of events in 1 ms packets, and 400 IMU samples
    assert stats["received"]["EventBatch"] == reference_packets and stats["received"]["ImuSample"] == reference_packets
    assert stats["dropped"] == {} and stats["timing"]["frontend_update"]["count"] > 0
    flags = [a.flags for a in answers]
    live = [i for i, f in enumerate(flags) if f == TargetFlags.NONE]
    assert len(live) >= 5  # the policy ran while the recording played ...
    assert flags[live[-1] + 1:] and set(flags[live[-1] + 1:]) == {TargetFlags.HOLDING_STANCE}  # ... then the stance
    assert stats["held_stance"]["events_stale"] > 0 and "the recording has ended" in err
    _assert_safe(answers, metadata)


def test_a_stream_that_stops_holds_the_stance_and_reconnects(recording_path, policy_path, metadata):
    events_port, imu_port = free_port(), free_port()
    first = start_server(recording_path, events_port, imu_port, stop_after=300, realtime=True, linger_s=0.2)
    second = None
    source = open_event_source(f"tcp://127.0.0.1:{events_port}?imu={imu_port}")
    config = RunnerConfig(sensors_from_robot=False, T_base_camera=mjcf_camera_mount(), events_timeout_s=0.1)
    runner = OnboardRunner(OnnxPolicy(policy_path), NullEstimator(), config)
    stop = threading.Event()
    with UdpEndpoint(LOOPBACK) as robot, UdpEndpoint(LOOPBACK) as runner_socket:
        runner_socket.peer = robot.address
        thread = threading.Thread(target=serve, args=(runner, runner_socket, 1.0, 30.0, stop.is_set),
                                  kwargs={"feed": EventFeed(source, runner)})
        thread.start()
        try:
            port, origin = runner_socket.address.port, time.monotonic()
            # The first stream: answers turn live, then the stance once it stops and the source lets it go.
            before = _drive(robot, port, metadata, 15.0, until=lambda a: not source.connected, origin=origin)
            first.wait(timeout=20)
            silent = _drive(robot, port, metadata, 0.3, origin=origin)
            second = start_server(recording_path, events_port, imu_port, realtime=True)
            after = _drive(robot, port, metadata, 15.0, origin=origin,
                           until=lambda a: sum(x.flags == TargetFlags.NONE for x in a) >= 5)
        finally:
            stop.set()
            thread.join(timeout=10)
            source.close()
            for writer in (first, second):
                if writer is not None:
                    writer.kill()
                    writer.wait()
    assert TargetFlags.NONE in [a.flags for a in before]
    assert silent and all(a.flags == TargetFlags.HOLDING_STANCE for a in silent)
    assert sum(a.flags == TargetFlags.NONE for a in after) >= 5 and source.connections == 2
    assert runner.holds["events_stale"] >= len(silent) and runner.drops.counts == {}
    _assert_safe(before + silent + after, metadata)


def _error_line(capsys, *argv: str) -> str:
    assert main(list(argv)) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    return lines[0]


def test_cli_refusals_are_one_line(policy_path, recording_path, tmp_path, capsys):
    policy = ("--policy", str(policy_path))
    assert _error_line(capsys, *policy, "--events", "dv-camera").startswith("error: dv-camera: no DV camera found on USB")
    port = free_port()
    assert _error_line(capsys, *policy, "--events", f"tcp://127.0.0.1:{port}") == (
        f"error: tcp://127.0.0.1:{port}: cannot connect to the event stream: connect: Connection refused")
    small = write_calibration(tmp_path / "small.json", [camera_calibration(resolution=(320, 240))])
    assert "the stream's events are 640x480, the camera calibration is 320x240" in _error_line(
        capsys, *policy, "--events", str(recording_path), "--calibration", str(small))
    t_us = np.arange(0, 1000, 10)
    write_npz(tmp_path / "no_imu.npz", Recording(x=t_us % 640, y=t_us % 480, t_us=t_us, p=t_us % 2, width=640, height=480))
    assert "the stream has no IMU, which the frontend's motion compensation needs" in _error_line(
        capsys, *policy, "--events", str(tmp_path / "no_imu.npz"))
    other = write_calibration(tmp_path / "other.json", [camera_calibration("DVXplorer_OTHER")])
    events_port = free_port()
    writer = start_server(recording_path, events_port)
    try:  # the stream's camera (from DV) has no entry in the calibration file
        assert f"no calibration for camera '{CAMERA_NAME}'" in _error_line(
            capsys, *policy, "--events", f"tcp://127.0.0.1:{events_port}", "--calibration", str(other),
            "--estimator", "none")
    finally:
        writer.kill()
        writer.wait()
    assert "camera mount file not found" in _error_line(
        capsys, *policy, "--events", str(recording_path), "--camera-mount", str(tmp_path / "mount.json"))
    assert _error_line(capsys, *policy, "--noise-filter-support", "-1") == "error: min_support must be >= 0, got -1"
    assert _error_line(capsys, *policy, "--acquisition-open-px", "-1") == "error: acquisition_open_px must be >= 0 (0: off), got -1"
