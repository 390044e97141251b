"""Readers for .npz, text and AEDAT4 event files."""

import sys
import types

import numpy as np
import pytest

from legged_catch.perception import EventInputError, read_events
from legged_catch.perception.event_io import Recording, write_npz


def test_npz_round_trip(tmp_path):
    recording = Recording(
        x=np.array([1, 2, 3], np.int16), y=np.array([4, 5, 6], np.int16), t_us=np.array([10, 20, 30]),
        p=np.array([1, 0, 1], np.int8), width=640, height=480,
        imu_t_us=np.array([0, 1250]), imu_gyro_rad_s=np.zeros((2, 3)), imu_acc_m_s2=np.tile([0, 0, 9.81], (2, 1)),
    )
    write_npz(tmp_path / "events.npz", recording)
    loaded = read_events(tmp_path / "events.npz")
    assert (loaded.width, loaded.height) == (640, 480)
    for field in ("x", "y", "t_us", "p", "imu_t_us", "imu_gyro_rad_s", "imu_acc_m_s2"):
        np.testing.assert_array_equal(getattr(loaded, field), getattr(recording, field))


def test_npz_missing_arrays(tmp_path):
    np.savez(tmp_path / "bad.npz", x=np.zeros(3), y=np.zeros(3))
    with pytest.raises(EventInputError, match=r"missing arrays \['p', 't'\]"):
        read_events(tmp_path / "bad.npz")


def test_text_reader_with_comments_and_seconds(tmp_path):
    path = tmp_path / "events.txt"
    path.write_text("# t x y p\n0.000010 1 2 1\n\n0.000020, 3, 4, 0  # comma separated\n")
    recording = read_events(path, time_unit="s")
    assert recording.t_us.tolist() == [10, 20]
    assert recording.x.tolist() == [1, 3] and recording.p.tolist() == [1, 0]


def test_text_reader_reports_bad_line(tmp_path):
    path = tmp_path / "events.txt"
    path.write_text("10 1 2 1\n20 3 4\n")
    with pytest.raises(EventInputError, match=r"events.txt:2: expected 4 columns"):
        read_events(path)
    path.write_text("10 1 2 one\n")
    with pytest.raises(EventInputError, match=r"events.txt:1: not a number"):
        read_events(path)


def test_missing_and_unknown_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="not found"):
        read_events(tmp_path / "nothing.npz")
    (tmp_path / "events.bag").write_bytes(b"")
    with pytest.raises(EventInputError, match="unknown event file type"):
        read_events(tmp_path / "events.bag")


class _FakeDecoder:
    """Stands in for aedat.Decoder: the packet layout of the PyPI 'aedat' package."""

    def __init__(self, path):
        self.path = path

    def id_to_stream(self):
        return {0: {"type": "events", "width": 640, "height": 480}, 1: {"type": "imus"}}

    def __iter__(self):
        events = np.zeros(2, dtype=[("t", "<u8"), ("x", "<u2"), ("y", "<u2"), ("on", "?")])
        events["t"], events["x"], events["y"], events["on"] = [5, 9], [1, 2], [3, 4], [True, False]
        imu_fields = ["t", "temperature"] + [f"{s}_{a}" for s in ("accelerometer", "gyroscope", "magnetometer") for a in "xyz"]
        imus = np.zeros(1, dtype=[(name, "<u8" if name == "t" else "<f4") for name in imu_fields])
        imus["t"], imus["accelerometer_z"], imus["gyroscope_x"] = 7, 1.0, 180.0
        yield {"stream_id": 0, "events": events}
        yield {"stream_id": 1, "imus": imus}


def test_aedat4_reader_converts_units(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "aedat", types.SimpleNamespace(Decoder=_FakeDecoder))
    path = tmp_path / "rec.aedat4"
    path.write_bytes(b"#!AER-DAT4.0\r\n")
    recording = read_events(path)
    assert (recording.width, recording.height) == (640, 480)
    assert recording.t_us.tolist() == [5, 9] and recording.p.tolist() == [1, 0]
    np.testing.assert_allclose(recording.imu_gyro_rad_s, [[np.pi, 0.0, 0.0]], rtol=1e-6)  # deg/s -> rad/s
    np.testing.assert_allclose(recording.imu_acc_m_s2, [[0.0, 0.0, 9.80665]], rtol=1e-6)  # g -> m/s^2


def test_aedat4_with_the_real_decoder_rejects_garbage(tmp_path):
    path = tmp_path / "broken.aedat4"
    path.write_bytes(b"not an aedat file")
    with pytest.raises(EventInputError, match="not a readable AEDAT4 file"):
        read_events(path)


def test_aedat4_written_by_dv_processing_reads_back(tmp_path):
    """A real AEDAT4 file (iniVation's own writer) with an event and an IMU stream, through the aedat decoder."""
    import dv_processing as dv

    path = tmp_path / "real.aedat4"
    config = dv.io.MonoCameraWriter.Config("DVXplorer_test")
    config.addEventStream((640, 480))
    config.addImuStream()
    writer = dv.io.MonoCameraWriter(str(path), config)
    events = dv.EventStore()
    for t, x, y, p in [(1000, 10, 20, True), (1500, 639, 479, False), (2000, 0, 0, True)]:
        events.push_back(t, x, y, p)
    writer.writeEvents(events)
    # timestamp, temperature, accelerometer xyz [g], gyroscope xyz [deg/s], magnetometer xyz
    writer.writeImu(dv.IMU(1200, 25.0, 0.0, 0.0, 1.0, 90.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    del writer  # closes the file
    recording = read_events(path)
    assert (recording.width, recording.height) == (640, 480)
    assert recording.x.tolist() == [10, 639, 0] and recording.y.tolist() == [20, 479, 0]
    assert recording.t_us.tolist() == [1000, 1500, 2000] and recording.p.tolist() == [1, 0, 1]
    assert recording.imu_t_us.tolist() == [1200]
    np.testing.assert_allclose(recording.imu_gyro_rad_s, [[np.pi / 2, 0.0, 0.0]], rtol=1e-6)
    np.testing.assert_allclose(recording.imu_acc_m_s2, [[0.0, 0.0, 9.80665]], rtol=1e-6)


def test_write_aedat4_round_trip(tmp_path):
    """Our AEDAT4 writer (dv-processing's MonoCameraWriter) reads back through the aedat decoder."""
    from legged_catch.perception.event_io import write_aedat4
    from legged_catch.perception.synthetic import uniform_recording

    original = uniform_recording(20_000, 50, width=320, height=240, seed=3, t0_us=1_000_250)
    write_aedat4(tmp_path / "out.aedat4", original, "DVXplorer_TEST")
    back = read_events(tmp_path / "out.aedat4")
    assert (back.width, back.height) == (320, 240) and back.t_us.size == 20 * 50
    for name in ("x", "y", "t_us"):
        assert np.array_equal(getattr(back, name), getattr(original, name)), name
    assert np.array_equal(back.p, original.p)
    assert np.array_equal(back.imu_t_us, original.imu_t_us)
    np.testing.assert_allclose(back.imu_gyro_rad_s, original.imu_gyro_rad_s, rtol=1e-6)
    np.testing.assert_allclose(back.imu_acc_m_s2, original.imu_acc_m_s2, rtol=1e-6)


def test_write_aedat4_refusals(tmp_path):
    from legged_catch.perception.event_io import write_aedat4

    t = np.array([5, 3, 9])
    with pytest.raises(EventInputError, match="needs the sensor size"):
        write_aedat4(tmp_path / "a.aedat4", Recording(x=t, y=t, t_us=t, p=t % 2))
    with pytest.raises(EventInputError, match="not in time order"):
        write_aedat4(tmp_path / "b.aedat4", Recording(x=t, y=t, t_us=t, p=t % 2, width=10, height=10))
