"""One closed-loop throw: settle, sample a throw at the robot, stream its events, run it, score it.

The events (legged_catch.eventsim) come in one of two ways (``EVENT_MODES``):

- ``live`` (the default): the robot's event camera renders each physics step's events from the camera
  poses the robot actually went through (``eventsim.live_camera``), so the robot may move on early
  estimates and the frontend sees the events of that motion, as on the robot.
- ``rehearsed`` (kept for A/B runs): the events must be rendered before the throw runs, for the path
  the camera will take, and the robot sways a little while it stands (up to about 2 degrees and
  3 cm during a slow throw). So the wait is rehearsed: from the settled state the robot stands in
  the loop for as long as the throw lasts, the events are rendered along that logged camera path,
  the robot is put back into the settled state, and the throw runs. Until the runner latches, the
  bridge applies the rehearsal's joint targets, so the robot retraces the rehearsed path and the
  events, the IMU and the poses it reports agree (``rehearsal_deviation_*`` checks it). The
  runner's answers differ from those targets only through its memory of its previous action, which
  fades within about ten steps (``rehearsal_command_gap_rad``, bridge.py). After the latch the
  runner's answers drive, and the perception no longer steers the robot.

- ``blind``: as live, with no events, for an estimator that ignores them (``--estimator truth``).

Every mode throws the same ball at the same settled robot for a seed. The ball is ballistic (the
eventsim throw) and does not touch the robot: a catch is its centre passing through the net ring
(see net_ring.py).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np
from scipy.spatial.transform import Rotation

from legged_catch.eventsim.camera import CameraConfig
from legged_catch.eventsim.ego_motion import LoggedEgoMotion
from legged_catch.eventsim.ground_truth import impact_point_in_base
from legged_catch.eventsim.live_camera import LiveEventCamera
from legged_catch.eventsim.recording import Recording
from legged_catch.eventsim.simulator import SimulationConfig, crossing_time, simulate_throw
from legged_catch import RESOURCES_DIR
from legged_catch.eventsim.throw import AimedThrow, BallisticThrow, ThrowConfig, sample_throw
from legged_catch.onboard.messages import TargetFlags
from legged_catch.simrobot.ball_view import first_view_us
from legged_catch.simrobot.bridge import EpisodeLog, EventSource, LockstepBridge, NoEvents
from legged_catch.simrobot.robot import MujocoRobot

# Paper Table I: the catch evaluation's speed bins (label, release speed range in m/s, published catch rate).
SPEED_BINS = (("<8", (5.0, 8.0), 0.81), ("<10", (8.0, 10.0), 0.88), ("<12", (10.0, 12.0), 0.92), ("<15", (12.0, 15.0), 0.83))
# Where the throws aim: the 0.6 m disk around the net, or its band within 0.15 m of the net's height (sideways lunges).
AIM_REGIONS = {"disk": ThrowConfig(), "lateral": ThrowConfig(vertical_max=0.15)}
CATCHER_POLICY = RESOURCES_DIR / "policies/anymal_c_catch_throws/policy.onnx"  # the shipped catcher (the tracker: anymal_c_catch)
ROBOT_MJCF = RESOURCES_DIR / "robots/anymal_c/anymal_c.xml"


@dataclass(frozen=True)
class TrialConfig:
    settle_s: float = 1.5  # stand in the loop before the throw (with the gap, longer than the runner's max latch)
    episode_gap_s: float = 1.0  # robot clock skipped at each reset, so every stream keeps moving forward
    flight_margin_s: float = 0.5  # simulate this long past the recording if the ball has not crossed yet
    rehearsal_margin_s: float = 0.1  # rehearse the wait this much past the crossing seen from the settled pose
    # Live events: the static scene's full frames may move this many pixels apart (eventsim SamplingConfig) while
    # the robot lunges; 1 px there costs about 1 s of CPU per 5 ms of lunge. A standing robot's camera moves far
    # less than a pixel between full frames either way, and the ball's box keeps the 1 px rule.
    live_background_flow_px: float = 4.0


@dataclass(frozen=True)
class TrialResult:
    speed: float
    aim_offset_yz_m: tuple[float, float]  # aim point - net centre along the base's y (lateral) and z (up)
    caught: bool
    crossing_distance_m: float | None
    first_ball_view_to_latch_ms: float | None
    latched_target_error_m: float | None  # |latched target - true impact point|, both in the base frame at the latch
    crossing_target_error_m: float | None  # |target in effect at the crossing - true impact point| (refinement moves it)
    started_latched: bool  # the runner still held a latch from before when the ball left: not a clean throw
    rehearsal_deviation_deg: float | None  # rehearsed events: largest rotation of the base from its path before the latch
    rehearsal_deviation_m: float | None  # rehearsed events: largest shift of the base from its path before the latch
    rehearsal_command_gap_rad: float | None  # rehearsed: max |runner's answer - rehearsed target| at the last retraced step
    log: EpisodeLog
    aimed: AimedThrow  # the throw as sampled (its times from the throw's start, which is robot time throw_offset_s)
    throw_offset_s: float

    @property
    def aim_deviation_m(self) -> float:
        return float(np.hypot(*self.aim_offset_yz_m))


class StaticEgoMotion:
    """The base pose of the settled robot, at every time (eventsim's EgoMotion protocol)."""

    def __init__(self, T_world_base: np.ndarray):
        self.pose = np.asarray(T_world_base, dtype=np.float64)

    def T_world_base(self, times: np.ndarray) -> np.ndarray:
        return np.repeat(self.pose[None], len(np.atleast_1d(times)), axis=0)


class RecordedEvents:
    """Stream a recording's events on the robot clock (recording time 0 = ``offset_us``)."""

    def __init__(self, recording: Recording, offset_us: int):
        self.t_us = recording.events_t_us.astype(np.int64) + offset_us
        self.x, self.y, self.p = recording.events_x, recording.events_y, (recording.events_p > 0).astype(np.uint8)
        self._sent = 0

    def advance(self, t_us: int, T_world_camera: np.ndarray):
        """The recorded events up to ``t_us`` not sent yet (the camera path was fixed when they were rendered)."""
        lo, self._sent = self._sent, int(np.searchsorted(self.t_us, t_us, side="right"))
        return self.x[lo:self._sent], self.y[lo:self._sent], self.t_us[lo:self._sent], self.p[lo:self._sent]


class LiveEvents:
    """A live event camera (its time 0 = robot time ``offset_us``) streamed on the robot clock."""

    def __init__(self, camera: LiveEventCamera, offset_us: int):
        self.camera, self.offset_us = camera, offset_us

    def advance(self, t_us: int, T_world_camera: np.ndarray):
        events = self.camera.advance((t_us - self.offset_us) * 1e-6, T_world_camera)
        return events.x, events.y, events.t + self.offset_us, (events.p > 0).astype(np.uint8)


@dataclass
class ThrowRun:
    """How a throw is run: its events, how long, and (rehearsed) the rehearsal to retrace and its path."""

    events: EventSource
    offset_s: float  # robot time of the throw's time 0
    duration_s: float
    rehearsal: EpisodeLog | None = None
    rehearsed_path: LoggedEgoMotion | None = None


# (bridge, robot, sim config, seed, aimed throw, trial config) -> the throw's run, with the robot ready for it
EventMode = Callable[[LockstepBridge, MujocoRobot, SimulationConfig, int, AimedThrow, TrialConfig], ThrowRun]


def _flight_s(robot: MujocoRobot, sim_config: SimulationConfig, aimed: AimedThrow, config: TrialConfig) -> float:
    """How long a live throw runs at most: to the crossing seen from the settled pose, plus the margins."""
    crossing_s = crossing_time(aimed.throw, StaticEgoMotion(robot.T_world_base))
    return crossing_s + sim_config.time_after_crossing_s + config.flight_margin_s


def live_run(bridge: LockstepBridge, robot: MujocoRobot, sim_config: SimulationConfig, seed: int, aimed: AimedThrow,
             config: TrialConfig) -> ThrowRun:
    """The camera renders what it sees as the robot moves."""
    # A full frame at every physics step, where the robot reports its pose: each step's events are final when sent.
    sampling = replace(sim_config.sampling, full_frame_grid_s=robot.dt, max_interval_s=robot.dt,
                       max_background_flow_px_per_sample=config.live_background_flow_px)
    camera = LiveEventCamera(replace(sim_config, sampling=sampling), seed, aimed.throw, robot.T_world_camera)
    return ThrowRun(LiveEvents(camera, robot.t_us), robot.data.time, _flight_s(robot, sim_config, aimed, config))


def rehearsed_run(bridge: LockstepBridge, robot: MujocoRobot, sim_config: SimulationConfig, seed: int,
                  aimed: AimedThrow, config: TrialConfig) -> ThrowRun:
    """The events are rendered in advance along a rehearsed wait, which the robot retraces until the latch."""
    base = robot.T_world_base
    ego, rehearsal = rehearse_standing(bridge, robot, crossing_time(aimed.throw, StaticEgoMotion(base))
                                       + sim_config.time_after_crossing_s + config.rehearsal_margin_s, config.episode_gap_s)
    recording, _ = simulate_throw(sim_config, seed, aimed=aimed, ego=ego)
    bridge.drain()  # the runner's watchdog stance while the events were rendered
    return ThrowRun(RecordedEvents(recording, robot.t_us), robot.data.time, recording.duration_s + config.flight_margin_s,
                    rehearsal, ego)


def blind_run(bridge: LockstepBridge, robot: MujocoRobot, sim_config: SimulationConfig, seed: int, aimed: AimedThrow,
              config: TrialConfig) -> ThrowRun:
    """As live, with a camera that renders nothing: for an estimator that ignores events (the truth), the same
    throw without the cost of rendering it."""
    return ThrowRun(NoEvents(), robot.data.time, _flight_s(robot, sim_config, aimed, config))


EVENT_MODES: dict[str, EventMode] = {"live": live_run, "rehearsed": rehearsed_run, "blind": blind_run}


def camera_config_for(robot: MujocoRobot, base: CameraConfig = CameraConfig()) -> CameraConfig:
    """The eventsim camera at the robot MJCF's camera mount (eventsim models a pitch-only mount)."""
    forward = robot.T_base_camera[:3, 2]
    pitch_up_deg = float(np.degrees(np.arctan2(forward[2], forward[0])))
    config = replace(base, position_in_base=tuple(robot.T_base_camera[:3, 3]), pitch_up_deg=pitch_up_deg)
    if not np.allclose(config.T_base_camera, robot.T_base_camera, atol=1e-6):
        raise ValueError("the robot's event camera is rolled or yawed; the event simulator models pitch only")
    return config


def pitch_camera(robot: MujocoRobot, pitch_up_deg: float) -> None:
    """Re-mount the robot's event camera at the MJCF position, pitched up about base y."""
    robot.T_base_camera = replace(camera_config_for(robot), pitch_up_deg=pitch_up_deg).T_base_camera


def run_trial(bridge: LockstepBridge, robot: MujocoRobot, default_joint_pos: np.ndarray, sim_config: SimulationConfig,
              speed_range: tuple[float, float], seed: int, config: TrialConfig = TrialConfig(),
              announce: Callable[[BallisticThrow], None] | None = None, events: str = "live") -> TrialResult:
    """``events``: a name in EVENT_MODES. ``announce(throw)``, if given, learns each throw (in robot time) before it
    flies (a sim-only estimator, truth_estimator.py)."""
    if events not in EVENT_MODES:
        raise ValueError(f"unknown event mode {events!r}; known: {sorted(EVENT_MODES)}")
    rng = np.random.default_rng(seed)
    robot.reset(default_joint_pos, time_s=robot.data.time + config.episode_gap_s)
    settle = bridge.run(config.settle_s)
    bridge.drain()
    aimed = sample_throw(replace(sim_config.throw, speed_range=speed_range), robot.T_world_base, rng)
    run = EVENT_MODES[events](bridge, robot, sim_config, seed, aimed, config)
    thrown = replace(aimed.throw, release_time=aimed.throw.release_time + run.offset_s)  # on the robot clock
    if announce is not None:
        announce(thrown)
    log = bridge.run(run.duration_s, events=run.events, ball=thrown, rehearsal=run.rehearsal)
    seen_us = first_view_us(sim_config.camera, np.round(np.array(log.base_t_s) * 1e6).astype(np.int64),
                            np.array(log.base_poses) @ sim_config.camera.T_base_camera,
                            thrown.position(np.array(log.base_t_s)), int(round(thrown.release_time * 1e6)))
    latency = (log.latch_t_us - seen_us) / 1e3 if log.latch_t_us is not None and seen_us is not None else None
    error = (None if log.latched_target_b is None
             else float(np.linalg.norm(log.latched_target_b - impact_point_in_base(thrown, log.latch_T_world_base)[0])))
    final = (None if log.net_target_at_crossing_b is None
             else float(np.linalg.norm(log.net_target_at_crossing_b - impact_point_in_base(thrown, log.crossing_T_world_base)[0])))
    lateral, vertical = (float(v) for v in aimed.aim_offset_in_plane)
    deviation = (None, None) if run.rehearsed_path is None else rehearsal_deviation(log, run.rehearsed_path, run.offset_s)
    return TrialResult(aimed.speed, (lateral, vertical), log.caught, log.crossing_distance_m, latency, error, final,
                       bool(settle.last_flags & TargetFlags.TARGET_LATCHED), *deviation,
                       None if run.rehearsal is None else log.replay_gap_rad, log, aimed, run.offset_s)


def rehearse_standing(bridge: LockstepBridge, robot: MujocoRobot, duration_s: float,
                      gap_s: float) -> tuple[LoggedEgoMotion, EpisodeLog]:
    """Let the robot stand in the loop for ``duration_s`` from now, then put it back into this state with its
    clock ``duration_s + gap_s`` later; returns the logged base path (time 0 at the rehearsal's start) and
    the rehearsal's log (its joint targets, to retrace)."""
    snapshot, start_s, start_pose = robot.snapshot(), robot.data.time, robot.T_world_base
    log = bridge.run(duration_s)
    ego = LoggedEgoMotion(np.array([start_s, *log.base_t_s]) - start_s, np.array([start_pose, *log.base_poses]))
    robot.restore(snapshot, time_s=robot.data.time + gap_s)
    return ego, log


def rehearsal_deviation(log: EpisodeLog, ego: LoggedEgoMotion, offset_s: float) -> tuple[float, float]:
    """How far the base strayed from its rehearsed path while it waited for the latch (degrees, metres)."""
    times = np.array(log.base_t_s)
    waiting = times < (np.inf if log.latch_t_us is None else log.latch_t_us * 1e-6)
    if not waiting.any():
        return 0.0, 0.0
    actual, rehearsed = np.array(log.base_poses)[waiting], ego.T_world_base(times[waiting] - offset_s)
    relative = Rotation.from_matrix(np.einsum("nji,njk->nik", rehearsed[:, :3, :3], actual[:, :3, :3]))
    return (float(np.degrees(relative.magnitude()).max()),
            float(np.linalg.norm(actual[:, :3, 3] - rehearsed[:, :3, 3], axis=1).max()))
