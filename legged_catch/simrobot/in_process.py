"""The bridge's endpoint for a runner in this process: the same messages, byte for byte, without sockets.

Sim-only estimators (truth_estimator.py) need the simulation's knowledge of each throw, which the
runner's own process cannot get over the message interface; the runner core is the same class.
"""

from __future__ import annotations

from legged_catch.onboard.messages import Message, encode
from legged_catch.onboard.runner import OnboardRunner


class InProcessEndpoint:
    """``send`` hands each message to the runner as its datagram; ``receive`` returns its answers."""

    def __init__(self, runner: OnboardRunner):
        self.runner = runner
        self._seq = 0
        self._answers: list[bytes] = []

    def send(self, message: Message) -> None:
        self._seq += 1
        answer = self.runner.handle(encode(message, self._seq))
        if answer is not None:
            self._answers.append(encode(answer, self._seq))

    def receive(self, timeout_s: float) -> list[bytes]:
        answers, self._answers = self._answers, []
        return answers
