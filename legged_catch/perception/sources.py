"""Where the events come from on the robot: a DV camera on USB, a DV network stream, or a recording.

``open_event_source(uri)`` names the source by one string, so the runner's command line takes
any of them the same way:

- ``dv-camera`` / ``dv-camera:SERIAL``: the first / the named iniVation camera over USB;
- ``tcp://HOST:PORT[?imu=PORT2]`` / ``unix:///PATH[?imu=/PATH2]``: DV's network output. DV sends
  one stream per connection, so the IMU comes from a second output, named by ``imu=``;
- ``PATH.aedat4`` / ``.npz`` / ``.txt``: a recording (``perception.event_io``), optionally paced
  to real time.

Every source yields :class:`EventPacket` and :class:`ImuPacket` (camera-IMU frame, rad/s and
m/s^2, the camera's clock), each stream in time order. Live sources never end: when a network
stream or a camera stops, the source closes it and reconnects, so the runner only has to hold
the stance while nothing comes. dv-processing (``pip install dv-processing``) is needed for the
live sources only.
"""

from __future__ import annotations

import logging
import socket
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, urlsplit

import numpy as np

from legged_catch.perception.event_io import STANDARD_GRAVITY_M_S2, Recording, read_events
from legged_catch.perception.events import EventInputError, EventPacket, ImuPacket, make_event_packet, make_imu_packet

LOG = logging.getLogger("legged_catch.perception.sources")
Packet = EventPacket | ImuPacket
POLL_SLEEP_S = 0.001
RECORDING_PACKET_US = 1000  # a recording is replayed in 1 ms packets (a DVXplorer sends a few per ms)


class EventSourceError(RuntimeError):
    """A source that cannot be opened or does not deliver what is asked of it (one line)."""


def packet_start_us(packet: Packet) -> int:
    return int(packet.t_us[0])


class EventSource:
    """Event and IMU packets from somewhere; subclasses implement :meth:`poll`.

    ``resolution`` is (width, height), or None when a recording does not say; ``camera_name``
    is DV's ``MODEL_SERIAL`` where known; ``has_imu`` says whether IMU packets will come;
    ``connections`` counts (re)connections, so that a reader can tell a new stream's clock.
    """

    resolution: tuple[int, int] | None = None
    camera_name: str | None = None
    has_imu: bool = False
    connections: int = 1

    def poll(self) -> list[Packet]:
        """The packets available now (maybe none), events and IMU merged by their start time."""
        raise NotImplementedError

    @property
    def ended(self) -> bool:
        """True once a recording is used up (a live source never ends)."""
        return False

    def close(self) -> None:
        pass

    def __iter__(self) -> Iterator[Packet]:
        while not self.ended:
            packets = self.poll()
            if not packets:
                time.sleep(POLL_SLEEP_S)
            yield from packets

    def __enter__(self) -> "EventSource":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# ---- recordings ---------------------------------------------------------------------------------
class RecordingSource(EventSource):
    """A recording in 1 ms packets; with ``realtime`` each is released when its time has come."""

    def __init__(self, recording: Recording, name: str, realtime: bool = False,
                 clock: Callable[[], float] = time.monotonic):
        self.name, self.realtime, self.clock = name, realtime, clock
        if recording.width is not None and recording.height is not None:
            self.resolution = (int(recording.width), int(recording.height))
        width, height = self.resolution or (_extent(recording.x), _extent(recording.y))
        try:
            events = make_event_packet(recording.x, recording.y, recording.t_us, recording.p, width, height)
            imu = None if recording.imu_t_us is None else make_imu_packet(
                recording.imu_t_us, recording.imu_gyro_rad_s, recording.imu_acc_m_s2)
        except EventInputError as err:
            raise EventSourceError(f"{name}: {err}") from None
        if len(events) == 0:
            raise EventSourceError(f"{name}: the recording holds no events")
        self.has_imu = imu is not None and len(imu.t_us) > 0
        self._packets = _split(events, imu if self.has_imu else None, RECORDING_PACKET_US)
        self._next = 0
        self._started_at: float | None = None

    def poll(self) -> list[Packet]:
        if self.ended:
            return []
        if not self.realtime:
            packets, self._next = self._packets[self._next:], len(self._packets)
            return packets
        now = self.clock()
        if self._started_at is None:
            self._started_at = now
        due_us = packet_start_us(self._packets[0]) + (now - self._started_at) * 1e6
        start = self._next
        while self._next < len(self._packets) and packet_start_us(self._packets[self._next]) <= due_us:
            self._next += 1
        return self._packets[start:self._next]

    @property
    def ended(self) -> bool:
        return self._next >= len(self._packets)


def _extent(values: np.ndarray) -> int:
    """A sensor size that holds every coordinate (for files that do not state theirs)."""
    return int(np.max(values)) + 1 if len(values) else 1


def _split(events: EventPacket, imu: ImuPacket | None, packet_us: int) -> list[Packet]:
    """Events and IMU samples cut at the same ``packet_us`` grid, in time order (events first on ties)."""
    t0 = int(events.t_us[0]) if imu is None else min(int(events.t_us[0]), int(imu.t_us[0]))
    t1 = int(events.t_us[-1]) if imu is None else max(int(events.t_us[-1]), int(imu.t_us[-1]))
    edges = np.arange(t0, t1 + packet_us + 1, packet_us)
    event_cuts = np.searchsorted(events.t_us, edges)
    imu_cuts = None if imu is None else np.searchsorted(imu.t_us, edges)
    packets: list[Packet] = []
    for k in range(len(edges) - 1):
        if event_cuts[k + 1] > event_cuts[k]:
            packets.append(events.slice(event_cuts[k], event_cuts[k + 1]))
        if imu_cuts is not None and imu_cuts[k + 1] > imu_cuts[k]:
            part = slice(imu_cuts[k], imu_cuts[k + 1])
            packets.append(ImuPacket(imu.t_us[part], imu.gyro[part], imu.acc[part]))
    return packets


# ---- DV inputs: camera and network streams -------------------------------------------------------
@dataclass
class DvInputs:
    """Open dv-processing inputs: the event input and the IMU input (the same object for a camera)."""

    events: Any
    imu: Any | None

    def all(self) -> list[Any]:
        return [self.events] if self.imu is None or self.imu is self.events else [self.events, self.imu]


class DvStreamSource(EventSource):
    """A dv-processing input (camera or network) that reconnects when it stops.

    A stream counts as stopped when dv-processing says so (the peer closed it) or when nothing
    came for ``silence_s``; reopening is then tried every ``reconnect_interval_s``. A reopened
    stream with another resolution is refused (logged), the source keeps trying.
    """

    def __init__(self, uri: str, open_inputs: Callable[[], DvInputs], silence_s: float = 1.0,
                 reconnect_interval_s: float = 0.5, clock: Callable[[], float] = time.monotonic):
        self.uri, self._open_inputs, self.clock = uri, open_inputs, clock
        self.silence_s, self.reconnect_interval_s = silence_s, reconnect_interval_s
        self._inputs: DvInputs | None = open_inputs()  # a failure here is the caller's one-line error
        self.resolution = _resolution(uri, self._inputs.events)
        self.camera_name = self._inputs.events.getCameraName() or None
        self.has_imu = self._inputs.imu is not None
        self.rejected = 0  # malformed packets dropped
        self._last_data = clock()
        self._retry_at = 0.0

    @property
    def connected(self) -> bool:
        return self._inputs is not None

    def poll(self) -> list[Packet]:
        if self._inputs is None:
            self._reconnect()
            return []
        packets = self._read_events() + self._read_imu()
        stopped = not all(source.isRunning() for source in self._inputs.all())
        if stopped:  # what arrived between the reads and the close
            packets += self._read_events() + self._read_imu()
        now = self.clock()
        if packets:
            self._last_data = now
        if stopped or now - self._last_data > self.silence_s:
            LOG.warning("%s: %s; reconnecting every %.1f s", self.uri,
                        "the stream stopped" if stopped else f"no data for {self.silence_s:.1f} s",
                        self.reconnect_interval_s)
            self._drop_inputs()
            self._retry_at = now + self.reconnect_interval_s
        return sorted(packets, key=packet_start_us)  # stable: each stream stays in order

    def _read_events(self) -> list[Packet]:
        packets = []
        width, height = self.resolution
        while (batch := self._inputs.events.getNextEventBatch()) is not None:
            if batch.size() == 0:
                continue
            table = batch.numpy()
            self._keep(packets, lambda: make_event_packet(table["x"], table["y"], table["timestamp"],
                                                          table["polarity"], width, height))
        return packets

    def _read_imu(self) -> list[Packet]:
        packets = []
        while self._inputs.imu is not None and (batch := self._inputs.imu.getNextImuBatch()) is not None:
            if len(batch) == 0:
                continue
            self._keep(packets, lambda: imu_packet_of(batch))
        return packets

    def _keep(self, packets: list[Packet], make: Callable[[], Packet]) -> None:
        try:
            packets.append(make())
        except EventInputError as err:
            self.rejected += 1
            if self.rejected <= 10 or self.rejected % 1000 == 0:
                LOG.warning("%s: dropped a malformed packet (#%d): %s", self.uri, self.rejected, err)

    def _reconnect(self) -> None:
        now = self.clock()
        if now < self._retry_at:
            return
        self._retry_at = now + self.reconnect_interval_s
        try:
            inputs = self._open_inputs()
            resolution = _resolution(self.uri, inputs.events)
        except EventSourceError:
            return  # still gone: try again later
        if resolution != self.resolution:
            LOG.error("%s: the stream came back with %dx%d events, not %dx%d; ignoring it", self.uri,
                      *resolution, *self.resolution)
            return
        self._inputs, self._last_data = inputs, now
        self.connections += 1
        LOG.warning("%s: reconnected (connection %d)", self.uri, self.connections)

    def _drop_inputs(self) -> None:
        self._inputs = None  # dv-processing closes a reader when it is released

    def close(self) -> None:
        self._drop_inputs()


def imu_packet_of(samples) -> ImuPacket:
    """A dv-processing IMU batch (g and deg/s, as DV stores them) in rad/s and m/s^2."""
    t_us = np.array([s.timestamp for s in samples], dtype=np.int64)
    gyro = np.deg2rad(np.array([[s.gyroscopeX, s.gyroscopeY, s.gyroscopeZ] for s in samples], dtype=float))
    acc = np.array([[s.accelerometerX, s.accelerometerY, s.accelerometerZ] for s in samples], dtype=float)
    return make_imu_packet(t_us, gyro, acc * STANDARD_GRAVITY_M_S2)


def _resolution(uri: str, events_input) -> tuple[int, int]:
    resolution = events_input.getEventResolution()
    if resolution is None:
        raise EventSourceError(f"{uri}: the stream has no event resolution (is it an event stream?)")
    return int(resolution[0]), int(resolution[1])


def _dv():
    try:
        import dv_processing
    except ImportError as err:
        raise EventSourceError(f"live event sources need dv-processing: pip install dv-processing ({err})") from None
    return dv_processing


def _one_line(err: Exception) -> str:
    """dv-processing's errors carry a source location and a stack trace; keep the reason."""
    lines = [line for line in str(err).splitlines() if line.strip()]
    reason = next((line for line in lines if line.startswith("RuntimeError:")), lines[0] if lines else repr(err))
    return reason.removeprefix("RuntimeError:").split(" [system:")[0].strip()


def _connect(uri: str, connect: Callable[[], Any], stream: str) -> Any:
    try:
        reader = connect()
    except RuntimeError as err:
        raise EventSourceError(f"{uri}: cannot connect to the {stream} stream: {_one_line(err)}") from None
    available = reader.isEventStreamAvailable() if stream == "event" else reader.isImuStreamAvailable()
    if not available:
        raise EventSourceError(f"{uri}: the {stream} connection carries no {stream} stream "
                               f"(DV sends one stream per output)")
    return reader


def _host_address(uri: str, host: str) -> str:
    try:
        return socket.gethostbyname(host)  # NetworkReader takes IP addresses only
    except OSError:
        raise EventSourceError(f"{uri}: unknown host {host!r}") from None


def _open_tcp(uri: str, parts) -> DvStreamSource:
    dv = _dv()
    if parts.hostname is None or parts.port is None:
        raise EventSourceError(f"{uri}: expected tcp://HOST:PORT[?imu=PORT2]")
    address = _host_address(uri, parts.hostname)
    imu = _query(uri, parts).get("imu")
    imu_host, imu_port = address, None
    if imu is not None:
        host, sep, port = imu.rpartition(":")
        if not port.isdigit() or not 0 < int(port) < 65536:
            raise EventSourceError(f"{uri}: imu={imu!r} is not a port or HOST:PORT")
        imu_host, imu_port = (_host_address(uri, host) if sep and host else address), int(port)

    def open_inputs() -> DvInputs:
        events = _connect(uri, lambda: dv.io.NetworkReader(address, parts.port), "event")
        return DvInputs(events, None if imu_port is None else
                        _connect(uri, lambda: dv.io.NetworkReader(imu_host, imu_port), "IMU"))

    return DvStreamSource(uri, open_inputs)


def _open_unix(uri: str, parts) -> DvStreamSource:
    dv = _dv()
    if not parts.path:
        raise EventSourceError(f"{uri}: expected unix:///PATH[?imu=/PATH2]")
    imu = _query(uri, parts).get("imu")

    def open_inputs() -> DvInputs:
        events = _connect(uri, lambda: dv.io.NetworkReader(parts.path), "event")
        return DvInputs(events, None if imu is None else _connect(uri, lambda: dv.io.NetworkReader(imu), "IMU"))

    return DvStreamSource(uri, open_inputs)


def _open_camera(uri: str, parts) -> DvStreamSource:
    dv = _dv()
    serial = parts.path or None

    def open_inputs() -> DvInputs:
        found = {device.serialNumber: device for device in dv.io.camera.discover()}
        if not found:
            raise EventSourceError(f"{uri}: no DV camera found on USB (dv_processing.io.camera.discover() "
                                   "lists none; is it plugged in and are the udev rules installed?)")
        if serial is not None and serial not in found:
            raise EventSourceError(f"{uri}: no DV camera with serial {serial!r} on USB (found {sorted(found)})")
        device = found[serial] if serial is not None else next(iter(found.values()))
        try:
            camera = dv.io.camera.open(device)
        except (RuntimeError, IndexError) as err:
            raise EventSourceError(f"{uri}: cannot open the camera {device.serialNumber}: {_one_line(err)}") from None
        if not camera.isEventStreamAvailable():
            raise EventSourceError(f"{uri}: the camera {device.serialNumber} has no event output")
        return DvInputs(camera, camera if camera.isImuStreamAvailable() else None)

    return DvStreamSource(uri, open_inputs)


def _query(uri: str, parts) -> dict[str, str]:
    query = {key: values[-1] for key, values in parse_qs(parts.query).items()}
    unknown = sorted(set(query) - {"imu"})
    if unknown:
        raise EventSourceError(f"{uri}: unknown option(s) {unknown}; the only one is imu=")
    return query


# A URI scheme -> the opener of its source; anything without a scheme is a recording.
SCHEMES: dict[str, Callable[[str, Any], EventSource]] = {"tcp": _open_tcp, "unix": _open_unix, "dv-camera": _open_camera}
URI_FORMS = "dv-camera[:SERIAL], tcp://HOST:PORT[?imu=PORT2], unix:///PATH[?imu=/PATH2] or PATH.aedat4|.npz|.txt"


def open_event_source(uri: str, realtime: bool = False) -> EventSource:
    """Open the source ``uri`` names; ``realtime`` paces a recording to the wall clock."""
    parts = urlsplit("dv-camera:" if uri == "dv-camera" else uri)
    if parts.scheme in SCHEMES:
        return SCHEMES[parts.scheme](uri, parts)
    if parts.scheme and len(parts.scheme) > 1:  # (one letter would be a Windows drive)
        raise EventSourceError(f"{uri}: unknown event source; expected {URI_FORMS}")
    try:
        recording = read_events(uri)
    except (FileNotFoundError, EventInputError, ImportError) as err:
        raise EventSourceError(f"{uri}: {err}" if uri not in str(err) else str(err)) from None
    return RecordingSource(recording, Path(uri).name, realtime=realtime)
