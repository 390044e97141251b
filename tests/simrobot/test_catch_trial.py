"""One throw through the whole loop: eventsim events -> UDP -> runner + frontend -> policy -> sim robot."""

from __future__ import annotations

import numpy as np
import pytest

from legged_catch.eventsim.simulator import SimulationConfig
from legged_catch.onboard.estimators import make_frontend
from legged_catch.onboard.linear_policy import write_linear_policy
from legged_catch.onboard.policy_metadata import PolicyMetadata
from legged_catch.simrobot.catch_trial import RecordedEvents, StaticEgoMotion, camera_config_for, run_trial
from tests.simrobot.conftest import closed_loop


class _Recording:
    events_t_us = np.array([0, 5, 10, 15])
    events_x = np.arange(4)
    events_y = np.arange(4)
    events_p = np.array([1, -1, 1, -1])


def test_recorded_events_stream_on_the_robot_clock():
    events = RecordedEvents(_Recording(), offset_us=1000)
    assert events.advance(1004, np.eye(4))[2].tolist() == [1000]
    x, _, t, p = events.advance(1010, np.eye(4))
    assert x.tolist() == [1, 2] and t.tolist() == [1005, 1010] and p.tolist() == [0, 1]


def test_static_ego_motion_repeats_the_pose():
    pose = np.eye(4)
    pose[2, 3] = 0.5
    assert StaticEgoMotion(pose).T_world_base(np.array([0.0, 0.1, 0.2])).shape == (3, 4, 4)


@pytest.mark.parametrize("events", ["live", "rehearsed"])
def test_one_throw_end_to_end(tmp_path, events):
    metadata = PolicyMetadata()
    policy = write_linear_policy(tmp_path / "stand.onnx", metadata)
    with closed_loop(policy, make_frontend(), state_timeout_s=30.0) as (runner, robot, bridge):
        config = SimulationConfig(camera=camera_config_for(robot))
        result = run_trial(bridge, robot, np.asarray(metadata.default_joint_pos), config, (10.0, 12.0), seed=2,
                           events=events)
    log = result.log
    assert 10.0 <= result.speed <= 12.0 and result.aim_deviation_m <= 0.6
    assert log.crossing_distance_m is not None and log.missed_answers == 0 and not log.fell
    assert runner.received["EventBatch"] > 0 and runner.timing["frontend_update"].count > 0
    assert runner.drops.total == 0 and not result.started_latched
    assert all(np.all(np.isfinite(target)) for target in log.net_targets_b)
    # The frontend saw the ball: it latched a target near the true impact point (an early latch of a fast throw:
    # 0.05 m with session 17's frontend, 0.17 m since its mask's pixel shift was fixed, docs/experiments/closed_loop.md).
    assert result.latched_target_error_m is not None and result.latched_target_error_m < 0.25
    # The runner's default strategy (refine_fast) moves the target of a throw latched near its impact as the
    # estimate improves: this throw's target ends nearer the impact than it latched (8 cm -> 1 cm when written; 17 cm -> 1 cm now), within the net's radius.
    assert result.crossing_target_error_m < min(result.latched_target_error_m + 0.02, 0.15)
    if events == "rehearsed":  # until the latch the robot retraced the rehearsal its events were rendered for
        assert log.replayed_steps > 0 and result.rehearsal_deviation_deg < 1e-9 and result.rehearsal_deviation_m < 1e-9
    else:
        assert log.replayed_steps == 0 and result.rehearsal_deviation_deg is None
    # The standing robot's net does not move: the ball crosses where it was aimed.
    assert abs(log.crossing_distance_m - result.aim_deviation_m) < 0.05


def test_an_unknown_event_mode_is_refused():
    with pytest.raises(ValueError, match=r"unknown event mode 'replayed'; known: \['blind', 'live', 'rehearsed'\]"):
        run_trial(None, None, np.zeros(12), SimulationConfig(), (5.0, 8.0), seed=0, events="replayed")
