"""Start ``python -m legged_catch.onboard`` as its own process, as it would run on the robot PC."""

from __future__ import annotations

import json
import re
import selectors
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

from legged_catch import ROOT_DIR
from legged_catch.onboard.transport import UdpAddress

_LISTENING = re.compile(r"listening on ([\d.]+):(\d+)")


class RunnerProcess:
    """Context manager: the runner listens on a free loopback port and sends targets to ``robot``.

    On exit it is stopped with SIGTERM and its stats file (drops, timings) is read back.
    """

    def __init__(self, policy: Path, robot: UdpAddress, extra_args: tuple[str, ...] = (), start_timeout_s: float = 60.0):
        self.policy, self.robot, self.extra_args, self.start_timeout_s = policy, robot, extra_args, start_timeout_s
        self._dir = tempfile.TemporaryDirectory(prefix="legged_catch_runner_")
        self.stats_path = Path(self._dir.name) / "runner_stats.json"
        self.log_path = Path(self._dir.name) / "runner.log"
        self.stats: dict | None = None
        self.log_text = ""
        self.address: UdpAddress | None = None

    def __enter__(self) -> "RunnerProcess":
        command = [sys.executable, "-m", "legged_catch.onboard", "--policy", str(self.policy),
                   "--bind", "127.0.0.1:0", "--robot", f"{self.robot.host}:{self.robot.port}",
                   "--stats-json", str(self.stats_path), "--log-level", "WARNING", *self.extra_args]
        self._log = open(self.log_path, "w")
        self.process = subprocess.Popen(command, cwd=ROOT_DIR, stdout=subprocess.PIPE, stderr=self._log, text=True)
        line = self._read_banner()
        match = _LISTENING.search(line)
        if match is None:
            self._stop()
            raise RuntimeError(f"the onboard runner did not start: {line.strip() or self.log_path.read_text().strip()}")
        self.address = UdpAddress(match.group(1), int(match.group(2)))
        return self

    def _read_banner(self) -> str:
        selector = selectors.DefaultSelector()
        selector.register(self.process.stdout, selectors.EVENT_READ)
        ready = selector.select(self.start_timeout_s)
        selector.close()
        return self.process.stdout.readline() if ready else ""

    def _stop(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._log.close()

    def __exit__(self, *exc) -> None:
        self._stop()
        if self.stats_path.is_file():
            self.stats = json.loads(self.stats_path.read_text())
        self.log_text = self.log_path.read_text()
        self._dir.cleanup()
