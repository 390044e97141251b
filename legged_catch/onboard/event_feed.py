"""Events and IMU from a live source (``--events``) into the runner, on the robot's clock.

The camera stamps its data on its own clock (DV: microseconds since the epoch on the camera's
host), the runner works on robot time. The feed adds one offset: given (``time_offset_us``), or
measured when a connection delivers its first data as the robot's time now minus the newest
event's time (the first packet's transport latency is the error of that estimate), and measured
again after a reconnection, since a new stream may start a new clock. IMU samples are turned
into the camera frame and clock by the calibration's ``ImuToCamera`` before they are offset.
"""

from __future__ import annotations

import numpy as np

from legged_catch.onboard.health import LOG
from legged_catch.onboard.messages import EventBatch, ImuSample
from legged_catch.onboard.runner import OnboardRunner
from legged_catch.perception.camera import CameraModel
from legged_catch.perception.dv_calibration import ImuToCamera
from legged_catch.perception.events import EventPacket
from legged_catch.perception.sources import EventSource, EventSourceError

DEFAULT_EVENTS_TIMEOUT_S = 0.1  # a DVXplorer on a standing robot still fires thousands of events/s


def check_source(source: EventSource, uri: str, camera: CameraModel, needs_imu: bool) -> None:
    """Refuse a source the frontend cannot use: another sensor size, or no IMU where the gyro is needed."""
    size = (camera.width, camera.height)
    if source.resolution is not None and tuple(source.resolution) != size:
        raise EventSourceError(f"{uri}: the stream's events are {source.resolution[0]}x{source.resolution[1]}, "
                               f"the camera calibration is {size[0]}x{size[1]} (give the camera's --calibration)")
    if needs_imu and not source.has_imu:
        raise EventSourceError(f"{uri}: the stream has no IMU, which the frontend's motion compensation needs "
                               "(network: add ?imu=PORT of DV's IMU output)")


class EventFeed:
    """Polls ``source`` and hands its packets to ``runner`` as EVENTS and IMU messages."""

    def __init__(self, source: EventSource, runner: OnboardRunner, imu_to_camera: ImuToCamera | None = None,
                 time_offset_us: int | None = None):
        self.source, self.runner, self.imu_to_camera = source, runner, imu_to_camera
        self.fixed_offset_us = time_offset_us
        self.offset_us: int | None = time_offset_us
        self._connection: int | None = None
        self._ended_logged = False

    def pump(self, robot_now_us: int | None) -> int:
        """Feed what the source has now; returns the number of packets. Waits for robot time first."""
        if robot_now_us is None:
            return 0  # the offset, and the recording's pace, start with the robot's first state
        packets = self.source.poll()
        if not packets:
            self._log_end()
            return 0
        if self.fixed_offset_us is None and self._connection != self.source.connections:
            event_ends = [int(p.t_us[-1]) for p in packets if isinstance(p, EventPacket)]
            if not event_ends:
                return 0  # the clock is read off the events; IMU before the first of them is dropped
            self.offset_us, self._connection = robot_now_us - max(event_ends), self.source.connections
            LOG.info("event source clock: robot time = camera time %+d us (connection %d)",
                     self.offset_us, self._connection)
        for packet in packets:
            if isinstance(packet, EventPacket):
                self._push_events(packet)
            else:
                self._push_imu(packet)
        return len(packets)

    def _push_events(self, packet: EventPacket) -> None:
        t_us = packet.t_us + self.offset_us
        self.runner.handle_message(EventBatch(int(t_us[0]), packet.x.astype(np.uint16), packet.y.astype(np.uint16),
                                              t_us, (packet.p > 0).astype(np.uint8)))

    def _push_imu(self, packet) -> None:
        t_us, gyro, acc = packet.t_us, packet.gyro, packet.acc
        if self.imu_to_camera is not None:
            t_us, gyro, acc = self.imu_to_camera.apply(t_us, gyro, acc)
        for t, g, a in zip(np.asarray(t_us) + self.offset_us, gyro, acc):
            self.runner.handle_message(ImuSample(int(t), g, a))

    def _log_end(self) -> None:
        if self.source.ended and not self._ended_logged:
            self._ended_logged = True
            LOG.warning("event source: the recording has ended; holding the stance from now on")
