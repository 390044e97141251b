"""The closed loop in one test process: the runner's UDP service in a thread, the sim robot here."""

from __future__ import annotations

import contextlib
import threading

import numpy as np
import pytest

from legged_catch import RESOURCES_DIR
from legged_catch.actuators import make_actuator
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.policy_metadata import PolicyMetadata
from legged_catch.onboard.runner import OnboardRunner, RunnerConfig
from legged_catch.onboard.service import serve
from legged_catch.onboard.transport import UdpAddress, UdpEndpoint
from legged_catch.simrobot.bridge import LockstepBridge
from legged_catch.simrobot.net_ring import NetRing
from legged_catch.simrobot.robot import MujocoRobot

MJCF = RESOURCES_DIR / "robots/anymal_c/anymal_c.xml"


@contextlib.contextmanager
def closed_loop(policy_path, estimator, state_timeout_s: float = 1.0, actuator: str = "pd",
                config: RunnerConfig = RunnerConfig()):
    """Yield (runner, robot, bridge) with the robot standing at t = 0; stops the runner after."""
    metadata = PolicyMetadata()
    runner = OnboardRunner(OnnxPolicy(policy_path), estimator, config)
    robot = MujocoRobot(MJCF, metadata.joint_names, make_actuator(actuator, 1, 12, "cpu"))
    robot.reset(np.asarray(metadata.default_joint_pos), time_s=0.0)
    stop = threading.Event()
    with UdpEndpoint(UdpAddress()) as sim_socket, UdpEndpoint(UdpAddress()) as runner_socket:
        sim_socket.peer, runner_socket.peer = runner_socket.address, sim_socket.address
        thread = threading.Thread(target=serve, args=(runner, runner_socket, state_timeout_s, 120.0, stop.is_set))
        thread.start()
        try:
            yield runner, robot, LockstepBridge(robot, sim_socket, metadata.control_dt, NetRing(metadata.net_offset_b))
        finally:
            stop.set()
            thread.join(timeout=5)


@pytest.fixture
def mjcf_model():
    import mujoco

    return mujoco.MjModel.from_xml_path(str(MJCF))
