"""Lock-step link between the simulated robot and the onboard runner over the UDP interface.

Per physics step the bridge sends the camera's events, the IMU and the odometry for that step;
at every control step it sends the robot state and waits (wall clock, bounded) for the runner's
joint targets for exactly that state, so a slow frontend slows the simulation instead of
changing its result. The runner's own step times are reported separately.

The wire may be faulty (``WireFaults``): each datagram, in either direction, is lost with a given
probability or delayed by a random time of robot time. A delayed datagram to the runner is sent
once the robot's clock has passed its arrival time (later ones may overtake it), and the bridge
waits for the answer to a state only once that state was delivered; a delayed answer takes effect
at the first physics step after it arrives, and until then the drive keeps its previous targets,
as a real drive does.

A run may replay a rehearsal (catch_trial.py): from the rehearsal's start state, while the runner
still answers as in the rehearsal (no latch, the same net target), the rehearsal's joint targets are
applied, so the robot retraces the path its camera's events were rendered for. The runner's own
answers differ from them only through its memory of its previous action, which the rewind left at
the rehearsal's end; that memory fades (the gap halves at each step, under 0.01 rad after about ten
steps), and the gap at the last retraced step is logged (``replay_gap_rad``).
"""

from __future__ import annotations

import heapq
import itertools
import logging
import time
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from legged_catch.onboard.messages import (MAX_EVENTS_PER_MESSAGE, EventBatch, JointTargets, Message, MessageError,
                                           RobotState, TargetFlags, decode)
from legged_catch.onboard.transport import FaultyLink, WireFaults
from legged_catch.simrobot.net_ring import NetRing
from legged_catch.simrobot.robot import MujocoRobot

LOG = logging.getLogger("legged_catch.simrobot")


class Endpoint(Protocol):
    """Where the runner is: over UDP (legged_catch.onboard.transport) or in this process (in_process.py)."""

    def send(self, message: Message) -> None: ...

    def receive(self, timeout_s: float) -> list[bytes]: ...


class EventSource(Protocol):
    def advance(self, t_us: int, T_world_camera: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The camera reached ``T_world_camera`` at robot time ``t_us``: the events (x, y, t_us, p) that became
        final since the last call, time-sorted."""


class Ball(Protocol):
    def position(self, t: float) -> np.ndarray:
        """World position at simulation time ``t`` (s)."""


class NoEvents:
    """A blind camera: the runner sees no ball."""

    def advance(self, t_us: int, T_world_camera: np.ndarray):
        empty = np.zeros(0, np.int64)
        return empty, empty, empty, empty


@dataclass(frozen=True)
class BridgeConfig:
    answer_timeout_s: float = 5.0  # wall clock the sim waits for the runner's targets
    after_crossing_s: float = 0.1  # keep simulating this long after the ball passes the net plane
    faults: WireFaults = field(default_factory=WireFaults)


@dataclass
class EpisodeLog:
    """What happened in one throw, in robot time."""

    caught: bool = False
    crossing_distance_m: float | None = None
    crossing_t_us: int | None = None
    latch_t_us: int | None = None
    latched_target_b: np.ndarray | None = None
    latch_T_world_base: np.ndarray | None = None  # the base pose when the latched target first took effect
    net_target_at_crossing_b: np.ndarray | None = None  # the target in effect when the ball crossed the net plane
    crossing_T_world_base: np.ndarray | None = None
    last_flags: TargetFlags = TargetFlags.NONE  # of the last answer: tells whether a latch is still held
    held_stance_steps: int = 0
    missed_answers: int = 0  # states delivered to the runner that it did not answer in time
    stale_answers: int = 0
    lost_to_runner: int = 0  # datagrams the faulty wire lost on the way to the runner
    lost_from_runner: int = 0  # answers it lost on the way back
    non_finite_commands: int = 0  # answers with a NaN or inf (never applied)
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
        rng = np.random.default_rng(config.faults.seed)
        self._to_runner, self._from_runner = FaultyLink(config.faults, rng), FaultyLink(config.faults, rng)
        self._outbox: list[tuple[int, int, Message]] = []  # (arrival time, order, message) on the way to the runner
        self._order = itertools.count()
        self._awaited: list[int] = []  # times of states delivered to the runner and not answered yet
        self._arriving: list[tuple[int, int, JointTargets]] = []  # answers on their way back
        self._rehearsal: EpisodeLog | None = None

    def run(self, duration_s: float, events: EventSource = NoEvents(), ball: Ball | None = None,
            log: EpisodeLog | None = None, rehearsal: EpisodeLog | None = None) -> EpisodeLog:
        """Simulate ``duration_s`` in lock-step (stops early once the ball is past the net); ``rehearsal``:
        the log of a run from this same robot state, to retrace while the runner answers as it did."""
        if rehearsal is not None and self.config.faults.active:
            raise ValueError("a rehearsal cannot be retraced over a faulty wire: its answers would not come as they did")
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
        self._apply_arrived(log)
        t_before, T_before = self.robot.data.time, self.robot.T_world_base
        self.robot.step()
        t_us, t_after, T_after = self.robot.t_us, self.robot.data.time, self.robot.T_world_base
        log.base_t_s.append(t_after)
        log.base_poses.append(T_after)
        if log.crossing_t_us is None:  # once the ball is past the net, its events can change nothing
            self._send_events(events.advance(t_us, T_after @ self.robot.T_base_camera), log)
        self._send(self.robot.imu(), log)
        self._send(self.robot.pose(), log)
        self._await_answers(log)
        if ball is not None and log.crossing_t_us is None:
            distance = self.net.crossing(ball.position(t_before), T_before, ball.position(t_after), T_after)
            if distance is not None:
                log.crossing_t_us, log.crossing_distance_m = t_us, distance
                log.caught = distance < self.net.radius
                log.crossing_T_world_base = T_after
                log.net_target_at_crossing_b = log.net_targets_b[-1] if log.net_targets_b else None

    def _send_events(self, events: tuple[np.ndarray, ...], log: EpisodeLog) -> None:
        x, y, t, p = events
        for start in range(0, len(x), MAX_EVENTS_PER_MESSAGE):
            chunk = slice(start, start + MAX_EVENTS_PER_MESSAGE)
            self._send(EventBatch(int(t[chunk][0]), x[chunk].astype(np.uint16), y[chunk].astype(np.uint16),
                                  t[chunk].astype(np.int64), p[chunk].astype(np.uint8)), log)

    def _send(self, message: Message, log: EpisodeLog) -> None:
        """Put a message on the wire to the runner, then deliver whatever has arrived by now."""
        delay_us = self._to_runner.delay_us()
        if delay_us is None:
            log.lost_to_runner += 1
        else:
            heapq.heappush(self._outbox, (message.t_us + delay_us, next(self._order), message))
        while self._outbox and self._outbox[0][0] <= self.robot.t_us:
            _, _, arrived = heapq.heappop(self._outbox)
            self.endpoint.send(arrived)
            if isinstance(arrived, RobotState):
                self._awaited.append(arrived.t_us)

    def _control_step(self, log: EpisodeLog) -> None:
        state = self.robot.state()
        self._send(state, log)
        answer = self._await_answers(log).get(state.t_us)
        self._apply_arrived(log)
        step = log.control_steps
        log.control_steps += 1
        replayed = self._rehearsed_targets(step, answer, log)
        if replayed is not None:
            self.robot.targets = replayed
        log.applied_targets.append(self.robot.targets.copy())

    def _apply_arrived(self, log: EpisodeLog) -> None:
        """The answers that have reached the robot by now take effect, in the order they arrived."""
        while self._arriving and self._arriving[0][0] <= self.robot.t_us:
            _, _, answer = heapq.heappop(self._arriving)
            targets, net_target = answer.joint_pos_target, answer.net_target_b
            if not (np.all(np.isfinite(targets)) and np.all(np.isfinite(net_target))):
                log.non_finite_commands += 1  # the runner must never send one; the drive would refuse it
                continue
            self.robot.targets = targets.astype(np.float64)
            log.net_targets_b.append(net_target)
            log.last_flags = answer.flags
            if answer.flags & TargetFlags.HOLDING_STANCE:
                log.held_stance_steps += 1
            if answer.flags & TargetFlags.TARGET_LATCHED and log.latch_t_us is None:
                log.latch_t_us, log.latched_target_b = answer.t_us, net_target
                log.latch_T_world_base = self.robot.T_world_base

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

    def _await_answers(self, log: EpisodeLog) -> dict[int, JointTargets]:
        """Wait (wall clock, bounded) for the answers to every state delivered so far; returns them by state
        time, lost ones included (a lost answer is known at once: the wire here is the simulation's)."""
        answers: dict[int, JointTargets] = {}
        deadline = time.monotonic() + self.config.answer_timeout_s
        while self._awaited and (remaining := deadline - time.monotonic()) > 0:
            for datagram in self.endpoint.receive(min(remaining, 0.05)):
                try:
                    _, message = decode(datagram)
                except MessageError as err:
                    LOG.warning("dropped a malformed answer: %s", err)
                    continue
                if not isinstance(message, JointTargets) or message.t_us not in self._awaited:
                    log.stale_answers += 1  # e.g. the runner's watchdog stance while the sim was busy
                    continue
                self._awaited.remove(message.t_us)
                answers[message.t_us] = message
                delay_us = self._from_runner.delay_us()
                if delay_us is None:
                    log.lost_from_runner += 1
                else:
                    heapq.heappush(self._arriving, (self.robot.t_us + delay_us, next(self._order), message))
        for t_us in self._awaited:
            LOG.warning("no joint targets for the state at t=%d us within %.1f s", t_us, self.config.answer_timeout_s)
            log.missed_answers += 1  # a real drive keeps its last target
        self._awaited.clear()
        return answers

    def drain(self) -> None:
        """Forget answers that arrived while the sim was not listening (between throws), and what is still on
        the wire (the robot is reset next)."""
        while self.endpoint.receive(0.0):
            pass
        self._outbox.clear()
        self._arriving.clear()
        self._awaited.clear()
