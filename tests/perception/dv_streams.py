"""A real AEDAT4 test recording (iniVation's writer) and a DV network output streaming it.

``write_test_recording`` writes a DVXplorer-sized recording with an event and an IMU stream by
``dv_processing.io.MonoCameraWriter``; run as a module, this file streams such a recording
through ``dv_processing.io.NetworkWriter`` on 127.0.0.1 the way DV's network outputs do (one
stream per port), in a process of its own so that a test can stop it like a crashed DV:

    python -m tests.perception.dv_streams REC.aedat4 EVENTS_PORT [--imu-port P] [--stop-after N] [--realtime]
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

CAMERA_NAME = "DVXplorer_DXA00093"
RESOLUTION = (640, 480)
T0_US = 1_766_000_000_000_000  # live DV cameras stamp events in microseconds since the epoch
ROOT = Path(__file__).resolve().parents[2]


def write_test_recording(path: Path, duration_us: int = 400_000, events_per_ms: int = 150, seed: int = 0) -> Path:
    """Random events in 1 ms packets plus a 1 kHz IMU (0.1 g sideways, 30 deg/s about y)."""
    import dv_processing as dv

    rng = np.random.default_rng(seed)
    config = dv.io.MonoCameraWriter.Config(CAMERA_NAME)
    config.addEventStream(RESOLUTION)
    config.addImuStream()
    writer = dv.io.MonoCameraWriter(str(path), config)
    for ms in range(duration_us // 1000):
        t = np.sort(rng.integers(0, 1000, events_per_ms)) + T0_US + ms * 1000
        x, y = rng.integers(0, RESOLUTION[0], events_per_ms), rng.integers(0, RESOLUTION[1], events_per_ms)
        p = rng.integers(0, 2, events_per_ms).astype(bool)
        events = dv.EventStore()
        for i in range(events_per_ms):
            events.push_back(int(t[i]), int(x[i]), int(y[i]), bool(p[i]))
        writer.writeEvents(events)
        # timestamp, temperature, accelerometer xyz [g], gyroscope xyz [deg/s], magnetometer xyz
        writer.writeImu(dv.IMU(T0_US + ms * 1000 + 500, 25.0, 0.1, -1.0, 0.0, 0.0, 30.0, 0.0, 0.0, 0.0, 0.0))
    del writer  # closes the file
    return path


def free_port() -> int:
    """A TCP port nobody listens on now (the OS's choice for port 0)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def start_stream(recording: Path, events_port: int, imu_port: int | None = None, stop_after: int | None = None,
                 realtime: bool = False, unix_socket: Path | None = None, linger_s: float = 60.0) -> subprocess.Popen:
    """The streaming process, once its outputs listen; it streams when every output has a client.

    After the last packet it stays until its clients leave, at most ``linger_s`` (a short linger
    is a DV that stops: the clients lose what they had not read).
    """
    command = [sys.executable, "-m", "tests.perception.dv_streams", str(recording), str(events_port),
               "--linger-s", str(linger_s)]
    if unix_socket is not None:
        command += ["--unix-socket", str(unix_socket)]
    if imu_port is not None:
        command += ["--imu-port", str(imu_port)]
    if stop_after is not None:
        command += ["--stop-after", str(stop_after)]
    if realtime:
        command.append("--realtime")
    process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, text=True, env={"PYTHONPATH": str(ROOT)})
    if process.stdout.readline().strip() != "listening":
        process.kill()
        raise RuntimeError(f"the DV stream process did not start (exit code {process.wait()})")
    return process


def _stream(args: argparse.Namespace) -> None:
    import dv_processing as dv

    recording = dv.io.MonoCameraRecording(str(args.recording))
    name = recording.getCameraName()
    event_stream = dv.io.Stream.EventStream(0, "events", name, recording.getEventResolution())
    writers = [dv.io.NetworkWriter(str(args.unix_socket), event_stream) if args.unix_socket
               else dv.io.NetworkWriter("127.0.0.1", args.events_port, event_stream)]
    if args.imu_port is not None:
        writers.append(dv.io.NetworkWriter("127.0.0.1", args.imu_port, dv.io.Stream.IMUStream(0, "imu", name)))
    print("listening", flush=True)
    while not all(writer.getClientCount() for writer in writers):
        time.sleep(0.005)
    sent, started = 0, time.monotonic()
    events = recording.getNextEventBatch()
    imu = recording.getNextImuBatch() if args.imu_port is not None else None
    first_us = events.getLowestTime()
    while events is not None or imu is not None:
        # Events and IMU in time order, as a camera produces them.
        send_events = imu is None or (events is not None and events.getLowestTime() <= imu[0].timestamp)
        t_us = events.getLowestTime() if send_events else imu[0].timestamp
        if args.realtime:
            time.sleep(max(0.0, (t_us - first_us) * 1e-6 - (time.monotonic() - started)))
        if send_events:
            writers[0].writeEvents(events)
            events = recording.getNextEventBatch()
        else:
            writers[1].writeImu(imu)
            imu = recording.getNextImuBatch()
        sent += 1
        if args.stop_after is not None and sent >= args.stop_after:
            break
    while any(writer.getQueuedPacketCount() for writer in writers):
        time.sleep(0.005)
    # Stay until the clients leave (or --linger-s): a closed connection loses what they did not read yet.
    deadline = time.monotonic() + args.linger_s
    while time.monotonic() < deadline and any(writer.getClientCount() for writer in writers):
        time.sleep(0.005)
    print("done", flush=True)
    sys.stdout.flush()
    os._exit(0)  # leave without destroying the writers (their destructor waits for the clients), like DV stopping


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("recording", type=Path)
    parser.add_argument("events_port", type=int)
    parser.add_argument("--imu-port", type=int)
    parser.add_argument("--unix-socket", type=Path, help="serve the events on this UNIX socket, not on the port")
    parser.add_argument("--stop-after", type=int, help="stop after this many packets (events and IMU together)")
    parser.add_argument("--realtime", action="store_true", help="pace the packets to their timestamps")
    parser.add_argument("--linger-s", type=float, default=60.0,
                        help="after the last packet, wait this long at most for the clients to leave")
    _stream(parser.parse_args())


if __name__ == "__main__":
    main()
