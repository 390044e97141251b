"""Small argument checks shared by the simulator's configs, so every bad value fails by name."""

from __future__ import annotations

from typing import Iterable

import numpy as np


def require_finite(name: str, value: float | Iterable[float]) -> np.ndarray:
    """Return ``value`` as an array, raising if any entry is NaN or infinite."""
    array = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return array


def require_positive(name: str, value: float) -> None:
    """Raise unless ``value`` is a finite number above zero."""
    require_finite(name, value)
    if value <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")


def require_non_negative(name: str, value: float) -> None:
    """Raise unless ``value`` is a finite number at or above zero."""
    require_finite(name, value)
    if value < 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")


def require_range(name: str, low_high: tuple[float, float], minimum: float = -np.inf) -> None:
    """Raise unless ``low_high`` is a finite (low, high) pair with minimum <= low <= high."""
    low, high = require_finite(name, low_high).reshape(2)
    if not minimum <= low <= high:
        raise ValueError(f"{name} must be a range (low, high) with {minimum} <= low <= high, got {low_high!r}")


def require_shape(name: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    """Return ``value`` as a finite float array of exactly ``shape``."""
    array = np.asarray(value, dtype=float)
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {array.shape}")
    return require_finite(name, array)
