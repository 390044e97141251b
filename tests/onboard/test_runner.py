"""The control core: rates, target latching, drops and the stance on bad or stale input."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pytest

from legged_catch.onboard.linear_policy import write_linear_policy
from legged_catch.onboard.messages import (
    EventBatch,
    JointTargets,
    Pose,
    RobotState,
    TargetFlags,
    encode,
)
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.policy_metadata import ObservationTerm, PolicyMetadata, PolicyMetadataError
from legged_catch.onboard.net_target import NetTargetConfig
from legged_catch.onboard.runner import OnboardRunner, RunnerConfig

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
# The scripted estimators below report a constant 0.4 s to impact; these runner tests exercise the
# settled-median latch without the time window (tests/onboard/test_net_target.py covers the window).
ANY_TIME_LATCH = RunnerConfig(target=NetTargetConfig(stable_latch_within_s=None))


@dataclass
class Estimate:
    impact_point_base: np.ndarray | None
    time_to_impact_s: float | None


class ScriptedEstimator:
    """Sees a ball from ``ball_from_us`` on: impact point (0, 0.3, 0.6) in the base, 0.4 s away."""

    def __init__(self, ball_from_us: int | None = None):
        self.ball_from_us = ball_from_us
        self.updates: list[int] = []
        self.events = 0
        self.resets = 0

    def push_events(self, x, y, t_us, p):
        self.events += len(x)

    def push_imu(self, t_us, gyro, acc):
        pass

    def push_pose(self, t_us, T_world_camera, T_world_base):
        pass

    def update(self, t_us):
        self.updates.append(t_us)
        if self.ball_from_us is not None and t_us >= self.ball_from_us:
            return Estimate(np.array([0.0, 0.3, 0.6]), 0.4)
        return Estimate(None, None)

    def reset(self):
        self.resets += 1


def state(t_us: int, metadata, **overrides) -> bytes:
    fields = dict(quat_world_base=IDENTITY, base_lin_vel_b=np.zeros(3), base_ang_vel_b=np.zeros(3),
                  joint_pos=np.asarray(metadata.default_joint_pos), joint_vel=np.zeros(12))
    fields.update(overrides)
    return encode(RobotState(t_us, **fields), 0)


def pose(t_us: int, base_pos=(0.0, 0.0, 0.6)) -> bytes:
    return encode(Pose(t_us, np.asarray(base_pos), IDENTITY, np.array([0.3, 0, 0.7]), IDENTITY), 0)


def run_steps(runner, metadata, t_end_us: int, step_us: int = 5000, t_start_us: int = 0) -> list[JointTargets]:
    """Feed a pose and a state every ``step_us``, like the robot's 200 Hz state stream."""
    answers = []
    for t in range(t_start_us, t_end_us, step_us):
        runner.handle(pose(t))
        answer = runner.handle(state(t, metadata))
        if answer is not None:
            answers.append(answer)
    return answers


@pytest.fixture
def runner(policy_path):
    return OnboardRunner(OnnxPolicy(policy_path), ScriptedEstimator(ball_from_us=200_000), ANY_TIME_LATCH)


def test_policy_at_50_hz_and_frontend_at_100_hz(runner, metadata):
    answers = run_steps(runner, metadata, 400_000)
    assert [a.t_us for a in answers] == list(range(0, 400_000, 20_000))
    assert runner.estimator.updates == list(range(0, 400_000, 10_000))


def test_target_is_nominal_before_the_throw_then_latched(runner, metadata):
    answers = run_steps(runner, metadata, 400_000)
    before = [a for a in answers if a.t_us < 200_000]
    assert all(np.allclose(a.net_target_b, metadata.net_offset_b) and a.flags == TargetFlags.NONE for a in before)
    # Estimates from 200 ms on: settled for 3 updates at 230 ms; the next policy step is at 240 ms.
    latched = [a for a in answers if a.flags & TargetFlags.TARGET_LATCHED]
    assert latched[0].t_us == 240_000 and runner.target.latch_t_us == 230_000
    np.testing.assert_allclose(latched[0].net_target_b, [0.0, 0.3, 0.6])
    assert all(np.all(np.isfinite(a.joint_pos_target)) for a in answers)


def test_jumping_estimates_never_latch(policy_path, metadata):
    class Jumping(ScriptedEstimator):
        def update(self, t_us):
            return Estimate(np.array([0.0, 0.3, 0.6 + 0.1 * (t_us // 10_000 % 2)]), 0.4)

    runner = OnboardRunner(OnnxPolicy(policy_path), Jumping())
    answers = run_steps(runner, metadata, 400_000)
    assert not runner.target.latched and all(np.allclose(a.net_target_b, metadata.net_offset_b) for a in answers)


@dataclass
class CountedEstimate:
    impact_point_base: np.ndarray | None
    time_to_impact_s: float | None
    detections: np.ndarray


@pytest.mark.parametrize("point, detections_per_update, latches", [
    ((0.0, 0.3, 0.6), 1, True),  # a new detection every update, the median settled: latch
    ((0.0, 0.3, 0.6), 0, False),  # the median stands still because nothing new arrives: no latch
    ((0.0, 3.0, 0.6), 1, False),  # 3 m beside the net: not a catchable throw
])
def test_latch_needs_new_detections_and_a_plausible_point(policy_path, metadata, point, detections_per_update, latches):
    class Counting(ScriptedEstimator):
        def update(self, t_us):
            count = 5 + detections_per_update * len(self.updates)
            self.updates.append(t_us)
            return CountedEstimate(np.array(point), 0.4, np.zeros((count, 3)))

    runner = OnboardRunner(OnnxPolicy(policy_path), Counting(), ANY_TIME_LATCH)
    run_steps(runner, metadata, 200_000)
    assert runner.target.latched is latches


def test_latch_commits_when_the_impact_is_near_even_if_unsettled(policy_path, metadata):
    class Closing(ScriptedEstimator):
        """A jumping median (never settled) whose impact comes closer: 0.5 s away at 0 ms."""

        def update(self, t_us):
            self.updates.append(t_us)
            jump = 0.1 * (len(self.updates) % 2)
            return CountedEstimate(np.array([0.0, 0.3, 0.6 + jump]), 0.5 - t_us * 1e-6, np.zeros((len(self.updates), 3)))

    runner = OnboardRunner(OnnxPolicy(policy_path), Closing())
    run_steps(runner, metadata, 400_000)
    assert runner.target.latch_t_us == 210_000  # the first update with less than 0.3 s to go


def test_latch_commits_to_the_last_estimate_after_the_frontend_lost_the_ball(policy_path, metadata):
    class Losing(ScriptedEstimator):
        """Two jumping estimates at 0 and 10 ms (impact 0.5 s away), then the ball is lost."""

        def update(self, t_us):
            self.updates.append(t_us)
            if t_us > 10_000:
                return CountedEstimate(None, None, np.zeros((0, 3)))
            return CountedEstimate(np.array([0.0, 0.3, 0.6 + t_us * 1e-5]), 0.5 - t_us * 1e-6, np.zeros((len(self.updates), 3)))

    runner = OnboardRunner(OnnxPolicy(policy_path), Losing())
    answers = run_steps(runner, metadata, 400_000)
    assert runner.target.latch_t_us == 210_000  # impact predicted at 500 ms, under 0.3 s away from 210 ms on
    latched = [a for a in answers if a.flags & TargetFlags.TARGET_LATCHED]
    np.testing.assert_allclose(latched[0].net_target_b, [0.0, 0.3, 0.7])


def test_latched_target_stays_put_in_the_world_while_the_base_moves(runner, metadata):
    run_steps(runner, metadata, 240_000)
    runner.handle(pose(240_000, base_pos=(0.0, 0.1, 0.6)))  # the base stepped 10 cm left
    answer = runner.handle(state(240_000, metadata))
    np.testing.assert_allclose(answer.net_target_b, [0.0, 0.2, 0.6])


def test_target_released_after_the_predicted_impact(runner, metadata):
    answers = run_steps(runner, metadata, 2_000_000)
    # Latched at 230 ms with impact 0.4 s later and a 1 s hold: released at 1.63 s, relatched at 1.66 s.
    released = [a.t_us for a in answers if 1_600_000 <= a.t_us < 1_700_000 and not a.flags & TargetFlags.TARGET_LATCHED]
    assert released == [1_640_000] and runner.target.latch_count == 2
    assert runner.estimator.resets == 1  # the released throw is forgotten by the frontend


def test_malformed_and_out_of_order_messages_are_dropped_and_logged(runner, metadata, caplog):
    run_steps(runner, metadata, 100_000)
    with caplog.at_level(logging.WARNING, logger="legged_catch.onboard"):
        assert runner.handle(b"garbage") is None
        assert runner.handle(state(50_000, metadata)) is None  # older than the last state
        assert runner.handle(pose(10_000)) is None
    assert runner.drops.counts == {"malformed": 1, "out_of_order": 2}
    assert "dropped (out_of_order" in caplog.text and "RobotState at t=50000 us is not after" in caplog.text
    later = run_steps(runner, metadata, 200_000, t_start_us=100_000)
    assert later and all(np.all(np.isfinite(a.joint_pos_target)) for a in later)


def test_events_outside_the_sensor_or_unsorted_are_dropped(runner, metadata):
    ok = EventBatch(1000, np.array([10], np.uint16), np.array([10], np.uint16), np.array([1000]), np.array([1], np.uint8))
    off_sensor = EventBatch(2000, np.array([700], np.uint16), np.array([10], np.uint16), np.array([2000]), np.array([1], np.uint8))
    unsorted = EventBatch(3000, np.array([1, 2], np.uint16), np.array([1, 2], np.uint16), np.array([3500, 3000]),
                          np.array([1, 1], np.uint8))
    for batch in (ok, off_sensor, unsorted):
        runner.handle(encode(batch, 0))
    assert runner.estimator.events == 1 and runner.drops.counts == {"malformed": 2}


def test_stale_pose_holds_the_stance(runner, metadata):
    run_steps(runner, metadata, 100_000)
    answer = None
    for t in range(100_000, 200_000, 20_000):  # states keep coming, odometry stopped at 95 ms
        answer = runner.handle(state(t, metadata)) or answer
    assert answer.flags == TargetFlags.HOLDING_STANCE
    np.testing.assert_allclose(answer.joint_pos_target, metadata.default_joint_pos)
    assert runner.holds["pose_stale"] > 0


def test_bad_quaternion_holds_the_stance(runner, metadata):
    runner.handle(pose(0))
    answer = runner.handle(state(0, metadata, quat_world_base=np.array([2.0, 0, 0, 0])))
    assert answer.flags == TargetFlags.HOLDING_STANCE and runner.drops.counts["bad_state"] == 1


def test_nan_policy_output_never_reaches_the_robot(tmp_path, metadata):
    weight = np.zeros((metadata.obs_size, metadata.num_joints))
    weight[0, 0] = np.nan
    runner = OnboardRunner(OnnxPolicy(write_linear_policy(tmp_path / "nan.onnx", metadata, weight=weight)),
                           ScriptedEstimator())
    answers = run_steps(runner, metadata, 100_000)
    assert answers and all(a.flags == TargetFlags.HOLDING_STANCE for a in answers)
    assert all(np.allclose(a.joint_pos_target, metadata.default_joint_pos) for a in answers)
    assert runner.drops.counts["bad_action"] == len(answers)


def test_targets_are_clamped_to_the_joint_limits(tmp_path, metadata):
    runner = OnboardRunner(OnnxPolicy(write_linear_policy(tmp_path / "big.onnx", metadata, bias=np.full(12, 50.0))),
                           ScriptedEstimator())
    (answer, *_) = run_steps(runner, metadata, 20_000)
    np.testing.assert_allclose(answer.joint_pos_target, metadata.joint_pos_upper)


def test_previous_action_feeds_back_into_the_observation(tmp_path, metadata):
    bias = np.linspace(-0.2, 0.2, 12)
    policy = OnnxPolicy(write_linear_policy(tmp_path / "bias.onnx", metadata, bias=bias))
    runner = OnboardRunner(policy, ScriptedEstimator())
    run_steps(runner, metadata, 20_000)
    np.testing.assert_allclose(runner.previous_action, bias, rtol=1e-6)


def test_policy_asking_for_an_unknown_term_is_refused_at_start(tmp_path):
    odd = PolicyMetadata(observation=PolicyMetadata().observation + (ObservationTerm("foot_contacts", 4),))
    policy = OnnxPolicy(write_linear_policy(tmp_path / "odd.onnx", odd))
    with pytest.raises(PolicyMetadataError, match=r"cannot provide: \['foot_contacts'\]"):
        OnboardRunner(policy, ScriptedEstimator())


class Refining(ScriptedEstimator):
    """First settles at (0, 0.3, 0.6), then from 300 ms on at a better (0, 0.4, 0.6); a new detection per update."""

    def update(self, t_us):
        self.updates.append(t_us)
        if t_us < 200_000:
            return CountedEstimate(None, None, np.zeros((0, 3)))
        point = [0.0, 0.3, 0.6] if t_us < 300_000 else [0.0, 0.4, 0.6]
        return CountedEstimate(np.array(point), 0.5, np.zeros((len(self.updates), 3)))


@pytest.mark.parametrize("refine, until_s, final_y", [(True, 0.0, 0.4), (False, 0.0, 0.3), (True, 0.55, 0.3)])
def test_latched_target_follows_a_median_that_settles_again(policy_path, metadata, refine, until_s, final_y):
    """Until ``refine_until_s`` before the impact (the Refining estimator's impact is always 0.5 s away)."""
    target = NetTargetConfig(refine_while_latched=refine, stable_latch_within_s=None, refine_until_s=until_s)
    runner = OnboardRunner(OnnxPolicy(policy_path), Refining(), RunnerConfig(target=target))
    answers = run_steps(runner, metadata, 400_000)
    latched = [a for a in answers if a.flags & TargetFlags.TARGET_LATCHED]
    np.testing.assert_allclose(latched[0].net_target_b, [0.0, 0.3, 0.6])  # the first settled point, at 230 ms
    np.testing.assert_allclose(latched[-1].net_target_b, [0.0, final_y, 0.6])
    assert runner.target.latch_count == 1 and runner.target.latch_t_us == 230_000
    # The jump itself is not settled: the point moves only after 3 more updates agree (330 ms).
    moved = [a.t_us for a in latched if a.net_target_b[1] > 0.35]
    assert moved == ([340_000, 360_000, 380_000] if final_y == 0.4 else [])


@pytest.mark.parametrize("latency_ms", [0, 10, 30])
def test_an_estimate_acts_exactly_the_latency_after_its_update(policy_path, metadata, latency_ms):
    config = RunnerConfig(estimate_latency_s=latency_ms / 1e3, target=NetTargetConfig(stable_latch_within_s=None))
    runner = OnboardRunner(OnnxPolicy(policy_path), ScriptedEstimator(ball_from_us=200_000), config)
    run_steps(runner, metadata, 400_000)
    # Settled by the update at 230 ms (see above); the runner learns it latency_ms later, with less time to go.
    assert runner.target.latch_t_us == 230_000 + 1000 * latency_ms
    assert runner.target.release_t_us == 230_000 + 400_000 + 1_000_000  # the impact itself has not moved


class SlowEstimator(ScriptedEstimator):
    """Takes 7 ms of (fake) wall time per update."""

    def __init__(self, clock, ball_from_us):
        super().__init__(ball_from_us)
        self.clock = clock

    def update(self, t_us):
        self.clock.now += 0.007
        return super().update(t_us)


def test_a_measured_latency_is_each_updates_own_compute_time(policy_path, metadata):
    clock = type("Clock", (), {"now": 0.0, "__call__": lambda self: self.now})()
    config = RunnerConfig(estimate_latency_s=None, target=NetTargetConfig(stable_latch_within_s=None))
    runner = OnboardRunner(OnnxPolicy(policy_path), SlowEstimator(clock, 200_000), config, clock=clock)
    run_steps(runner, metadata, 400_000)
    assert runner.target.latch_t_us == 237_000
    assert runner.timing["frontend_update"].summary()["mean_ms"] == pytest.approx(7.0)
