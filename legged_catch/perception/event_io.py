"""Readers for recorded event streams: AEDAT4 (DV software), numpy ``.npz`` and text ``t x y p``;
writers for ``.npz`` and AEDAT4.

Each reader returns a :class:`Recording` of raw arrays; validation against the sensor size
happens in :func:`legged_catch.perception.events.make_event_packet` when the events are pushed
into the frontend, so a reader only has to reject files it cannot parse.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from legged_catch.perception.events import EventInputError

# DV stores IMU samples in g and deg/s (AEDAT4 IMU stream); the frontend expects SI units.
STANDARD_GRAVITY_M_S2 = 9.80665
TIME_UNIT_TO_US = {"us": 1.0, "ms": 1e3, "s": 1e6}


@dataclass(frozen=True)
class Recording:
    """Raw events (and IMU samples where the file has them) read from a file."""

    x: np.ndarray
    y: np.ndarray
    t_us: np.ndarray
    p: np.ndarray
    width: int | None = None
    height: int | None = None
    imu_t_us: np.ndarray | None = None
    imu_gyro_rad_s: np.ndarray | None = None
    imu_acc_m_s2: np.ndarray | None = None


def read_events(path: str | Path, time_unit: Literal["us", "ms", "s"] = "us") -> Recording:
    """Read ``path`` by its suffix: ``.aedat4``, ``.npz``, or ``.txt`` / ``.csv`` / ``.dat`` (text)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"event file not found: {path}")
    suffix = path.suffix.lower()
    if suffix == ".aedat4":
        return read_aedat4(path)
    if suffix == ".npz":
        return read_npz(path)
    if suffix in (".txt", ".csv", ".dat"):
        return read_text(path, time_unit=time_unit)
    raise EventInputError(f"unknown event file type {suffix!r} for {path}; expected .aedat4, .npz or .txt")


def read_npz(path: str | Path) -> Recording:
    """Read an ``.npz`` with arrays ``x``, ``y``, ``t_us`` (or ``t``, microseconds), ``p``.

    Optional: scalars ``width``, ``height``; IMU arrays ``imu_t_us``, ``imu_gyro_rad_s`` and
    ``imu_acc_m_s2`` (camera frame).
    """
    with np.load(Path(path), allow_pickle=False) as data:
        keys = set(data.files)
        time_key = "t_us" if "t_us" in keys else "t"
        missing = {"x", "y", "p", time_key} - keys
        if missing:
            raise EventInputError(f"{path}: missing arrays {sorted(missing)} (has {sorted(keys)})")
        imu_keys = ("imu_t_us", "imu_gyro_rad_s", "imu_acc_m_s2")
        imu = [data[k] if k in keys else None for k in imu_keys]
        if any(a is not None for a in imu) and any(a is None for a in imu):
            raise EventInputError(f"{path}: IMU data needs all of {imu_keys}")
        return Recording(
            x=data["x"], y=data["y"], t_us=data[time_key], p=data["p"],
            width=int(data["width"]) if "width" in keys else None,
            height=int(data["height"]) if "height" in keys else None,
            imu_t_us=imu[0], imu_gyro_rad_s=imu[1], imu_acc_m_s2=imu[2],
        )


def read_text(path: str | Path, time_unit: Literal["us", "ms", "s"] = "us") -> Recording:
    """Read whitespace- or comma-separated ``t x y p`` lines; ``#`` starts a comment."""
    if time_unit not in TIME_UNIT_TO_US:
        raise EventInputError(f"time_unit must be one of {sorted(TIME_UNIT_TO_US)}, got {time_unit!r}")
    rows = []
    with open(path, encoding="utf-8") as handle:
        for line_no, line in enumerate(handle, start=1):
            fields = line.split("#", 1)[0].replace(",", " ").split()
            if not fields:
                continue
            if len(fields) != 4:
                raise EventInputError(f"{path}:{line_no}: expected 4 columns 't x y p', got {len(fields)}")
            try:
                rows.append([float(v) for v in fields])
            except ValueError as err:
                raise EventInputError(f"{path}:{line_no}: not a number ({err})") from None
    table = np.asarray(rows, dtype=float).reshape(-1, 4)
    t_us = np.round(table[:, 0] * TIME_UNIT_TO_US[time_unit]).astype(np.int64)
    return Recording(x=table[:, 1], y=table[:, 2], t_us=t_us, p=table[:, 3])


def read_aedat4(path: str | Path) -> Recording:
    """Read the first event stream (and the IMU stream, if any) of an AEDAT4 file with PyPI ``aedat``."""
    try:
        import aedat
    except ImportError as err:
        raise ImportError("reading AEDAT4 needs the 'aedat' package: pip install aedat") from err
    try:
        decoder = aedat.Decoder(str(path))
    except Exception as err:  # the Rust decoder raises plain exceptions for corrupt files
        raise EventInputError(f"{path}: not a readable AEDAT4 file ({err})") from err
    streams = decoder.id_to_stream()
    event_ids = [sid for sid, info in streams.items() if info["type"] == "events"]
    if not event_ids:
        raise EventInputError(f"{path}: no event stream in the file (streams: {streams})")
    event_id = event_ids[0]
    events, imus = [], []
    for packet in decoder:
        if packet["stream_id"] == event_id and "events" in packet:
            events.append(packet["events"])
        elif "imus" in packet:
            imus.append(packet["imus"])
    table = np.concatenate(events) if events else np.zeros(0, dtype=[("t", "i8"), ("x", "i2"), ("y", "i2"), ("on", "?")])
    polarity_key = "on" if "on" in table.dtype.names else "p"
    recording = dict(
        x=table["x"], y=table["y"], t_us=table["t"].astype(np.int64), p=table[polarity_key].astype(np.int8),
        width=int(streams[event_id]["width"]), height=int(streams[event_id]["height"]),
    )
    if imus:
        imu = np.concatenate(imus)
        axes = ("x", "y", "z")
        recording.update(
            imu_t_us=imu["t"].astype(np.int64),
            imu_gyro_rad_s=np.deg2rad(np.stack([imu[f"gyroscope_{a}"] for a in axes], axis=1).astype(float)),
            imu_acc_m_s2=np.stack([imu[f"accelerometer_{a}"] for a in axes], axis=1).astype(float) * STANDARD_GRAVITY_M_S2,
        )
    return Recording(**recording)


def write_npz(path: str | Path, recording: Recording) -> None:
    """Write ``recording`` in the layout :func:`read_npz` reads."""
    arrays = {"x": recording.x, "y": recording.y, "t_us": recording.t_us, "p": recording.p}
    if recording.width is not None and recording.height is not None:
        arrays.update(width=np.int64(recording.width), height=np.int64(recording.height))
    if recording.imu_t_us is not None:
        arrays.update(imu_t_us=recording.imu_t_us, imu_gyro_rad_s=recording.imu_gyro_rad_s, imu_acc_m_s2=recording.imu_acc_m_s2)
    np.savez_compressed(Path(path), **arrays)


def write_aedat4(path: str | Path, recording: Recording, camera_name: str = "DVXplorer_RECORDING",
                 packet_us: int = 1000) -> None:
    """Write ``recording`` as DV would (dv-processing's ``MonoCameraWriter``): the events in packets of
    ``packet_us``, each followed by the IMU samples of its time (in g and deg/s), e.g. to serve it
    with :mod:`legged_catch.perception.dv_serve`. One ``push_back`` per event: about 10 us each."""
    import dv_processing as dv

    if recording.width is None or recording.height is None:
        raise EventInputError(f"{path}: an AEDAT4 event stream needs the sensor size (the recording has none)")
    config = dv.io.MonoCameraWriter.Config(camera_name)
    config.addEventStream((int(recording.width), int(recording.height)))
    has_imu = recording.imu_t_us is not None
    if has_imu:
        config.addImuStream()
    writer = dv.io.MonoCameraWriter(str(path), config)
    t_us = np.asarray(recording.t_us, dtype=np.int64)
    imu_t = np.asarray(recording.imu_t_us, dtype=np.int64) if has_imu else np.zeros(0, dtype=np.int64)
    if np.any(np.diff(t_us) < 0) or np.any(np.diff(imu_t) < 0):
        raise EventInputError(f"{path}: the recording's events or IMU samples are not in time order")
    times = np.concatenate([t_us, imu_t])
    if times.size == 0:
        del writer
        return
    if has_imu:
        acc_g = np.asarray(recording.imu_acc_m_s2, dtype=float) / STANDARD_GRAVITY_M_S2
        gyro_deg_s = np.rad2deg(np.asarray(recording.imu_gyro_rad_s, dtype=float))
    start = int(times.min()) // packet_us * packet_us
    for first in range(start, int(times.max()) + 1, packet_us):
        lo, hi = np.searchsorted(t_us, [first, first + packet_us])
        if hi > lo:
            events = dv.EventStore()
            for i in range(lo, hi):
                events.push_back(int(t_us[i]), int(recording.x[i]), int(recording.y[i]), bool(recording.p[i] > 0))
            writer.writeEvents(events)
        for j in range(*np.searchsorted(imu_t, [first, first + packet_us])):
            writer.writeImu(dv.IMU(int(imu_t[j]), 25.0, *acc_g[j], *gyro_deg_s[j], 0.0, 0.0, 0.0))
    del writer  # closes the file
