"""A live event source into the runner: its clock, the IMU calibration, the mount, staleness and refusals."""

from __future__ import annotations

import json

import numpy as np
import pytest

from legged_catch.onboard.camera_mount import mjcf_camera_mount, read_camera_mount_json
from legged_catch.onboard.event_feed import EventFeed, check_source
from legged_catch.onboard.messages import EventBatch, ImuSample, TargetFlags, encode
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.runner import OnboardRunner, RunnerConfig
from legged_catch.perception import CameraModel
from legged_catch.perception.dv_calibration import ImuToCamera
from legged_catch.perception.events import make_event_packet, make_imu_packet
from legged_catch.perception.sources import EventSource, EventSourceError
from tests.onboard.test_runner import pose, state

CAMERA_T0_US = 1_766_000_000_000_000
LIVE = RunnerConfig(sensors_from_robot=False, T_base_camera=mjcf_camera_mount(), events_timeout_s=0.1)


class RecordingEstimator:
    """Keeps what the runner pushes into the frontend."""

    def __init__(self):
        self.events, self.imu, self.poses = [], [], []

    def push_events(self, x, y, t_us, p):
        self.events.append((np.array(x), np.array(t_us), np.array(p)))

    def push_imu(self, t_us, gyro, acc):
        self.imu.append((t_us, np.array(gyro), np.array(acc)))

    def push_pose(self, t_us, T_world_camera, T_world_base):
        self.poses.append((T_world_camera, T_world_base))

    def update(self, t_us):
        return None

    def reset(self):
        pass


class ScriptedSource(EventSource):
    """Hands out the packets it is given, one list per poll."""

    def __init__(self, polls, resolution=(640, 480), has_imu=True):
        self.polls, self.resolution, self.has_imu = list(polls), resolution, has_imu

    def poll(self):
        return self.polls.pop(0) if self.polls else []


def _events(t_us):
    t_us = np.asarray(t_us, np.int64)
    return make_event_packet(np.full(len(t_us), 3), np.full(len(t_us), 4), t_us, np.ones(len(t_us), np.int8), 640, 480)


def _imu(t_us, gyro=(1.0, 0.0, 0.0)):
    return make_imu_packet(np.array([t_us]), np.array([gyro]), np.array([[0.0, 9.8, 0.0]]))


@pytest.fixture
def runner_and_estimator(policy_path):
    estimator = RecordingEstimator()
    return OnboardRunner(OnnxPolicy(policy_path), estimator, LIVE), estimator


def test_camera_clock_is_moved_onto_robot_time(runner_and_estimator):
    runner, estimator = runner_and_estimator
    source = ScriptedSource([[_events([CAMERA_T0_US, CAMERA_T0_US + 500]), _imu(CAMERA_T0_US + 800)],
                             [_events([CAMERA_T0_US + 1000])]])
    feed = EventFeed(source, runner, ImuToCamera(np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), 300))
    assert feed.pump(None) == 0 and len(source.polls) == 2  # nothing is read before the robot's time is known
    assert feed.pump(50_000) == 2  # the newest event maps to robot time now
    assert feed.pump(60_000) == 1
    assert [t.tolist() for _, t, _ in estimator.events] == [[49_500, 50_000], [50_500]]
    (t_imu, gyro, acc), = estimator.imu
    assert t_imu == 50_000 + 800 - 500 - 300  # then the calibration's IMU clock offset
    np.testing.assert_allclose(gyro, [0.0, 1.0, 0.0])
    np.testing.assert_allclose(acc, [-9.8, 0.0, 0.0])
    assert estimator.events[0][2].tolist() == [1, 1]


def test_a_fixed_offset_and_a_new_clock_after_a_reconnection(runner_and_estimator):
    runner, estimator = runner_and_estimator
    source = ScriptedSource([[_events([1000])], [_events([2000])], [_imu(5)], [_imu(8), _events([10])]])
    feed = EventFeed(source, runner, time_offset_us=7)
    feed.pump(99)
    assert estimator.events[-1][1].tolist() == [1007]
    auto = EventFeed(source, runner)
    auto.pump(1_000_000)
    source.connections = 2  # the stream came back, maybe with another clock
    assert auto.pump(1_500_000) == 0  # IMU before the new connection's first events cannot be placed
    auto.pump(2_000_000)
    assert [t.tolist() for _, t, _ in estimator.events] == [[1007], [1_000_000], [2_000_000]]
    assert [t for t, _, _ in estimator.imu] == [2_000_000 - 2]


def test_live_runner_takes_the_camera_from_the_mount_and_ignores_robot_events(runner_and_estimator, metadata):
    runner, estimator = runner_and_estimator
    runner.handle(pose(0))
    T_world_camera, T_world_base = estimator.poses[-1]
    np.testing.assert_allclose(T_world_camera, T_world_base @ mjcf_camera_mount())
    runner.handle(encode(EventBatch(0, np.array([1], np.uint16), np.array([1], np.uint16), np.array([0]),
                                    np.array([1], np.uint8)), 0))
    runner.handle(encode(ImuSample(0, np.zeros(3), np.zeros(3)), 0))
    assert runner.drops.counts == {"sensor_from_robot": 2} and estimator.events == [] and estimator.imu == []


def test_stance_while_the_events_are_stale(runner_and_estimator, metadata):
    runner, _ = runner_and_estimator
    feed = EventFeed(ScriptedSource([[_events([CAMERA_T0_US])]]), runner)
    answers = []
    for t in range(0, 400_000, 20_000):
        runner.handle(pose(t))
        if t == 100_000:
            feed.pump(t)  # one packet of events, then the camera goes quiet
        answers.append(runner.handle(state(t, metadata)))
    flags = [a.flags for a in answers]
    assert flags[:5] == [TargetFlags.HOLDING_STANCE] * 5  # no events yet
    assert flags[5:11] == [TargetFlags.NONE] * 6  # events at most 0.1 s old
    assert flags[11:] == [TargetFlags.HOLDING_STANCE] * 9
    assert runner.holds["events_stale"] == 14
    assert all(np.allclose(a.joint_pos_target, metadata.default_joint_pos) for a in answers[11:])


def test_sources_the_frontend_cannot_use_are_refused():
    camera = CameraModel.dvxplorer_reference()
    with pytest.raises(EventSourceError, match=r"^tcp://x:1: the stream's events are 346x260, the camera calibration "
                                               r"is 640x480 \(give the camera's --calibration\)$"):
        check_source(ScriptedSource([], resolution=(346, 260)), "tcp://x:1", camera, needs_imu=False)
    with pytest.raises(EventSourceError, match="the stream has no IMU, which the frontend's motion compensation needs"):
        check_source(ScriptedSource([], has_imu=False), "tcp://x:1", camera, needs_imu=True)
    check_source(ScriptedSource([], resolution=None, has_imu=False), "ev.txt", camera, needs_imu=False)


def test_camera_mount_json(tmp_path):
    mount = mjcf_camera_mount()
    assert mount[:3, 3].tolist() == pytest.approx([0.41, 0.0, 0.06])
    assert np.degrees(np.arctan2(mount[2, 2], mount[0, 2])) == pytest.approx(20.0, abs=1e-3)  # pitched up 20 deg
    (tmp_path / "mount.json").write_text(json.dumps({"T_base_camera": mount.tolist()}))
    np.testing.assert_allclose(read_camera_mount_json(tmp_path / "mount.json"), mount)
    (tmp_path / "bare.json").write_text(json.dumps(mount.tolist()))
    np.testing.assert_allclose(read_camera_mount_json(tmp_path / "bare.json"), mount)
    bad = np.eye(4)
    bad[0, 0] = 2.0
    (tmp_path / "bad.json").write_text(json.dumps(bad.tolist()))
    with pytest.raises(ValueError, match=r"bad.json: T_base_camera rotation block is not a proper rotation"):
        read_camera_mount_json(tmp_path / "bad.json")
    (tmp_path / "short.json").write_text("[[1, 0], [0, 1]]")
    with pytest.raises(ValueError, match=r"short.json: T_base_camera must be a 4x4"):
        read_camera_mount_json(tmp_path / "short.json")
    with pytest.raises(FileNotFoundError, match="camera mount file not found"):
        read_camera_mount_json(tmp_path / "missing.json")
