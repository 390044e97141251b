"""One UDP socket that sends encoded messages to a fixed peer and receives whole datagrams.

UDP suits the robot link: a late state is worth less than the next one, so nothing is resent;
losses and reordering are the receiver's business (the runner drops and logs them).
"""

from __future__ import annotations

import select
import socket
from dataclasses import dataclass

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
