"""Commanded-position signals that excite the drive over the range a catching policy uses.

Each excitation returns the commanded joint position per log sample and a contact mask (samples
where the leg is loaded by the ground). Amplitudes are offsets from a nominal joint angle; the
ranges are assumptions chosen to cover ANYmal C's joint motion in walking and lunging (policy
targets around the legged_gym stance, REFERENCE.md section 3) and the drive's saturation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy import signal

# Policy commands change at 50 Hz (legged_gym decimation 4 at dt 0.005, REFERENCE.md section 4).
POLICY_HOLD_S = 0.02


@dataclass(frozen=True)
class Excitation:
    """One run's commanded positions (samples,) and ground-contact mask (samples,)."""

    q_target: np.ndarray
    contact: np.ndarray


ExcitationFactory = Callable[[np.random.Generator, int, float], Excitation]


def _hold(values: np.ndarray, dt: float, hold_s: float) -> np.ndarray:
    """Zero-order hold: keep each value for ``hold_s`` as a policy at a lower rate would."""
    period = max(1, round(hold_s / dt))
    return np.repeat(values[::period], period)[: len(values)]


def _piecewise_constant(rng: np.random.Generator, num_samples: int, dt: float, amplitude: float,
                        hold_range: tuple[float, float]) -> np.ndarray:
    """Random levels in [-amplitude, amplitude], each held for a random time in ``hold_range``."""
    values = np.empty(num_samples)
    start = 0
    while start < num_samples:
        length = max(1, round(rng.uniform(*hold_range) / dt))
        values[start:start + length] = rng.uniform(-amplitude, amplitude)
        start += length
    return values


def steps(rng: np.random.Generator, num_samples: int, dt: float) -> Excitation:
    """Step targets on a free-swinging leg: the transient response of the position loop."""
    offsets = _piecewise_constant(rng, num_samples, dt, rng.uniform(0.1, 0.6), (0.15, 0.8))
    return Excitation(offsets, np.zeros(num_samples, dtype=bool))


def blocked_steps(rng: np.random.Generator, num_samples: int, dt: float) -> Excitation:
    """Steps against the ground (joint nearly blocked): stiffness and torque saturation."""
    offsets = _piecewise_constant(rng, num_samples, dt, rng.uniform(0.3, 1.4), (0.1, 0.6))
    return Excitation(offsets, np.ones(num_samples, dtype=bool))


def chirp(rng: np.random.Generator, num_samples: int, dt: float) -> Excitation:
    """Log-swept sine up to 4-12 Hz, amplitude capped by a commanded speed of 2-10 rad/s."""
    t = np.arange(num_samples) * dt
    top_hz = rng.uniform(4.0, 12.0)
    freq = 0.2 * (top_hz / 0.2) ** (t / t[-1])
    phase = 2 * np.pi * np.cumsum(freq) * dt
    amplitude = np.minimum(rng.uniform(0.05, 0.5), rng.uniform(2.0, 10.0) / (2 * np.pi * freq))
    contact = np.full(num_samples, rng.random() < 0.3)
    return Excitation(amplitude * np.sin(phase), contact)


def random_band(rng: np.random.Generator, num_samples: int, dt: float) -> Excitation:
    """Low-pass filtered noise (cut-off 1-8 Hz): broadband, uncorrelated position and speed."""
    sos = signal.butter(2, rng.uniform(1.0, 8.0), fs=1.0 / dt, output="sos")
    noise = signal.sosfiltfilt(sos, rng.normal(size=num_samples))
    offsets = noise / (noise.std() + 1e-12) * rng.uniform(0.05, 0.35)
    contact = _piecewise_constant(rng, num_samples, dt, 1.0, (0.2, 1.0)) > 0.4
    return Excitation(offsets, contact)


def walking(rng: np.random.Generator, num_samples: int, dt: float) -> Excitation:
    """Trot-like periodic targets (1.2-2.5 Hz, two harmonics), loaded in the stance phase."""
    t = np.arange(num_samples) * dt
    omega = 2 * np.pi * rng.uniform(1.2, 2.5)
    gait = (rng.uniform(0.1, 0.4) * np.sin(omega * t)
            + rng.uniform(0.0, 0.15) * np.sin(2 * omega * t + rng.uniform(0, 2 * np.pi)))
    jitter = _piecewise_constant(rng, num_samples, dt, 0.03, (0.02, 0.1))
    duty = rng.uniform(0.45, 0.65)
    contact = np.mod(omega * t / (2 * np.pi), 1.0) < duty
    return Excitation(_hold(gait + jitter, dt, POLICY_HOLD_S), contact)


def lunging(rng: np.random.Generator, num_samples: int, dt: float) -> Excitation:
    """Catch-like lunges: fast moves of 0.2-1.0 rad in 0.05-0.3 s, held, then back."""
    t = np.arange(num_samples) * dt
    offsets = np.zeros(num_samples)
    start = rng.uniform(0.2, 0.8)
    while start < t[-1]:
        size = rng.uniform(0.2, 1.0) * rng.choice([-1.0, 1.0])
        rise, hold = rng.uniform(0.05, 0.3), rng.uniform(0.2, 0.8)
        up = np.clip((t - start) / rise, 0.0, 1.0)
        down = np.clip((t - start - rise - hold) / rise, 0.0, 1.0)
        offsets += size * (up - down)
        start += 2 * rise + hold + rng.uniform(0.2, 1.0)
    contact = np.full(num_samples, rng.random() < 0.5)
    return Excitation(_hold(offsets, dt, POLICY_HOLD_S), contact)


EXCITATIONS: dict[str, ExcitationFactory] = {
    "steps": steps,
    "blocked_steps": blocked_steps,
    "chirp": chirp,
    "random_band": random_band,
    "walking": walking,
    "lunging": lunging,
}
