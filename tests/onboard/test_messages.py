"""Wire layouts: round trips and one-line errors for every kind of malformed datagram."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from legged_catch.onboard.messages import (
    HEADER,
    EventBatch,
    ImuSample,
    JointTargets,
    MessageError,
    Pose,
    RobotState,
    TargetFlags,
    decode,
    encode,
)

STATE = RobotState(1000, np.array([1.0, 0, 0, 0]), np.arange(3.0), np.arange(3.0) + 3, np.arange(12.0), -np.arange(12.0))
POSE = Pose(2000, np.array([0, 0, 0.6]), np.array([1.0, 0, 0, 0]), np.array([0.3, 0, 0.7]), np.array([0.5, -0.5, 0.5, -0.5]))
EVENTS = EventBatch(3000, np.array([1, 639], np.uint16), np.array([2, 479], np.uint16), np.array([3000, 3500]),
                    np.array([0, 1], np.uint8))


@pytest.mark.parametrize("message", [
    STATE, POSE, EVENTS,
    ImuSample(4000, np.array([0.1, 0.2, 0.3]), np.array([0, 0, 9.81])),
    JointTargets(5000, np.linspace(-1, 1, 12), np.array([0, 0.1, 0.5]), TargetFlags.TARGET_LATCHED),
])
def test_round_trip(message):
    seq, decoded = decode(encode(message, seq=7))
    assert seq == 7 and type(decoded) is type(message) and decoded.t_us == message.t_us
    for name, value in vars(message).items():
        np.testing.assert_allclose(np.asarray(getattr(decoded, name), float), np.asarray(value, float), rtol=1e-6)


def _corrupt(data: bytes, **header) -> bytes:
    fields = dict(zip(("magic", "version", "kind", "seq", "t_us"), HEADER.unpack_from(data)))
    fields.update(header)
    return HEADER.pack(*fields.values()) + data[HEADER.size:]


@pytest.mark.parametrize("datagram, message", [
    (b"LC\x01", "shorter than the 16-byte header"),
    (_corrupt(encode(STATE, 0), magic=b"XX"), "bad magic"),
    (_corrupt(encode(STATE, 0), version=9), "protocol version 9 is not supported"),
    (_corrupt(encode(STATE, 0), kind=42), "unknown message type 42"),
    (encode(STATE, 0)[:-4], "ROBOT_STATE payload has 132 bytes, expected 136"),
    (encode(EVENTS, 0)[:-1], "EVENTS says 2 events but carries 17 bytes"),
    (encode(STATE, 0)[:HEADER.size] + struct.pack("<34f", *([np.nan] * 34)), "ROBOT_STATE carries non-finite values"),
])
def test_malformed_datagrams_raise_one_line(datagram, message):
    with pytest.raises(MessageError) as err:
        decode(datagram)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_nan_command_is_never_encoded():
    with pytest.raises(MessageError, match="non-finite"):
        encode(JointTargets(0, np.full(12, np.nan), np.zeros(3), TargetFlags.NONE), 0)


def test_events_before_the_batch_time_are_refused():
    with pytest.raises(MessageError, match="at or after the batch time"):
        encode(EventBatch(5000, EVENTS.x, EVENTS.y, np.array([4000, 5000]), EVENTS.p), 0)
