"""Event sources: recordings, DV network streams on loopback (iniVation's own writer), the camera's error."""

from __future__ import annotations

import hashlib
import time
from pathlib import Path

import numpy as np
import pytest

from legged_catch.perception import read_events
from legged_catch.perception.event_io import Recording, write_npz
from legged_catch.perception.events import EventPacket, ImuPacket
from legged_catch.perception.sources import EventSourceError, open_event_source
from legged_catch.perception.dv_serve import free_port, start_server
from tests.perception.dv_streams import CAMERA_NAME, write_test_recording


@pytest.fixture(scope="module")
def recording_path(tmp_path_factory) -> Path:
    return write_test_recording(tmp_path_factory.mktemp("dv") / "throw.aedat4")


def _checksum(*arrays: np.ndarray) -> str:
    digest = hashlib.sha256()
    for array in arrays:
        digest.update(np.ascontiguousarray(array).tobytes())
    return digest.hexdigest()


def _events_digest(x, y, t_us, p) -> tuple[int, str]:
    """Count and checksum of events in a fixed dtype (polarity as 0/1)."""
    return len(t_us), _checksum(np.asarray(x, np.int16), np.asarray(y, np.int16), np.asarray(t_us, np.int64),
                                (np.asarray(p) > 0).astype(np.uint8))


def _collect(source, events_wanted: int, imu_wanted: int, timeout_s: float = 20.0):
    events, imu, order = [], [], []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and (sum(map(len, events)) < events_wanted
                                           or sum(len(s.t_us) for s in imu) < imu_wanted):
        for packet in source.poll():
            (events if isinstance(packet, EventPacket) else imu).append(packet)
            order.append(int(packet.t_us[0]))
        time.sleep(0.002)
    return events, imu, order


def _digest_of_packets(events: list[EventPacket]) -> tuple[int, str]:
    return _events_digest(*(np.concatenate([getattr(e, f) for e in events]) for f in ("x", "y", "t_us", "p")))


def test_recording_source_replays_the_file_in_order(recording_path):
    reference = read_events(recording_path)
    with open_event_source(str(recording_path)) as source:
        assert source.resolution == (640, 480) and source.has_imu
        packets = list(source)
        assert source.ended
    events = [p for p in packets if isinstance(p, EventPacket)]
    imu = [p for p in packets if isinstance(p, ImuPacket)]
    assert _digest_of_packets(events) == _events_digest(reference.x, reference.y, reference.t_us, reference.p)
    np.testing.assert_array_equal(np.concatenate([s.t_us for s in imu]), reference.imu_t_us)
    np.testing.assert_allclose(np.concatenate([s.gyro for s in imu]), reference.imu_gyro_rad_s)
    starts = [int(p.t_us[0]) for p in packets]
    assert starts == sorted(starts)  # events and IMU merged in time order


def test_recording_source_paced_to_real_time(tmp_path):
    t_us = np.arange(0, 10_000, 100)  # 10 ms of events, 100 per ms
    write_npz(tmp_path / "ev.npz", Recording(x=t_us % 5, y=t_us % 3, t_us=t_us, p=t_us % 2, width=5, height=3))
    now = [100.0]
    source = open_event_source(str(tmp_path / "ev.npz"), realtime=True)
    source.clock = lambda: now[0]
    assert sum(map(len, source.poll())) == 10  # the first millisecond's packet
    now[0] += 0.0045
    assert int(source.poll()[-1].t_us[0]) == 4000  # packets that started by 4.5 ms
    assert not source.ended
    now[0] += 1.0
    source.poll()
    assert source.ended and source.poll() == [] and source.resolution == (5, 3) and not source.has_imu


def test_text_recording_without_a_size(tmp_path):
    (tmp_path / "ev.txt").write_text("10 1 2 1\n20 3 4 0\n")
    source = open_event_source(str(tmp_path / "ev.txt"))
    assert source.resolution is None
    (packet,) = source.poll()
    assert packet.t_us.tolist() == [10, 20] and packet.p.tolist() == [1, -1]


def test_bad_recordings_and_uris_are_one_line_errors(tmp_path):
    (tmp_path / "unsorted.txt").write_text("20 1 2 1\n10 3 4 0\n")
    cases = {
        str(tmp_path / "missing.aedat4"): "event file not found",
        str(tmp_path / "unsorted.txt"): "unsorted.txt: timestamps go backwards",
        "http://camera:80": "unknown event source",
        "tcp://127.0.0.1": "expected tcp://HOST:PORT",
        "tcp://127.0.0.1:9?gyro=3": "unknown option(s) ['gyro']",
        "tcp://127.0.0.1:9?imu=x": "imu='x' is not a port",
        "tcp://no-such-host.invalid:7777": "unknown host 'no-such-host.invalid'",
    }
    for uri, message in cases.items():
        with pytest.raises(EventSourceError) as err:
            open_event_source(uri)
        assert message in str(err.value) and "\n" not in str(err.value)


def test_tcp_stream_delivers_the_recording_in_order(recording_path):
    """DV's two outputs (events, IMU) on loopback: the same events in the same order as the file."""
    reference = read_events(recording_path)
    events_port, imu_port = free_port(), free_port()
    writer = start_server(recording_path, events_port, imu_port)
    try:
        with open_event_source(f"tcp://127.0.0.1:{events_port}?imu={imu_port}") as source:
            assert (source.resolution, source.camera_name, source.has_imu) == ((640, 480), CAMERA_NAME, True)
            events, imu, _ = _collect(source, len(reference.t_us), len(reference.imu_t_us))
    finally:
        writer.kill()
        writer.wait()
    assert _digest_of_packets(events) == _events_digest(reference.x, reference.y, reference.t_us, reference.p)
    np.testing.assert_array_equal(np.concatenate([s.t_us for s in imu]), reference.imu_t_us)
    np.testing.assert_allclose(np.concatenate([s.gyro for s in imu]), reference.imu_gyro_rad_s, rtol=1e-6)
    np.testing.assert_allclose(np.concatenate([s.acc for s in imu]), reference.imu_acc_m_s2, rtol=1e-6)


def test_unix_socket_stream_without_imu(recording_path, tmp_path):
    reference = read_events(recording_path)
    socket_path = tmp_path / "events.sock"
    writer = start_server(recording_path, 0, unix_socket=socket_path)
    try:
        with open_event_source(f"unix://{socket_path}") as source:
            assert not source.has_imu
            events, _, _ = _collect(source, len(reference.t_us), 0)
    finally:
        writer.kill()
        writer.wait()
    assert _digest_of_packets(events) == _events_digest(reference.x, reference.y, reference.t_us, reference.p)


def test_a_stopped_stream_is_reconnected(recording_path):
    port = free_port()
    first = start_server(recording_path, port, stop_after=50, linger_s=0.2)
    source = open_event_source(f"tcp://127.0.0.1:{port}")
    try:
        events, _, _ = _collect(source, 50 * 150, 0)
        first.wait(timeout=20)
        deadline = time.monotonic() + 10
        while source.connected and time.monotonic() < deadline:
            source.poll()
            time.sleep(0.01)
        assert not source.connected and source.connections == 1
        for _ in range(3):  # nobody listens: retries fail quietly
            source.poll()
        second = start_server(recording_path, port)
        try:
            more, _, _ = _collect(source, 60_000, 0)
        finally:
            second.kill()
            second.wait()
    finally:
        source.close()
    assert source.connections == 2 and sum(map(len, events)) == 50 * 150 and sum(map(len, more)) == 60_000


def test_refused_connection_and_wrong_stream_are_clear(recording_path):
    port = free_port()
    with pytest.raises(EventSourceError, match=rf"tcp://127.0.0.1:{port}: cannot connect to the event stream: "
                                               r"connect: Connection refused$"):
        open_event_source(f"tcp://127.0.0.1:{port}")
    events_port, imu_port = free_port(), free_port()
    writer = start_server(recording_path, events_port, imu_port)
    try:  # the IMU output given as the event stream
        with pytest.raises(EventSourceError, match="the event connection carries no event stream"):
            open_event_source(f"tcp://127.0.0.1:{imu_port}")
    finally:
        writer.kill()
        writer.wait()


def test_camera_without_a_device_is_a_clear_error():
    with pytest.raises(EventSourceError, match=r"^dv-camera: no DV camera found on USB"):
        open_event_source("dv-camera")
    with pytest.raises(EventSourceError, match=r"^dv-camera:DXA00093: no DV camera found on USB"):
        open_event_source("dv-camera:DXA00093")
