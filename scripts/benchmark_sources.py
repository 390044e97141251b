"""Does the live event source keep up? A recording over DV's TCP stream, read while the reader is busy.

The runner polls its event source between frontend updates, so the source must not lose events
while the frontend works. This writes a test recording with iniVation's writer (random events in
1 ms packets, a 1 kHz IMU), streams it through ``dv_processing.io.NetworkWriter`` on 127.0.0.1 (a
process of its own, as DV would be) and reads it with ``open_event_source``: paced to real time
(as a camera sends) with the reader spinning in Python (holding the GIL, like the frontend's
Python parts) for ``--busy-ms`` between polls, and once unpaced (the whole file as one burst).
The file itself, read through the same interface, is the reference.

    PYTHONPATH=$PWD python scripts/benchmark_sources.py --events-per-ms 1000 --duration-ms 1000 --busy-ms 0 20 100 500
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from legged_catch.perception.dv_serve import free_port, start_server
from legged_catch.perception.event_io import write_aedat4
from legged_catch.perception.events import EventPacket
from legged_catch.perception.sources import open_event_source
from legged_catch.perception.synthetic import uniform_recording


def spin(seconds: float) -> None:
    """Busy in Python (a sleep would release the GIL and hide a starved reader)."""
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        pass


def read(uri: str, events_wanted: int, busy_s: float, timeout_s: float) -> tuple[float, int]:
    """(seconds from opening ``uri`` to its last event or the timeout, events received)."""
    events = 0
    started = time.perf_counter()
    deadline = time.monotonic() + timeout_s
    with open_event_source(uri) as source:
        while events < events_wanted and time.monotonic() < deadline:
            events += sum(len(p) for p in source.poll() if isinstance(p, EventPacket))
            spin(busy_s)
    return time.perf_counter() - started, events


def read_stream(path: Path, events_wanted: int, realtime: bool, busy_s: float, timeout_s: float) -> tuple[float, int]:
    events_port, imu_port = free_port(), free_port()
    writer = start_server(path, events_port, imu_port, realtime=realtime)
    try:
        return read(f"tcp://127.0.0.1:{events_port}?imu={imu_port}", events_wanted, busy_s, timeout_s)
    finally:
        writer.kill()
        writer.wait()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--events-per-ms", type=int, default=1000, help="event rate of the recording (1000: 1 Mev/s)")
    parser.add_argument("--duration-ms", type=int, default=1000, help="length of the recording")
    parser.add_argument("--busy-ms", type=float, nargs="+", default=[0.0, 20.0, 100.0, 500.0],
                        help="time the reader spends elsewhere between two polls (paced runs)")
    parser.add_argument("--timeout-s", type=float, default=10.0,
                        help="stop waiting for missing events this long after opening the source")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        print(f"writing {args.duration_ms} ms at {args.events_per_ms} events/ms ...", flush=True)
        path = Path(folder) / "bench.aedat4"
        write_aedat4(path, uniform_recording(args.duration_ms * 1000, args.events_per_ms))
        wanted = args.duration_ms * args.events_per_ms
        rows.append(("file, unpaced", 0.0, *read(str(path), wanted, 0.0, args.timeout_s)))
        rows.append(("tcp, unpaced burst", 0.0, *read_stream(path, wanted, False, 0.0, args.timeout_s)))
        for busy_ms in args.busy_ms:
            print(f"tcp paced, reader busy {busy_ms:g} ms between polls ...", flush=True)
            rows.append(("tcp, paced", busy_ms, *read_stream(path, wanted, True, busy_ms / 1e3, args.timeout_s)))
    print(f"\n{'source':<20} {'busy ms':>8} {'events':>9} {'of':>9} {'lost %':>7} {'seconds':>8}")
    for name, busy_ms, seconds, events in rows:
        print(f"{name:<20} {busy_ms:>8g} {events:>9} {wanted:>9} {100 * (1 - events / wanted):>7.1f} {seconds:>8.2f}")


if __name__ == "__main__":
    main()
