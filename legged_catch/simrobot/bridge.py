"""Lock-step link between the simulated robot and the onboard runner over the UDP interface.

Per physics step the bridge sends the camera's events, the IMU and the odometry for that step;
at every control step it sends the robot state and waits (wall clock, bounded) for the runner's
joint targets for exactly that state, so a slow frontend slows the simulation instead of
changing its result. The runner's own step times are reported separately.

A run may replay a rehearsal (catch_trial.py): from the rehearsal's start state, while the runner
still answers as in the rehearsal (no latch, the same net target), the rehearsal's joint targets are
applied, so the robot retraces the path its camera's events were rendered for. The runner's own
answers differ from them only through its memory of its previous action, which the rewind left at
the rehearsal's end; that memory fades (the gap halves at each step, under 0.01 rad after about ten
steps), and the gap at the last retraced step is logged (``replay_gap_rad``).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from legged_catch.onboard.messages import (MAX_EVENTS_PER_MESSAGE, EventBatch, JointTargets, Message, MessageError,
                                           TargetFlags, decode)
from legged_catch.simrobot.net_ring import NetRing
from legged_catch.simrobot.robot import MujocoRobot

LOG = logging.getLogger("legged_catch.simrobot")


class Endpoint(Protocol):
    """Where the runner is: over UDP (legged_catch.onboard.transport) or in this process (in_process.py)."""

    def send(self, message: Message) -> None: ...

    def receive(self, timeout_s: float) -> list[bytes]: ...


class EventSource(Protocol):
    def between(self, t0_us: int, t1_us: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Events (x, y, t_us, p) with t0_us < t <= t1_us, time-sorted."""


class Ball(Protocol):
    def position(self, t: float) -> np.ndarray:
        """World position at simulation time ``t`` (s)."""


class NoEvents:
    """A blind camera: the runner sees no ball."""

    def between(self, t0_us: int, t1_us: int):
        empty = np.zeros(0, np.int64)
        return empty, empty, empty, empty


@dataclass(frozen=True)
class BridgeConfig:
    answer_timeout_s: float = 5.0  # wall clock the sim waits for the runner's targets
    after_crossing_s: float = 0.1  # keep simulating this long after the ball passes the net plane


@dataclass
class EpisodeLog:
    """What happened in one throw, in robot time."""

    caught: bool = False
    crossing_distance_m: float | None = None
    crossing_t_us: int | None = None
    latch_t_us: int | None = None
    latched_target_b: np.ndarray | None = None
    last_flags: TargetFlags = TargetFlags.NONE  # of the last answer: tells whether a latch is still held
    held_stance_steps: int = 0
    missed_answers: int = 0
    stale_answers: int = 0
    fell: bool = False
    control_steps: int = 0
    net_targets_b: list[np.ndarray] = field(default_factory=list)
    base_t_s: list[float] = field(default_factory=list)  # after each physics step
    base_poses: list[np.ndarray] = field(default_factory=list)  # T_world_base (4, 4) at those times
    applied_targets: list[np.ndarray] = field(default_factory=list)  # joint targets set at each control step
    replayed_steps: int = 0  # control steps that applied the rehearsal's targets
    replay_gap_rad: float = 0.0  # max |runner's answer - rehearsal's target| at the last of those steps


class LockstepBridge:
    def __init__(self, robot: MujocoRobot, endpoint: Endpoint, control_dt: float, net: NetRing = NetRing(),
                 config: BridgeConfig = BridgeConfig()):
        self.robot, self.endpoint, self.net, self.config = robot, endpoint, net, config
        self.decimation = int(round(control_dt / robot.dt))
        if self.decimation < 1 or abs(self.decimation * robot.dt - control_dt) > 1e-9:
            raise ValueError(f"control_dt {control_dt} is not a multiple of the physics step {robot.dt}")
        self._last_sent_event_us = -1
        self._rehearsal: EpisodeLog | None = None

    def run(self, duration_s: float, events: EventSource = NoEvents(), ball: Ball | None = None,
            log: EpisodeLog | None = None, rehearsal: EpisodeLog | None = None) -> EpisodeLog:
        """Simulate ``duration_s`` in lock-step (stops early once the ball is past the net); ``rehearsal``:
        the log of a run from this same robot state, to retrace while the runner answers as it did."""
        log = log or EpisodeLog()
        self._rehearsal = rehearsal
        end_us = self.robot.t_us + int(duration_s * 1e6)
        stop_us = end_us
        while self.robot.t_us < min(end_us, stop_us):
            for _ in range(self.decimation):
                self._physics_step(events, ball, log)
            if log.crossing_t_us is not None:
                stop_us = min(stop_us, log.crossing_t_us + int(self.config.after_crossing_s * 1e6))
            log.fell = log.fell or self.robot.has_fallen()
            self._control_step(log)
        return log

    def _physics_step(self, events: EventSource, ball: Ball | None, log: EpisodeLog) -> None:
        t_before, T_before = self.robot.data.time, self.robot.T_world_base
        self.robot.step()
        t_us, t_after, T_after = self.robot.t_us, self.robot.data.time, self.robot.T_world_base
        log.base_t_s.append(t_after)
        log.base_poses.append(T_after)
        self._send_events(events, t_us)
        self.endpoint.send(self.robot.imu())
        self.endpoint.send(self.robot.pose())
        if ball is not None and log.crossing_t_us is None:
            distance = self.net.crossing(ball.position(t_before), T_before, ball.position(t_after), T_after)
            if distance is not None:
                log.crossing_t_us, log.crossing_distance_m = t_us, distance
                log.caught = distance < self.net.radius

    def _send_events(self, events: EventSource, t_us: int) -> None:
        x, y, t, p = events.between(self._last_sent_event_us, t_us)
        self._last_sent_event_us = t_us
        for start in range(0, len(x), MAX_EVENTS_PER_MESSAGE):
            chunk = slice(start, start + MAX_EVENTS_PER_MESSAGE)
            self.endpoint.send(EventBatch(int(t[chunk][0]), x[chunk].astype(np.uint16), y[chunk].astype(np.uint16),
                                          t[chunk].astype(np.int64), p[chunk].astype(np.uint8)))

    def _control_step(self, log: EpisodeLog) -> None:
        state = self.robot.state()
        self.endpoint.send(state)
        answer = self._await_answer(state.t_us, log)
        step = log.control_steps
        log.control_steps += 1
        replayed = self._rehearsed_targets(step, answer, log)
        if replayed is not None:
            self.robot.targets = replayed
        elif answer is not None:
            self.robot.targets = answer.joint_pos_target.astype(np.float64)
        log.applied_targets.append(self.robot.targets.copy())
        if answer is None:
            log.missed_answers += 1  # a real drive keeps its last target
            return
        log.net_targets_b.append(answer.net_target_b)
        log.last_flags = answer.flags
        if answer.flags & TargetFlags.HOLDING_STANCE:
            log.held_stance_steps += 1
        if answer.flags & TargetFlags.TARGET_LATCHED and log.latch_t_us is None:
            log.latch_t_us, log.latched_target_b = state.t_us, answer.net_target_b

    def _rehearsed_targets(self, step: int, answer: JointTargets | None, log: EpisodeLog) -> np.ndarray | None:
        """The rehearsal's targets for this control step while the runner still answers as in the rehearsal."""
        rehearsal = self._rehearsal
        # (a rehearsal that missed answers has no net target for some steps: it is not replayed)
        if rehearsal is None or rehearsal.missed_answers or step >= len(rehearsal.applied_targets):
            self._rehearsal = None
            return None
        if answer is not None and (answer.flags & TargetFlags.TARGET_LATCHED
                                   or not np.allclose(answer.net_target_b, rehearsal.net_targets_b[step], atol=1e-6)):
            self._rehearsal = None  # the runner acts on the ball now: from here on its answers drive
            return None
        target = rehearsal.applied_targets[step]
        if answer is not None:
            log.replay_gap_rad = float(np.abs(answer.joint_pos_target - target).max())
        log.replayed_steps += 1
        return target.copy()

    def _await_answer(self, t_us: int, log: EpisodeLog) -> JointTargets | None:
        deadline = time.monotonic() + self.config.answer_timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            for datagram in self.endpoint.receive(min(remaining, 0.05)):
                try:
                    _, message = decode(datagram)
                except MessageError as err:
                    LOG.warning("dropped a malformed answer: %s", err)
                    continue
                if isinstance(message, JointTargets) and message.t_us == t_us:
                    return message
                log.stale_answers += 1  # e.g. the runner's watchdog stance while the sim was busy
        LOG.warning("no joint targets for the state at t=%d us within %.1f s", t_us, self.config.answer_timeout_s)
        return None

    def drain(self) -> None:
        """Forget answers that arrived while the sim was not listening (between throws)."""
        while self.endpoint.receive(0.0):
            pass
