"""Physical model of one ANYmal series-elastic drive (ANYdrive-like), batched over runs in numpy.

It stands in for robot logs until real ones exist: the actuator net is trained on what this model
logs, so its parameters decide what the policy will see. Every parameter says where its value
comes from; "assumption" marks values that are plausible for an ANYdrive-class actuator but not
taken from a datasheet.

Signal chain (all quantities referred to the joint/output side of the gear):

    commanded position --(latency)--> joint position loop (kp, kd) --> torque setpoint
    torque setpoint --> inner torque loop on the spring deflection (PI + deflection-rate damping)
    (setpoint capped at the current limit) --> motor torque, clipped to the speed-torque line
    --> rotor (reflected inertia, gear friction) --spring--> joint (load inertia, bearing friction,
    gravity, ground contact)

The measured torque is the spring deflection times its stiffness plus sensor noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DriveParams:
    """Parameters of the drive model; units SI, output side of the gear."""

    # Rotor inertia of the motor (assumption: frameless BLDC of an ANYdrive-class actuator).
    rotor_inertia: float = 2.4e-5  # kg m^2
    # Gear ratio (assumption: harmonic drive of ANYdrive-class actuators, 50:1).
    gear_ratio: float = 50.0
    # Torsional stiffness of the series spring (assumption: chosen so that the torque loop
    # reaches about 70 Hz bandwidth, the order reported for ANYdrive-class SEAs).
    spring_stiffness: float = 3000.0  # N m / rad
    # Joint position loop gains inside the drive (values from legged_gym's ANYmal C actuator
    # net steady state, REFERENCE.md section 4: about 85 N m/rad and 5 N m s/rad).
    position_gain: float = 85.0  # N m / rad
    velocity_gain: float = 5.0  # N m s / rad
    # Inner torque loop on the spring torque (assumption: tuned here for a well-damped loop).
    torque_p_gain: float = 2.0  # dimensionless
    torque_i_gain: float = 60.0  # 1/s
    deflection_damping: float = 35.0  # N m s / rad, on the spring deflection rate
    # Cap of the torque setpoint (current limit) as output torque: the ANYmal C URDF effort
    # limit (REFERENCE.md section 3).
    peak_torque: float = 80.0  # N m
    # Motor speed-torque line 120 N m * (1 - v / 7.5 rad/s) (REFERENCE.md section 3). Reading
    # it as the motor's voltage limit and 80 N m as the setpoint cap is an assumption; it leaves
    # the torque loop headroom for transients below 2.5 rad/s.
    speed_line_torque: float = 120.0  # N m at zero speed
    no_load_speed: float = 7.5  # rad / s
    # Gear friction (assumption: a few percent of peak torque, typical of harmonic drives).
    gear_coulomb_friction: float = 1.5  # N m
    gear_viscous_friction: float = 0.3  # N m s / rad
    friction_smoothing_speed: float = 0.02  # rad / s, tanh width of the Coulomb term
    # Transport delay of the position command to the drive (assumption: "a few ms", issue 3).
    command_latency: float = 0.0025  # s
    # Rate of the drive's inner loop and of this simulation (assumption: 4 kHz).
    control_dt: float = 0.00025  # s
    # Sensor noise, standard deviations (assumption: 17-bit encoders, strain/deflection torque).
    position_noise_std: float = 2e-4  # rad
    velocity_noise_std: float = 0.02  # rad / s
    torque_noise_std: float = 0.3  # N m

    @property
    def reflected_inertia(self) -> float:
        """Rotor inertia seen at the output: J_rotor * N^2."""
        return self.rotor_inertia * self.gear_ratio**2


@dataclass(frozen=True)
class JointLoad:
    """What the drive moves in each run; arrays of shape (runs,), randomised by the data generator."""

    inertia: np.ndarray  # kg m^2, link inertia about the joint axis
    gravity_torque: np.ndarray  # N m, amplitude of m g l sin(q + gravity_phase)
    gravity_phase: np.ndarray  # rad
    coulomb_friction: np.ndarray  # N m, joint bearing friction
    viscous_friction: np.ndarray  # N m s / rad
    contact_stiffness: np.ndarray  # N m / rad, ground seen through the leg while in contact
    contact_damping: np.ndarray  # N m s / rad


@dataclass(frozen=True)
class DriveRecord:
    """Logged signals at the log rate, arrays of shape (runs, samples)."""

    joint_pos: np.ndarray
    joint_vel: np.ndarray
    joint_torque: np.ndarray


def speed_torque_line(params: DriveParams, speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest motor torque at ``speed``.

    Driving along the motion loses torque linearly up to the no-load speed; braking keeps the
    stall torque (the line mirrored through the origin for negative torque).
    """
    line = params.speed_line_torque * speed / params.no_load_speed
    high = np.clip(params.speed_line_torque - line, 0.0, params.speed_line_torque)
    low = np.clip(-params.speed_line_torque - line, -params.speed_line_torque, 0.0)
    return low, high


def gear_friction(params: DriveParams, speed: np.ndarray) -> np.ndarray:
    """Friction torque of the gear at rotor ``speed`` (output side)."""
    return (params.gear_coulomb_friction * np.tanh(speed / params.friction_smoothing_speed)
            + params.gear_viscous_friction * speed)


def steady_state_torque(params: DriveParams, pos_error: np.ndarray, velocity: np.ndarray,
                        command_age: float = 0.0) -> np.ndarray:
    """Spring torque once the drive has settled at constant position error and joint velocity.

    The integral torque loop removes the tracking error, so the spring carries the PD setpoint
    unless the motor torque needed (setpoint plus gear friction) leaves the speed-torque line.
    ``command_age`` is how old the command acting in the drive is relative to the logged one: a
    target moving along with the joint is seen ``velocity * command_age`` short. At a log sample
    the drive still acts on the previous command (latency < log dt), so a log shows the age
    ``log_dt``: apparent damping ``velocity_gain + position_gain * log_dt``.
    """
    seen_error = pos_error - velocity * command_age
    setpoint = np.clip(params.position_gain * seen_error - params.velocity_gain * velocity,
                       -params.peak_torque, params.peak_torque)
    friction = gear_friction(params, velocity)
    low, high = speed_torque_line(params, velocity)
    return np.clip(setpoint + friction, low, high) - friction


def simulate_drive(params: DriveParams, load: JointLoad, q_target: np.ndarray, contact: np.ndarray,
                   log_dt: float, rng: np.random.Generator, warmup: float = 0.5,
                   initial_velocity: np.ndarray | None = None) -> DriveRecord:
    """Run the drive against ``load`` for the commands ``q_target`` (runs, samples) at ``log_dt``.

    ``contact`` (runs, samples) marks samples where the leg is on the ground: the joint then sees
    a spring-damper anchored where contact began. Each command is held for one log interval and
    reaches the drive after the command latency; the state is logged at each sample instant.
    The first ``warmup`` seconds hold the first command and are not logged, so runs start settled.
    ``initial_velocity`` (runs,) starts joint and rotor in motion, e.g. to measure the drive at speed.
    """
    q_target = np.asarray(q_target, dtype=float)
    contact = np.asarray(contact, dtype=bool)
    if q_target.ndim != 2 or contact.shape != q_target.shape:
        raise ValueError(f"q_target and contact must both be (runs, samples); got {q_target.shape} "
                         f"and {contact.shape}")
    if not np.all(np.isfinite(q_target)):
        raise ValueError("q_target contains NaN or inf")
    substeps = round(log_dt / params.control_dt)
    if substeps < 1 or abs(substeps * params.control_dt - log_dt) > 1e-9:
        raise ValueError(f"log_dt {log_dt} must be a whole multiple of control_dt {params.control_dt}")
    num_runs, num_samples = q_target.shape
    if load.inertia.shape != (num_runs,):
        raise ValueError(f"load arrays must have shape ({num_runs},), got {load.inertia.shape}")

    warmup_samples = round(warmup / log_dt)
    commands = np.concatenate([np.repeat(q_target[:, :1], warmup_samples, axis=1), q_target], axis=1)
    in_contact = np.concatenate([np.repeat(contact[:, :1], warmup_samples, axis=1), contact], axis=1)
    # Substeps at which the newest command has not yet arrived use the previous one.
    stale_substeps = min(round(params.command_latency / params.control_dt), substeps)

    dt = params.control_dt
    inertia_rotor = params.reflected_inertia
    q = commands[:, 0].copy()
    qd = np.zeros(num_runs) if initial_velocity is None else np.asarray(initial_velocity, dtype=float).copy()
    theta = q.copy()
    theta_d = qd.copy()
    integral = np.zeros(num_runs)
    anchor = q.copy()
    was_in_contact = np.zeros(num_runs, dtype=bool)

    logged_q = np.empty((num_runs, num_samples))
    logged_qd = np.empty((num_runs, num_samples))
    logged_tau = np.empty((num_runs, num_samples))

    for k in range(commands.shape[1]):
        sample = k - warmup_samples
        if sample >= 0:
            logged_q[:, sample] = q
            logged_qd[:, sample] = qd
            logged_tau[:, sample] = params.spring_stiffness * (theta - q)
        touching = in_contact[:, k]
        anchor = np.where(touching & ~was_in_contact, q, anchor)
        was_in_contact = touching
        for s in range(substeps):
            command = commands[:, k - 1 if (s < stale_substeps and k > 0) else k]
            setpoint = np.clip(params.position_gain * (command - q) - params.velocity_gain * qd,
                               -params.peak_torque, params.peak_torque)
            spring = params.spring_stiffness * (theta - q)
            error = setpoint - spring
            wanted = (setpoint + params.torque_p_gain * error + integral
                      - params.deflection_damping * (theta_d - qd))
            low, high = speed_torque_line(params, theta_d)
            motor = np.clip(wanted, low, high)
            # Conditional integration: freeze the integrator while the motor saturates.
            integral = integral + np.where(motor == wanted, params.torque_i_gain * error * dt, 0.0)
            rotor_acc = (motor - spring - gear_friction(params, theta_d)) / inertia_rotor
            external = (-load.gravity_torque * np.sin(q + load.gravity_phase)
                        - load.coulomb_friction * np.tanh(qd / params.friction_smoothing_speed)
                        - load.viscous_friction * qd
                        - np.where(touching, load.contact_stiffness * (q - anchor)
                                   + load.contact_damping * qd, 0.0))
            joint_acc = (spring + external) / load.inertia
            theta_d = theta_d + rotor_acc * dt
            theta = theta + theta_d * dt
            qd = qd + joint_acc * dt
            q = q + qd * dt

    shape = logged_q.shape
    return DriveRecord(
        joint_pos=logged_q + rng.normal(0.0, params.position_noise_std, shape),
        joint_vel=logged_qd + rng.normal(0.0, params.velocity_noise_std, shape),
        joint_torque=logged_tau + rng.normal(0.0, params.torque_noise_std, shape),
    )
