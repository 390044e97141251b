"""Generate actuator logs from the drive model: excitation runs against randomised leg loads.

    python -m actuator_net.datagen --out outputs/actuator_data --runs-per-excitation 16

Until real ANYmal logs exist these files are the training data; they use the same log format a
robot log would (see :mod:`actuator_net.log_format`).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from actuator_net.drive_model import DriveParams, JointLoad, simulate_drive
from actuator_net.excitation import EXCITATIONS
from actuator_net.log_format import ActuatorLog, save_csv, save_npz

SIM_DT = 0.005  # s, simulation and log rate (legged_gym ANYmal C, REFERENCE.md section 4)


@dataclass(frozen=True)
class LoadRanges:
    """Uniform ranges of the per-run leg load (log-uniform for the contact stiffness)."""

    # ANYmal C leg about its joints, from the inertia table in REFERENCE.md section 3: a shank
    # about the KFE is ~0.03 kg m^2, the whole leg about the HAA ~0.3 kg m^2.
    inertia: tuple[float, float] = (0.03, 0.4)
    # Leg weight times lever: about 6.5 kg * 9.81 m/s^2 * 0.2 m (REFERENCE.md section 3).
    gravity_torque: tuple[float, float] = (0.0, 15.0)
    # Joint bearing friction and ground seen through the leg (assumptions).
    coulomb_friction: tuple[float, float] = (0.0, 1.0)
    viscous_friction: tuple[float, float] = (0.0, 0.5)
    contact_stiffness: tuple[float, float] = (300.0, 8000.0)
    contact_damping: tuple[float, float] = (5.0, 40.0)
    # Nominal joint angle the excitation is centred on (HFE/KFE stance angles are +-0.4/0.8).
    nominal_angle: tuple[float, float] = (-1.0, 1.0)

    def sample(self, rng: np.random.Generator, num_runs: int) -> JointLoad:
        low, high = np.log(self.contact_stiffness)
        return JointLoad(
            inertia=rng.uniform(*self.inertia, num_runs),
            gravity_torque=rng.uniform(*self.gravity_torque, num_runs),
            gravity_phase=rng.uniform(0.0, 2 * np.pi, num_runs),
            coulomb_friction=rng.uniform(*self.coulomb_friction, num_runs),
            viscous_friction=rng.uniform(*self.viscous_friction, num_runs),
            contact_stiffness=np.exp(rng.uniform(low, high, num_runs)),
            contact_damping=rng.uniform(*self.contact_damping, num_runs),
        )


@dataclass(frozen=True)
class DataGenConfig:
    """How many runs of which excitations, how long, and from which seed."""

    runs_per_excitation: int = 16
    duration_s: float = 10.0
    dt: float = SIM_DT
    seed: int = 0
    excitations: tuple[str, ...] = tuple(EXCITATIONS)
    loads: LoadRanges = field(default_factory=LoadRanges)


def generate_logs(config: DataGenConfig, drive: DriveParams | None = None) -> list[ActuatorLog]:
    """Simulate every run in one batch; logs are named ``<excitation>_<index>``, one joint each."""
    drive = drive or DriveParams()
    unknown = sorted(set(config.excitations) - set(EXCITATIONS))
    if unknown:
        raise ValueError(f"unknown excitations {unknown}; known: {sorted(EXCITATIONS)}")
    if config.runs_per_excitation < 1 or config.duration_s <= 0:
        raise ValueError("need at least one run per excitation and a positive duration")
    rng = np.random.default_rng(config.seed)
    num_samples = round(config.duration_s / config.dt)
    names, targets, contacts = [], [], []
    for kind in config.excitations:
        for index in range(config.runs_per_excitation):
            excitation = EXCITATIONS[kind](rng, num_samples, config.dt)
            names.append(f"{kind}_{index:03d}")
            targets.append(excitation.q_target + rng.uniform(*config.loads.nominal_angle))
            contacts.append(excitation.contact)
    load = config.loads.sample(rng, len(names))
    record = simulate_drive(drive, load, np.stack(targets), np.stack(contacts), config.dt, rng)
    time = np.arange(num_samples) * config.dt
    return [ActuatorLog(name, time, record.joint_pos[i], record.joint_vel[i], targets[i], record.joint_torque[i])
            for i, name in enumerate(names)]


def write_logs(logs: list[ActuatorLog], directory: str | Path, file_format: str = "npz") -> list[Path]:
    """Write one file per run; ``file_format`` is ``npz`` or ``csv``."""
    writers = {"npz": save_npz, "csv": save_csv}
    if file_format not in writers:
        raise ValueError(f"unknown log file format {file_format!r}; use one of {sorted(writers)}")
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = [directory / f"{log.name}.{file_format}" for log in logs]
    for log, path in zip(logs, paths):
        writers[file_format](log, path)
    return paths


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("outputs/actuator_data"), help="output directory")
    parser.add_argument("--runs-per-excitation", type=int, default=DataGenConfig.runs_per_excitation)
    parser.add_argument("--duration", type=float, default=DataGenConfig.duration_s, help="seconds per run")
    parser.add_argument("--seed", type=int, default=DataGenConfig.seed)
    parser.add_argument("--format", choices=("npz", "csv"), default="npz")
    args = parser.parse_args(argv)
    config = DataGenConfig(runs_per_excitation=args.runs_per_excitation, duration_s=args.duration, seed=args.seed)
    print(f"simulating {len(config.excitations) * config.runs_per_excitation} runs of {config.duration_s} s ...",
          flush=True)
    logs = generate_logs(config)
    write_logs(logs, args.out, args.format)
    print(f"{'excitation':<14} {'runs':>4} {'|tau| max Nm':>12} {'tau std Nm':>10}")
    for kind in config.excitations:
        torques = np.concatenate([log.joint_torque for log in logs if log.name.startswith(kind + "_")])
        print(f"{kind:<14} {config.runs_per_excitation:>4} {np.abs(torques).max():>12.1f} {torques.std():>10.1f}")
    print(f"wrote {len(logs)} logs to {args.out}")


if __name__ == "__main__":
    main()
