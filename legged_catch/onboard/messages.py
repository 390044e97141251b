"""Versioned binary message layouts between the onboard runner and the robot (or simulator).

Every datagram is one message: a 16-byte header ``<2sBBIQ`` (magic ``b"LC"``, layout version,
message type, sequence number per sender and type, robot time in microseconds) followed by the
type's fixed little-endian payload. docs/onboard.md tables the layouts; a change of any payload
bumps ``PROTOCOL_VERSION`` so that old peers reject the new one instead of misreading it.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from enum import IntEnum, IntFlag

import numpy as np

MAGIC = b"LC"
PROTOCOL_VERSION = 1
HEADER = struct.Struct("<2sBBIQ")
NUM_JOINTS = 12
# One event on the wire: pixel x, y, time after the header's t_us, polarity (0 or 1).
EVENT_DTYPE = np.dtype([("x", "<u2"), ("y", "<u2"), ("dt_us", "<u4"), ("p", "u1")])
EVENT_COUNT = struct.Struct("<H")
MAX_EVENTS_PER_MESSAGE = 6000  # 54 kB payload: fits one UDP datagram


class MessageError(ValueError):
    """A datagram that is not a valid message of this protocol version (one line)."""


class MessageType(IntEnum):
    ROBOT_STATE = 1
    POSE = 2
    IMU = 3
    EVENTS = 4
    JOINT_TARGETS = 5


class TargetFlags(IntFlag):
    NONE = 0
    HOLDING_STANCE = 1  # watchdog or a bad input: the targets are the nominal stance
    TARGET_LATCHED = 2  # the net target is a latched impact point, not the nominal net position


@dataclass(frozen=True)
class RobotState:
    """Proprioception from the robot's state estimator; velocities in the base frame."""

    t_us: int
    quat_world_base: np.ndarray  # (4,) w, x, y, z
    base_lin_vel_b: np.ndarray  # (3,) m/s
    base_ang_vel_b: np.ndarray  # (3,) rad/s
    joint_pos: np.ndarray  # (12,) rad, metadata joint order
    joint_vel: np.ndarray  # (12,) rad/s


@dataclass(frozen=True)
class Pose:
    """Odometry: base and camera poses in the world (gravity along -z) for the frontend."""

    t_us: int
    pos_world_base: np.ndarray  # (3,)
    quat_world_base: np.ndarray  # (4,) w, x, y, z
    pos_world_camera: np.ndarray  # (3,)
    quat_world_camera: np.ndarray  # (4,) w, x, y, z; camera axes: x right, y down, z forward


@dataclass(frozen=True)
class ImuSample:
    """The event camera's IMU, in the camera frame."""

    t_us: int
    gyro: np.ndarray  # (3,) rad/s
    acc: np.ndarray  # (3,) m/s^2


@dataclass(frozen=True)
class EventBatch:
    """Events with times at or after ``t_us`` (the header time), at most MAX_EVENTS_PER_MESSAGE."""

    t_us: int
    x: np.ndarray  # (n,) uint16
    y: np.ndarray  # (n,) uint16
    t_event_us: np.ndarray  # (n,) int64, absolute
    p: np.ndarray  # (n,) uint8, 0 or 1


@dataclass(frozen=True)
class JointTargets:
    """Runner -> robot: position targets answering the robot state of time ``t_us``."""

    t_us: int
    joint_pos_target: np.ndarray  # (12,) rad
    net_target_b: np.ndarray  # (3,) the net target the policy saw (base frame)
    flags: TargetFlags


Message = RobotState | Pose | ImuSample | EventBatch | JointTargets

# Fixed-size payloads: (message class, struct, field names with their sizes).
_FIXED = {
    MessageType.ROBOT_STATE: (RobotState, "<34f",
                              (("quat_world_base", 4), ("base_lin_vel_b", 3), ("base_ang_vel_b", 3),
                               ("joint_pos", NUM_JOINTS), ("joint_vel", NUM_JOINTS))),
    MessageType.POSE: (Pose, "<14d",
                       (("pos_world_base", 3), ("quat_world_base", 4), ("pos_world_camera", 3),
                        ("quat_world_camera", 4))),
    MessageType.IMU: (ImuSample, "<6f", (("gyro", 3), ("acc", 3))),
    MessageType.JOINT_TARGETS: (JointTargets, "<15fB", (("joint_pos_target", NUM_JOINTS), ("net_target_b", 3))),
}
_TYPE_OF = {cls: kind for kind, (cls, _, _) in _FIXED.items()} | {EventBatch: MessageType.EVENTS}


def _pack_fields(message: Message, fields: tuple[tuple[str, int], ...]) -> np.ndarray:
    parts = []
    for name, size in fields:
        value = np.asarray(getattr(message, name), dtype=np.float64).reshape(-1)
        if value.size != size:
            raise MessageError(f"{type(message).__name__}.{name} has {value.size} values, expected {size}")
        parts.append(value)
    values = np.concatenate(parts)
    if not np.all(np.isfinite(values)):
        raise MessageError(f"{type(message).__name__} has non-finite values: refusing to send it")
    return values


def encode(message: Message, seq: int) -> bytes:
    """Serialise one message; raises MessageError on wrong sizes or non-finite values."""
    kind = _TYPE_OF[type(message)]
    header = HEADER.pack(MAGIC, PROTOCOL_VERSION, kind, seq & 0xFFFFFFFF, int(message.t_us))
    if kind == MessageType.EVENTS:
        return header + _encode_events(message)
    _, layout, fields = _FIXED[kind]
    values = _pack_fields(message, fields)
    if kind == MessageType.JOINT_TARGETS:
        return header + struct.pack(layout, *values, int(message.flags))
    return header + struct.pack(layout, *values)


def _encode_events(batch: EventBatch) -> bytes:
    n = len(batch.x)
    if not (len(batch.y) == len(batch.t_event_us) == len(batch.p) == n):
        raise MessageError("EventBatch arrays have different lengths")
    if n > MAX_EVENTS_PER_MESSAGE:
        raise MessageError(f"EventBatch has {n} events, at most {MAX_EVENTS_PER_MESSAGE} fit one message")
    dt = np.asarray(batch.t_event_us, dtype=np.int64) - int(batch.t_us)
    if n and (dt.min() < 0 or dt.max() > np.iinfo(np.uint32).max):
        raise MessageError("EventBatch event times must lie at or after the batch time t_us")
    records = np.empty(n, EVENT_DTYPE)
    records["x"], records["y"], records["dt_us"], records["p"] = batch.x, batch.y, dt, batch.p
    return EVENT_COUNT.pack(n) + records.tobytes()


def decode(data: bytes) -> tuple[int, Message]:
    """Parse one datagram into (sequence number, message); MessageError says what is wrong."""
    if len(data) < HEADER.size:
        raise MessageError(f"datagram of {len(data)} bytes is shorter than the {HEADER.size}-byte header")
    magic, version, kind, seq, t_us = HEADER.unpack_from(data)
    if magic != MAGIC:
        raise MessageError(f"bad magic {magic!r} (expected {MAGIC!r})")
    if version != PROTOCOL_VERSION:
        raise MessageError(f"protocol version {version} is not supported (expected {PROTOCOL_VERSION})")
    if kind not in MessageType._value2member_map_:
        raise MessageError(f"unknown message type {kind}")
    kind = MessageType(kind)
    payload = data[HEADER.size:]
    if kind == MessageType.EVENTS:
        return seq, _decode_events(t_us, payload)
    cls, layout, fields = _FIXED[kind]
    expected = struct.calcsize(layout)
    if len(payload) != expected:
        raise MessageError(f"{kind.name} payload has {len(payload)} bytes, expected {expected}")
    values = struct.unpack(layout, payload)
    flags = values[-1] if kind == MessageType.JOINT_TARGETS else None
    floats = np.asarray(values[:-1] if flags is not None else values, dtype=np.float64)
    if not np.all(np.isfinite(floats)):
        raise MessageError(f"{kind.name} carries non-finite values")
    kwargs, start = {}, 0
    for name, size in fields:
        kwargs[name] = floats[start:start + size]
        start += size
    if flags is not None:
        if flags & ~int(TargetFlags.HOLDING_STANCE | TargetFlags.TARGET_LATCHED):
            raise MessageError(f"JOINT_TARGETS has unknown flag bits {flags:#x}")
        kwargs["flags"] = TargetFlags(flags)
    return seq, cls(t_us=t_us, **kwargs)


def _decode_events(t_us: int, payload: bytes) -> EventBatch:
    if len(payload) < EVENT_COUNT.size:
        raise MessageError("EVENTS payload has no event count")
    (n,) = EVENT_COUNT.unpack_from(payload)
    body = payload[EVENT_COUNT.size:]
    if len(body) != n * EVENT_DTYPE.itemsize:
        raise MessageError(f"EVENTS says {n} events but carries {len(body)} bytes "
                           f"(expected {n * EVENT_DTYPE.itemsize})")
    records = np.frombuffer(body, EVENT_DTYPE)
    if n and records["p"].max() > 1:
        raise MessageError("EVENTS polarity must be 0 or 1")
    return EventBatch(t_us=t_us, x=records["x"].copy(), y=records["y"].copy(),
                      t_event_us=records["dt_us"].astype(np.int64) + t_us, p=records["p"].copy())
