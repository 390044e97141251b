"""The drive model's steady state, speed-torque line and input checks."""

from __future__ import annotations

import numpy as np
import pytest

from actuator_net.drive_model import DriveParams, JointLoad, simulate_drive, speed_torque_line, steady_state_torque

PARAMS = DriveParams()


def _prescribed_motion_load(velocity: np.ndarray) -> JointLoad:
    """A huge inertia: the joint keeps its velocity whatever the drive does."""
    n = len(velocity)
    zeros = np.zeros(n)
    return JointLoad(inertia=np.full(n, 1e9), gravity_torque=zeros, gravity_phase=zeros,
                     coulomb_friction=zeros, viscous_friction=zeros, contact_stiffness=zeros, contact_damping=zeros)


def test_speed_torque_line_matches_reference_numbers():
    low, high = speed_torque_line(PARAMS, np.array([0.0, 2.5, 5.0, 7.5, 9.0, -5.0]))
    np.testing.assert_allclose(high, [120.0, 80.0, 40.0, 0.0, 0.0, 120.0])
    np.testing.assert_allclose(low, [-120.0, -120.0, -120.0, -120.0, -120.0, -40.0])


def test_steady_state_is_pd_law_capped_at_peak_torque():
    errors = np.array([0.1, -0.2, 2.0, -2.0])
    np.testing.assert_allclose(steady_state_torque(PARAMS, errors, np.zeros(4)), [8.5, -17.0, 80.0, -80.0])


def test_simulated_drive_settles_to_the_analytic_steady_state():
    # Joint locked (v = 0) or moving at constant speed with the target moving along (constant error).
    errors = np.array([0.1, -0.3, 1.5, 0.0, 0.0, 1.5])
    velocities = np.array([0.0, 0.0, 0.0, 1.0, -2.0, 5.0])
    samples, dt = 300, 0.005
    time = np.arange(samples) * dt
    targets = errors[:, None] + velocities[:, None] * time
    targets[:, 0] = 0.0  # runs start on target (the joint at 0), then the target leads by the error
    quiet = DriveParams(position_noise_std=0.0, velocity_noise_std=0.0, torque_noise_std=0.0)
    load = _prescribed_motion_load(velocities)
    record = simulate_drive(quiet, load, targets, np.zeros(targets.shape, dtype=bool), dt,
                            np.random.default_rng(0), warmup=0.0, initial_velocity=velocities)
    expected = steady_state_torque(quiet, errors, velocities, command_age=dt)
    np.testing.assert_allclose(record.joint_torque[:, -1], expected, atol=0.5)
    apparent_damping = quiet.velocity_gain + quiet.position_gain * dt
    np.testing.assert_allclose(expected, [8.5, -25.5, 80.0, -apparent_damping, 2 * apparent_damping,
                                          120 * (1 - 5 / 7.5) - 3.0], atol=0.01)


def test_noise_has_the_configured_spread():
    steady = np.zeros((1, 4000))
    record = simulate_drive(PARAMS, _prescribed_motion_load(np.zeros(1)), steady, steady.astype(bool), 0.005,
                            np.random.default_rng(1))
    assert record.joint_torque.std() == pytest.approx(PARAMS.torque_noise_std, rel=0.1)
    assert record.joint_vel.std() == pytest.approx(PARAMS.velocity_noise_std, rel=0.1)


@pytest.mark.parametrize("targets, message", [(np.zeros(5), "runs, samples"), (np.full((1, 5), np.nan), "NaN")])
def test_bad_commands_are_rejected(targets, message):
    with pytest.raises(ValueError, match=message):
        simulate_drive(PARAMS, _prescribed_motion_load(np.zeros(1)), targets, np.zeros(targets.shape, dtype=bool),
                       0.005, np.random.default_rng(0))


def test_log_rate_must_be_a_multiple_of_the_control_rate():
    with pytest.raises(ValueError, match="multiple of control_dt"):
        simulate_drive(PARAMS, _prescribed_motion_load(np.zeros(1)), np.zeros((1, 5)), np.zeros((1, 5), dtype=bool),
                       0.0051, np.random.default_rng(0))
