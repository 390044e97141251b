"""The onboard control core: messages in, joint targets out, driven by the robot's clock.

Incoming datagrams feed the impact estimator (events, IMU, odometry) and the policy (robot
state). The estimator is updated on its own grid (100 Hz by default) whenever odometry or a state
passes the next grid time, and the runner acts on an estimate only once the frontend's compute
time has passed on that clock (estimate_delay.py); the policy answers a robot state once per
``control_dt``. All timing
comes from the messages' robot time, so the same core runs against the real robot and, in
lock-step, against a slower-than-real-time simulator. Anything wrong with an input is dropped and
logged; anything that would make the command unsafe yields the nominal stance instead.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import numpy as np

from legged_catch.onboard.estimate_delay import EstimateDelay
from legged_catch.onboard.frames import pose_matrix, projected_gravity
from legged_catch.onboard.health import LOG, DropLog, TimingStats
from legged_catch.onboard.messages import (
    EventBatch,
    ImuSample,
    JointTargets,
    MessageError,
    Pose,
    RobotState,
    TargetFlags,
    decode,
)
from legged_catch.onboard.net_target import NetTargetConfig, NetTargetSelector
from legged_catch.onboard.observation import ObservationBuilder, ObservationError
from legged_catch.onboard.policy_metadata import PolicyMetadata, PolicyMetadataError
from legged_catch.onboard.reach_gain import ReachGainConfig, commanded_target_b
from legged_catch.onboard.safety import SafetyClamp
from legged_catch.onboard.target_strategies import default_target_config


class ImpactEstimate(Protocol):
    impact_point_base: np.ndarray | None
    time_to_impact_s: float | None
    detections: np.ndarray  # (N, 3) detections of the current throw (optional: then every update is new)


class ImpactEstimator(Protocol):
    """What the runner needs from the event frontend (legged_catch.perception.Frontend)."""

    def push_events(self, x: np.ndarray, y: np.ndarray, t_us: np.ndarray, p: np.ndarray) -> None: ...

    def push_imu(self, t_us: int, gyro: np.ndarray, acc: np.ndarray) -> None: ...

    def push_pose(self, t_us: int, T_world_camera: np.ndarray, T_world_base: np.ndarray) -> None: ...

    def update(self, t_us: int) -> ImpactEstimate: ...

    def reset(self) -> None:
        """Forget the current throw (called when a latched target is released)."""


class Policy(Protocol):
    metadata: PolicyMetadata

    def __call__(self, obs: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class RunnerConfig:
    frontend_period_s: float = 0.01  # the paper's frontend runs at 100 Hz
    pose_timeout_s: float = 0.05  # robot time: odometry older than this at a policy step -> stance
    camera_width: int = 640  # DVXplorer
    camera_height: int = 480
    # Robot time between a frontend update and the runner acting on its estimate; None: the update's measured
    # wall time. 0 (at once) suits the robot, where the computing itself takes that time; a lock-step
    # simulator stops the robot's clock while the frontend computes, so it needs the time counted here.
    estimate_latency_s: float | None = 0.0
    target: NetTargetConfig = field(default_factory=default_target_config)  # the default strategy's
    reach_gain: ReachGainConfig = field(default_factory=ReachGainConfig)  # what the policy is asked for (reach_gain.py)
    # With a live event source (``--events``): events and IMU come from it, not from the robot;
    # the camera pose is the base pose times this mount (4x4 T_base_camera, OpenCV camera axes),
    # and events older than ``events_timeout_s`` (robot time) at a policy step give the stance.
    sensors_from_robot: bool = True
    T_base_camera: np.ndarray | None = None
    events_timeout_s: float | None = None


_US = 1_000_000
_TICK_TOLERANCE = 0.1  # a state this fraction of a period early still gets its policy step


@dataclass(frozen=True)
class PolicyInputs:
    """What one policy step knows: the robot's state, the net target and its impact time, the last action."""

    state: RobotState
    net_target_b: np.ndarray
    time_to_impact_s: float  # inf while no ball is latched
    previous_action: np.ndarray


# Where each observation term comes from.
TermSource = Callable[[PolicyInputs], np.ndarray]
TERM_SOURCES: dict[str, TermSource] = {
    "impact_point_b": lambda inputs: inputs.net_target_b,
    "time_to_impact": lambda inputs: np.array([inputs.time_to_impact_s]),
    "projected_gravity": lambda inputs: projected_gravity(inputs.state.quat_world_base),
    "base_lin_vel": lambda inputs: inputs.state.base_lin_vel_b,
    "base_ang_vel": lambda inputs: inputs.state.base_ang_vel_b,
    "dof_pos": lambda inputs: inputs.state.joint_pos,
    "dof_vel": lambda inputs: inputs.state.joint_vel,
    # legged_gym keeps the previous action after clip_actions, before action_scale.
    "actions": lambda inputs: inputs.previous_action,
}


class OnboardRunner:
    def __init__(self, policy: Policy, estimator: ImpactEstimator, config: RunnerConfig = RunnerConfig(),
                 clock: Callable[[], float] = time.perf_counter):
        meta = policy.metadata
        unknown = [t.name for t in meta.observation if t.name not in TERM_SOURCES]
        if unknown:
            raise PolicyMetadataError(f"policy asks for observation terms the runner cannot provide: {unknown}; "
                                      f"known: {list(TERM_SOURCES)}")
        self.policy, self.estimator, self.config, self.clock = policy, estimator, config, clock
        self.metadata = meta
        self.builder = ObservationBuilder(meta)
        self.safety = SafetyClamp(meta)
        self.target = NetTargetSelector(np.asarray(meta.net_offset_b), config.target)
        self.delay = EstimateDelay(config.estimate_latency_s)
        self.drops = DropLog()
        self.holds: Counter[str] = Counter()
        self.received: Counter[str] = Counter()
        self.timing = {name: TimingStats() for name in ("policy_step", "frontend_update", "handle")}
        self.previous_action = np.zeros(meta.num_joints)
        self._last_t: dict[type, int] = {}
        self._last_event_t_us: int | None = None
        self._transform_world_base: np.ndarray | None = None
        self._pose_t_us: int | None = None
        self._next_frontend_t_us: int | None = None
        self._last_answer_t_us: int | None = None
        self._control_period_us = int(round(meta.control_dt * _US))
        self._frontend_period_us = int(round(config.frontend_period_s * _US))
        self.last_state_t_us: int | None = None
        self._releases_seen = 0

    # ---- input ------------------------------------------------------------------------------
    def handle(self, datagram: bytes) -> JointTargets | None:
        """Process one datagram; returns the joint targets to send, if this was a policy step."""
        try:
            _, message = decode(datagram)
        except MessageError as err:
            self.drops.drop("malformed", str(err))
            return None
        if not self.config.sensors_from_robot and isinstance(message, (EventBatch, ImuSample)):
            self.drops.drop("sensor_from_robot", f"{type(message).__name__}: events and IMU come from the event source")
            return None
        return self.handle_message(message)

    def handle_message(self, message) -> JointTargets | None:
        """Process one decoded message (from the robot, or events and IMU from a live source)."""
        started = self.clock()
        try:
            kind = type(message).__name__
            previous_t_us = self._previous_t_us(message)
            if previous_t_us is not None and not self._in_order(message, previous_t_us):
                self.drops.drop("out_of_order", f"{kind} at t={message.t_us} us is not after t={previous_t_us} us")
                return None
            self._last_t[type(message)] = message.t_us
            self.received[kind] += 1
            return self._dispatch(message)
        finally:
            self.timing["handle"].record(self.clock() - started)

    def _previous_t_us(self, message) -> int | None:
        """The time a message must follow: the last event for events, the last of its type otherwise."""
        if isinstance(message, EventBatch):
            return self._last_event_t_us
        return self._last_t.get(type(message))

    @staticmethod
    def _in_order(message, previous_t_us: int) -> bool:
        # Events may start at the previous batch's last event time; other streams strictly increase.
        return message.t_us >= previous_t_us if isinstance(message, EventBatch) else message.t_us > previous_t_us

    def _dispatch(self, message) -> JointTargets | None:
        if isinstance(message, EventBatch):
            self._push_events(message)
        elif isinstance(message, ImuSample):
            self._call_estimator("push_imu", message.t_us, message.gyro, message.acc)
        elif isinstance(message, Pose):
            self._push_pose(message)
        elif isinstance(message, RobotState):
            return self._on_state(message)
        else:
            self.drops.drop("unexpected", f"{type(message).__name__} is not for the runner")
        return None

    def _push_events(self, batch: EventBatch) -> None:
        if len(batch.x) == 0:
            return
        if np.any(np.diff(batch.t_event_us) < 0):
            self.drops.drop("malformed", "event times inside a batch are not sorted")
            return
        if batch.x.max() >= self.config.camera_width or batch.y.max() >= self.config.camera_height:
            self.drops.drop("malformed", f"event pixel outside the {self.config.camera_width}x"
                                         f"{self.config.camera_height} sensor")
            return
        self._last_event_t_us = int(batch.t_event_us[-1])
        self._call_estimator("push_events", batch.x, batch.y, batch.t_event_us, batch.p)

    def _push_pose(self, pose: Pose) -> None:
        try:
            transform_world_base = pose_matrix(pose.pos_world_base, pose.quat_world_base)
            transform_world_camera = (pose_matrix(pose.pos_world_camera, pose.quat_world_camera)
                                      if self.config.T_base_camera is None
                                      else transform_world_base @ self.config.T_base_camera)
        except ValueError as err:
            self.drops.drop("malformed", f"POSE: {err}")
            return
        self._transform_world_base, self._pose_t_us = transform_world_base, pose.t_us
        self._call_estimator("push_pose", pose.t_us, transform_world_camera, transform_world_base)
        self._run_frontend_until(pose.t_us)

    def _call_estimator(self, method: str, *args) -> None:
        try:
            getattr(self.estimator, method)(*args)
        except ValueError as err:  # the frontend's input checks
            self.drops.drop("frontend_rejected", f"{method}: {err}")

    # ---- frontend grid --------------------------------------------------------------------------
    def _run_frontend_until(self, t_us: int) -> None:
        if self._next_frontend_t_us is None or t_us - self._next_frontend_t_us > 10 * self._frontend_period_us:
            self._next_frontend_t_us = t_us  # first update, or resynchronise after a long gap
        while self._next_frontend_t_us <= t_us:
            self._frontend_update(self._next_frontend_t_us)
            self._next_frontend_t_us += self._frontend_period_us
        self._act_on_estimates(t_us)

    def _frontend_update(self, t_us: int) -> None:
        started = self.clock()
        try:
            estimate = self.estimator.update(t_us)
        except Exception as err:  # a perception failure must not stop the control loop
            self.drops.drop("frontend_error", f"update({t_us}): {type(err).__name__}: {err}")
            estimate = None
        compute_s = self.clock() - started
        self.timing["frontend_update"].record(compute_s)
        if estimate is not None and self._transform_world_base is not None:
            detections = getattr(estimate, "detections", None)
            self.delay.push(t_us, compute_s, estimate.impact_point_base, estimate.time_to_impact_s,
                            None if detections is None else len(detections), self._transform_world_base)

    def _act_on_estimates(self, t_us: int) -> None:
        """Feed the target selector the estimates computed by now, at the time each became known."""
        for pending in self.delay.ready(t_us):
            waited_s = (pending.ready_t_us - pending.made_t_us) * 1e-6
            time_left_s = None if pending.time_to_impact_s is None else pending.time_to_impact_s - waited_s
            self.target.observe(pending.ready_t_us, pending.impact_point_base, time_left_s, pending.num_detections,
                                pending.transform_world_base)
            if self._forget_released_throw():
                break

    def _forget_released_throw(self) -> bool:
        """After a released latch the frontend must not keep the old throw's median (True: it was forgotten)."""
        if self.target.release_count == self._releases_seen:
            return False
        self._releases_seen = self.target.release_count
        self.estimator.reset()
        self.delay.clear()
        return True

    # ---- policy -------------------------------------------------------------------------------
    def _on_state(self, state: RobotState) -> JointTargets | None:
        self.last_state_t_us = state.t_us
        self._run_frontend_until(state.t_us)
        due = (self._last_answer_t_us is None
               or state.t_us - self._last_answer_t_us >= (1 - _TICK_TOLERANCE) * self._control_period_us)
        if not due:
            return None
        self._last_answer_t_us = state.t_us
        started = self.clock()
        try:
            return self._policy_step(state)
        finally:
            self.timing["policy_step"].record(self.clock() - started)

    def _policy_step(self, state: RobotState) -> JointTargets:
        pose_age_us = None if self._pose_t_us is None else state.t_us - self._pose_t_us
        if pose_age_us is None or pose_age_us > self.config.pose_timeout_s * _US:
            return self.hold_stance(state.t_us, "pose_stale")
        if self.config.events_timeout_s is not None and (
                self._last_event_t_us is None or state.t_us - self._last_event_t_us > self.config.events_timeout_s * _US):
            return self.hold_stance(state.t_us, "events_stale")
        net_target_b = self.target.target_b(state.t_us, self._transform_world_base)
        asked_b = commanded_target_b(net_target_b, self.target.net_offset_b, self.config.reach_gain)
        inputs = PolicyInputs(state, asked_b, self.target.time_to_impact_s(state.t_us), self.previous_action)
        self._forget_released_throw()
        try:
            obs = self.builder.build({name: TERM_SOURCES[name](inputs) for name in self.builder.term_names})
        except (ObservationError, ValueError) as err:
            self.drops.drop("bad_state", str(err))
            return self.hold_stance(state.t_us, "bad_state")
        action = self.policy(obs)
        targets = self.safety.targets(action)
        if targets is None:
            self.drops.drop("bad_action", f"policy output is not {self.metadata.num_joints} finite values")
            return self.hold_stance(state.t_us, "bad_action")
        self.previous_action = np.clip(action, -self.metadata.clip_actions, self.metadata.clip_actions)
        flags = TargetFlags.TARGET_LATCHED if self.target.latched else TargetFlags.NONE
        return JointTargets(state.t_us, targets, net_target_b, flags)

    def hold_stance(self, t_us: int, reason: str) -> JointTargets:
        """The nominal stance, for a stale or bad input (also what the wall-clock watchdog sends)."""
        if self.holds[reason] == 0:
            LOG.warning("holding the nominal stance: %s", reason)
        self.holds[reason] += 1
        self.previous_action = np.zeros(self.metadata.num_joints)
        return JointTargets(t_us, self.safety.nominal.copy(), np.asarray(self.metadata.net_offset_b),
                            TargetFlags.HOLDING_STANCE)

    def stats(self) -> dict[str, Any]:
        return {
            "received": dict(self.received),
            "dropped": dict(self.drops.counts),
            "held_stance": dict(self.holds),
            "latches": self.target.latch_count,
            "timing": {name: stats.summary() for name, stats in self.timing.items()},
        }
