"""One UDP socket that sends encoded messages to a fixed peer and receives whole datagrams.

UDP suits the robot link: a late state is worth less than the next one, so nothing is resent;
losses and reordering are the receiver's business (the runner drops and logs them). ``WireFaults``
describes a lossy, jittery link, which the simulated robot's bridge plays in both directions.
"""

from __future__ import annotations

import select
import socket
from dataclasses import dataclass

import numpy as np

from legged_catch.onboard.messages import Message, encode

MAX_DATAGRAM = 65507


@dataclass(frozen=True)
class UdpAddress:
    host: str = "127.0.0.1"
    port: int = 0  # 0: let the OS choose (read it back from UdpEndpoint.address)

    @classmethod
    def parse(cls, text: str) -> "UdpAddress":
        """``host:port`` as on the command line."""
        host, sep, port = text.rpartition(":")
        if not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
            raise ValueError(f"address must be host:port, got {text!r}")
        return cls(host, int(port))


@dataclass(frozen=True)
class WireFaults:
    """What a faulty link does to every datagram, in each direction: lose it with probability ``drop``, else
    delay it by a uniform random time in [0, ``jitter_s``] (so that later datagrams may overtake it)."""

    drop: float = 0.0
    jitter_s: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not 0.0 <= self.drop <= 1.0:
            raise ValueError(f"drop must be a share of datagrams in [0, 1], got {self.drop}")
        if not (np.isfinite(self.jitter_s) and self.jitter_s >= 0.0):
            raise ValueError(f"jitter must be a non-negative time, got {self.jitter_s} s")

    @property
    def active(self) -> bool:
        return self.drop > 0 or self.jitter_s > 0


class FaultyLink:
    """One direction of a faulty wire: the fate of each datagram put on it."""

    def __init__(self, faults: WireFaults, rng: np.random.Generator):
        self.faults, self.rng = faults, rng

    def delay_us(self) -> int | None:
        """Microseconds until the next datagram arrives, or None when it is lost."""
        if self.faults.drop > 0 and self.rng.random() < self.faults.drop:
            return None
        return int(round(self.rng.uniform(0.0, self.faults.jitter_s) * 1e6)) if self.faults.jitter_s > 0 else 0


class UdpEndpoint:
    """Bound socket plus a per-type sequence counter for what it sends."""

    def __init__(self, bind: UdpAddress, peer: UdpAddress | None = None):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 * 1024 * 1024)
        self.sock.bind((bind.host, bind.port))
        self.sock.setblocking(False)
        self.peer = peer
        self._seq: dict[type, int] = {}

    @property
    def address(self) -> UdpAddress:
        host, port = self.sock.getsockname()
        return UdpAddress(host, port)

    def send(self, message: Message) -> None:
        if self.peer is None:
            raise RuntimeError("this endpoint has no peer to send to")
        seq = self._seq.get(type(message), 0)
        self._seq[type(message)] = seq + 1
        self.sock.sendto(encode(message, seq), (self.peer.host, self.peer.port))

    def receive(self, timeout_s: float) -> list[bytes]:
        """Every datagram waiting now, or that arrives within ``timeout_s`` (maybe none)."""
        readable, _, _ = select.select([self.sock], [], [], max(timeout_s, 0.0))
        datagrams = []
        while readable:
            try:
                datagrams.append(self.sock.recv(MAX_DATAGRAM))
            except BlockingIOError:
                break
        return datagrams

    def close(self) -> None:
        self.sock.close()

    def __enter__(self) -> "UdpEndpoint":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
