"""The actuator log format: what a robot (or the drive model) records for actuator-net training.

One run is one file, sampled uniformly at the simulation rate (dt 0.005 s):

    time              (T,)    s, increasing, uniform spacing
    joint_pos         (T, J)  rad, measured joint (output) position
    joint_vel         (T, J)  rad/s, measured joint velocity
    joint_pos_target  (T, J)  rad, commanded position sent at that sample
    joint_torque      (T, J)  N m, measured joint torque (spring deflection)

``.npz`` stores these arrays under these keys (a 1-D array is one joint) plus ``format``. ``.csv``
has a header row: ``time`` and, per field, either one column named after the field (one joint)
or columns ``<field>_<j>`` for joints j = 0..J-1. Every joint of a run is an independent sample
stream for training (same drive type, shared weights).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

FORMAT = "legged_catch.actuator_log/1"
SIGNALS = ("joint_pos", "joint_vel", "joint_pos_target", "joint_torque")
SUFFIXES = (".npz", ".csv")


class ActuatorLogError(ValueError):
    """A log file or array that does not follow the actuator log format."""


@dataclass(frozen=True)
class ActuatorLog:
    """One run: uniform time stamps and (samples, joints) signals, checked on construction."""

    name: str
    time: np.ndarray
    joint_pos: np.ndarray
    joint_vel: np.ndarray
    joint_pos_target: np.ndarray
    joint_torque: np.ndarray

    def __post_init__(self) -> None:
        time = np.asarray(self.time, dtype=float)
        if time.ndim != 1 or len(time) < 2:
            raise ActuatorLogError(f"{self.name}: time must be 1-D with at least 2 samples, got shape {time.shape}")
        object.__setattr__(self, "time", time)
        for field in SIGNALS:
            values = np.asarray(getattr(self, field), dtype=float)
            if values.ndim == 1:
                values = values[:, None]
            if values.ndim != 2 or values.shape[0] != len(time):
                raise ActuatorLogError(f"{self.name}: {field} must be (samples,) or (samples, joints) with "
                                       f"{len(time)} samples, got shape {values.shape}")
            if not np.all(np.isfinite(values)):
                raise ActuatorLogError(f"{self.name}: {field} contains NaN or inf")
            object.__setattr__(self, field, values)
        joints = {getattr(self, f).shape[1] for f in SIGNALS}
        if len(joints) != 1:
            raise ActuatorLogError(f"{self.name}: signals disagree on the number of joints: {sorted(joints)}")
        steps = np.diff(time)
        if not np.all(np.isfinite(time)) or np.any(steps <= 0):
            raise ActuatorLogError(f"{self.name}: time must be finite and strictly increasing")

    @property
    def dt(self) -> float:
        """Mean sample spacing in s."""
        return float((self.time[-1] - self.time[0]) / (len(self.time) - 1))

    @property
    def num_joints(self) -> int:
        return self.joint_pos.shape[1]

    def check_rate(self, dt: float, tolerance: float = 0.01) -> None:
        """Raise unless the log is uniformly sampled at ``dt`` (relative ``tolerance``)."""
        steps = np.diff(self.time)
        if np.max(np.abs(steps - dt)) > tolerance * dt:
            raise ActuatorLogError(
                f"{self.name}: samples must be spaced {dt} s (the simulation rate); found spacing "
                f"{steps.min():.6g}..{steps.max():.6g} s. Resample with actuator_net.log_format.resample().")


def resample(log: ActuatorLog, dt: float) -> ActuatorLog:
    """The log on a uniform ``dt`` grid: measurements interpolated, commands held (zero-order)."""
    time = np.arange(log.time[0], log.time[-1] + 1e-9, dt)
    held = np.searchsorted(log.time, time, side="right") - 1

    def interpolate(values: np.ndarray) -> np.ndarray:
        return np.stack([np.interp(time, log.time, column) for column in values.T], axis=1)

    return ActuatorLog(log.name, time, interpolate(log.joint_pos), interpolate(log.joint_vel),
                       log.joint_pos_target[held], interpolate(log.joint_torque))


def save_npz(log: ActuatorLog, path: str | Path) -> None:
    np.savez_compressed(path, format=FORMAT, time=log.time,
                        **{field: getattr(log, field) for field in SIGNALS})


def save_csv(log: ActuatorLog, path: str | Path) -> None:
    columns = ["time"] + [f"{field}_{j}" for field in SIGNALS for j in range(log.num_joints)]
    table = np.column_stack([log.time] + [getattr(log, field) for field in SIGNALS])
    np.savetxt(path, table, delimiter=",", header=",".join(columns), comments="", fmt="%.9g")


def _load_npz(path: Path) -> ActuatorLog:
    with np.load(path, allow_pickle=False) as data:
        missing = [key for key in ("time",) + SIGNALS if key not in data]
        if missing:
            raise ActuatorLogError(f"{path}: missing arrays {missing}; found {sorted(data.files)}")
        if "format" in data and str(data["format"]) != FORMAT:
            raise ActuatorLogError(f"{path}: format {str(data['format'])!r}, expected {FORMAT!r}")
        return ActuatorLog(path.stem, data["time"], *(data[field] for field in SIGNALS))


def _load_csv(path: Path) -> ActuatorLog:
    with open(path) as file:
        header = [name.strip() for name in file.readline().split(",")]
    try:
        table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as error:
        raise ActuatorLogError(f"{path}: unreadable CSV body ({error})") from None
    if table.shape[1] != len(header):
        raise ActuatorLogError(f"{path}: {len(header)} header columns but {table.shape[1]} data columns")
    if "time" not in header:
        raise ActuatorLogError(f"{path}: no 'time' column in header {header}")
    signals = {}
    for field in SIGNALS:
        if field in header:
            names = [field]
        else:
            names = []
            while f"{field}_{len(names)}" in header:
                names.append(f"{field}_{len(names)}")
        if not names:
            raise ActuatorLogError(f"{path}: no column {field!r} or {field}_0.. in header {header}")
        signals[field] = table[:, [header.index(name) for name in names]]
    return ActuatorLog(path.stem, table[:, header.index("time")], **signals)


def load_log(path: str | Path) -> ActuatorLog:
    """Read one run from ``.npz`` or ``.csv``; raise :class:`ActuatorLogError` on bad content."""
    path = Path(path)
    if not path.is_file():
        raise ActuatorLogError(f"log file {path} does not exist")
    if path.suffix == ".npz":
        return _load_npz(path)
    if path.suffix == ".csv":
        return _load_csv(path)
    raise ActuatorLogError(f"{path}: unknown log type {path.suffix!r}; expected one of {SUFFIXES}")


def load_logs(directory: str | Path) -> list[ActuatorLog]:
    """Every run (``.npz`` and ``.csv``) in ``directory``, sorted by name."""
    directory = Path(directory)
    paths = sorted(p for p in directory.glob("*") if p.suffix in SUFFIXES) if directory.is_dir() else []
    if not paths:
        raise ActuatorLogError(f"no actuator logs (*.npz, *.csv) in {directory}")
    return [load_log(path) for path in paths]
