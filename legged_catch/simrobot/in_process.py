"""The bridge's endpoint for a runner in this process: the same messages, byte for byte, without sockets.

Sim-only estimators (truth_estimator.py) need the simulation's knowledge of each throw, which the
runner's own process cannot get over the message interface; the runner core is the same class.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from legged_catch.eventsim.camera import CameraConfig
from legged_catch.eventsim.throw import BallisticThrow
from legged_catch.onboard.__main__ import parse_args as parse_onboard_args
from legged_catch.onboard.__main__ import runner_config
from legged_catch.onboard.messages import Message, encode
from legged_catch.onboard.policy import OnnxPolicy
from legged_catch.onboard.runner import OnboardRunner
from legged_catch.simrobot.truth_estimator import TruthEstimator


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


def in_process_runner(policy_path: Path, flags: tuple[str, ...],
                      camera: CameraConfig) -> tuple[InProcessEndpoint, OnboardRunner, Callable[[BallisticThrow], None]]:
    """The runner core in this process with the sim-only truth estimator, set up by the runner's own flags;
    returns the bridge's endpoint, the runner and the per-throw announce hook."""
    estimator = TruthEstimator(camera)
    runner = OnboardRunner(OnnxPolicy(policy_path), estimator,
                           runner_config(parse_onboard_args(["--policy", str(policy_path), *flags])))
    return InProcessEndpoint(runner), runner, estimator.announce
