"""Serve an AEDAT4 recording the way DV's network outputs do: to rehearse the runner's
``--events tcp://...`` path (and its reconnects) without a camera or DV.

DV publishes one stream per output, so the events and the IMU go to two ports (or the events to
a UNIX socket); ``dv_processing.io.NetworkWriter`` speaks DV's protocol. Run as a module:

    python -m legged_catch.perception.dv_serve REC.aedat4 7777 --imu-port 7778 --realtime

then ``python -m legged_catch.onboard ... --events "tcp://127.0.0.1:7777?imu=7778"``. The server
streams once every output has a client, and exits like a DV that stops: without waiting for
clients that are still reading (they lose what they had not read).
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

LISTENING = "listening"  # the server's first line on stdout, once its outputs accept clients


def free_port() -> int:
    """A TCP port nobody listens on now (the OS's choice for port 0)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def start_server(recording: Path, events_port: int, imu_port: int | None = None, stop_after: int | None = None,
                 realtime: bool = False, unix_socket: Path | None = None, linger_s: float = 60.0) -> subprocess.Popen:
    """The server in a process of its own (so that it can be stopped like a crashed DV), once it listens."""
    command = [sys.executable, "-m", "legged_catch.perception.dv_serve", str(recording), str(events_port),
               "--linger-s", str(linger_s)]
    if unix_socket is not None:
        command += ["--unix-socket", str(unix_socket)]
    if imu_port is not None:
        command += ["--imu-port", str(imu_port)]
    if stop_after is not None:
        command += ["--stop-after", str(stop_after)]
    if realtime:
        command.append("--realtime")
    process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
    if process.stdout.readline().strip() != LISTENING:
        process.kill()
        raise RuntimeError(f"the DV stream server did not start (exit code {process.wait()})")
    return process


class RecordingServer:
    """DV network outputs for the events (and the IMU) of an AEDAT4 recording.

    dv-processing's writers wait for their clients when they are destroyed; a process that must
    stop like DV does (its clients losing what they had not read) leaves with ``os._exit``.
    """

    def __init__(self, recording: Path, events_port: int, imu_port: int | None = None,
                 unix_socket: Path | None = None) -> None:
        import dv_processing as dv

        self._recording = dv.io.MonoCameraRecording(str(recording))
        name = self._recording.getCameraName()
        event_stream = dv.io.Stream.EventStream(0, "events", name, self._recording.getEventResolution())
        self._writers = [dv.io.NetworkWriter(str(unix_socket), event_stream) if unix_socket
                         else dv.io.NetworkWriter("127.0.0.1", events_port, event_stream)]
        if imu_port is not None:
            self._writers.append(dv.io.NetworkWriter("127.0.0.1", imu_port, dv.io.Stream.IMUStream(0, "imu", name)))

    def run(self, stop_after: int | None = None, realtime: bool = False, linger_s: float = 60.0) -> int:
        """Once every output has a client, stream the packets in time order; returns how many were
        sent. After the last one, wait until the clients leave, at most ``linger_s``."""
        writers, source = self._writers, self._recording
        while not all(writer.getClientCount() for writer in writers):
            time.sleep(0.005)
        sent, started = 0, time.monotonic()
        events = source.getNextEventBatch()
        imu = source.getNextImuBatch() if len(writers) > 1 else None
        first_us = events.getLowestTime() if events is not None else 0
        while events is not None or imu is not None:
            send_events = imu is None or (events is not None and events.getLowestTime() <= imu[0].timestamp)
            t_us = events.getLowestTime() if send_events else imu[0].timestamp
            if realtime:
                time.sleep(max(0.0, (t_us - first_us) * 1e-6 - (time.monotonic() - started)))
            if send_events:
                writers[0].writeEvents(events)
                events = source.getNextEventBatch()
            else:
                writers[1].writeImu(imu)
                imu = source.getNextImuBatch()
            sent += 1
            if stop_after is not None and sent >= stop_after:
                break
        while any(writer.getQueuedPacketCount() for writer in writers):
            time.sleep(0.005)
        deadline = time.monotonic() + linger_s
        while time.monotonic() < deadline and any(writer.getClientCount() for writer in writers):
            time.sleep(0.005)
        return sent


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m legged_catch.perception.dv_serve", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("recording", type=Path, help="an AEDAT4 file with an event stream (and an IMU stream)")
    parser.add_argument("events_port", type=int, help="TCP port of the event stream on 127.0.0.1")
    parser.add_argument("--imu-port", type=int, help="TCP port of the IMU stream (default: no IMU stream)")
    parser.add_argument("--unix-socket", type=Path, help="serve the events on this UNIX socket, not on the port")
    parser.add_argument("--stop-after", type=int, help="stop after this many packets (events and IMU together)")
    parser.add_argument("--realtime", action="store_true", help="pace the packets to their timestamps")
    parser.add_argument("--linger-s", type=float, default=60.0,
                        help="after the last packet, wait this long at most for the clients to leave")
    args = parser.parse_args(argv)
    if not args.recording.is_file():
        parser.error(f"recording not found: {args.recording}")
    server = RecordingServer(args.recording, args.events_port, args.imu_port, args.unix_socket)
    print(LISTENING, flush=True)
    server.run(args.stop_after, args.realtime, args.linger_s)
    sys.stdout.flush()
    os._exit(0)  # leave without destroying the writers (their destructor waits for the clients), like DV stopping


if __name__ == "__main__":
    main()
