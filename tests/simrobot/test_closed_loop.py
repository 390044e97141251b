"""A short closed-loop episode on the CPU: sim robot <-> UDP <-> onboard runner, end to end."""

from __future__ import annotations

import numpy as np
import pytest

from legged_catch.onboard.estimators import NullEstimator
from legged_catch.onboard.linear_policy import write_linear_policy
from legged_catch.onboard.policy_metadata import PolicyMetadata
from tests.simrobot.conftest import closed_loop

GRAVITY = np.array([0.0, 0.0, -9.81])


class StraightBall:
    """Released at ``t0`` from ``start``, reaching ``aim`` after ``flight_s`` (no drag)."""

    def __init__(self, start, aim, t0: float, flight_s: float):
        self.start, self.t0 = np.asarray(start, float), t0
        self.velocity = (np.asarray(aim) - self.start - 0.5 * GRAVITY * flight_s**2) / flight_s

    def position(self, t: float) -> np.ndarray:
        dt = max(t - self.t0, 0.0)
        return self.start + self.velocity * dt + 0.5 * GRAVITY * dt**2


@pytest.fixture(params=["pd", "net"])
def loop(tmp_path, request):
    policy = write_linear_policy(tmp_path / "stand.onnx", PolicyMetadata())
    with closed_loop(policy, NullEstimator(), actuator=request.param) as parts:
        yield parts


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
