"""A short closed-loop episode on the CPU: sim robot <-> UDP <-> onboard runner, end to end."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from legged_catch import RESOURCES_DIR
from legged_catch.actuators import make_actuator
from legged_catch.onboard.estimators import NullEstimator
from legged_catch.onboard.linear_policy import write_linear_policy
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.policy_metadata import PolicyMetadata
from legged_catch.onboard.runner import OnboardRunner
from legged_catch.onboard.service import serve
from legged_catch.onboard.transport import UdpAddress, UdpEndpoint
from legged_catch.simrobot.bridge import LockstepBridge
from legged_catch.simrobot.net_ring import NetRing
from legged_catch.simrobot.robot import MujocoRobot

MJCF = RESOURCES_DIR / "robots/anymal_c/anymal_c.xml"
GRAVITY = np.array([0.0, 0.0, -9.81])


class StraightBall:
    """Released at ``t0`` from ``start``, reaching ``aim`` after ``flight_s`` (no drag)."""

    def __init__(self, start, aim, t0: float, flight_s: float):
        self.start, self.t0 = np.asarray(start, float), t0
        self.velocity = (np.asarray(aim) - self.start - 0.5 * GRAVITY * flight_s**2) / flight_s

    def position(self, t: float) -> np.ndarray:
        dt = max(t - self.t0, 0.0)
        return self.start + self.velocity * dt + 0.5 * GRAVITY * dt**2


@pytest.fixture
def loop(tmp_path):
    metadata = PolicyMetadata()
    runner = OnboardRunner(OnnxPolicy(write_linear_policy(tmp_path / "stand.onnx", metadata)), NullEstimator())
    robot = MujocoRobot(MJCF, metadata.joint_names, make_actuator("pd", 1, 12, "cpu"))
    robot.reset(np.asarray(metadata.default_joint_pos), time_s=0.0)
    stop = threading.Event()
    with UdpEndpoint(UdpAddress()) as sim_socket, UdpEndpoint(UdpAddress()) as runner_socket:
        sim_socket.peer, runner_socket.peer = runner_socket.address, sim_socket.address
        thread = threading.Thread(target=serve, args=(runner, runner_socket, 1.0, 60.0, stop.is_set))
        thread.start()
        try:
            yield runner, robot, LockstepBridge(robot, sim_socket, metadata.control_dt, NetRing(metadata.net_offset_b))
        finally:
            stop.set()
            thread.join(timeout=5)


def test_standing_episode_and_ring_catch(loop):
    runner, robot, bridge = loop
    settle = bridge.run(0.6)
    assert settle.missed_answers == 0 and settle.control_steps == 30 and not settle.fell
    net_world = robot.T_world_base[:3, :3] @ np.array([0, 0, 0.5]) + robot.T_world_base[:3, 3]
    t0 = robot.data.time
    hit = bridge.run(1.0, ball=StraightBall(net_world + [4.0, 0.05, 0.3], net_world + [0, 0.05, 0], t0, 0.5))
    t1 = robot.data.time
    miss = bridge.run(1.0, ball=StraightBall(net_world + [4.0, 0.4, 0.3], net_world + [0, 0.4, 0], t1, 0.5))
    assert hit.caught and hit.crossing_distance_m == pytest.approx(0.05, abs=0.02)
    assert not miss.caught and miss.crossing_distance_m == pytest.approx(0.4, abs=0.03)
    assert runner.drops.total == 0 and runner.holds["pose_stale"] == 0
    assert robot.data.xpos[robot.base_body, 2] > 0.4
