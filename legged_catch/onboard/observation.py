"""Assemble the policy input from named terms, in the order and with the scales the metadata gives.

The runner hands over a dict ``{term name: value}``; this module alone knows how names map to
slices, so a retrained policy with another layout needs no code change on the robot.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from legged_catch.onboard.policy_metadata import OFFSET_DEFAULT_JOINT_POS, PolicyMetadata


class ObservationError(ValueError):
    """A term is missing, has the wrong size or is not finite."""


class ObservationBuilder:
    """obs[term slice] = clip((clip_term(value) - offset) * scale, +-clip_observations), float32 (1, obs_size).

    A term with a ``clip`` range takes an infinite value (e.g. no ball: time to impact inf) as its bound;
    NaN is refused whatever the term."""

    def __init__(self, metadata: PolicyMetadata):
        self.metadata = metadata
        self.term_names = tuple(term.name for term in metadata.observation)
        self._offsets = {OFFSET_DEFAULT_JOINT_POS: np.asarray(metadata.default_joint_pos), None: 0.0}

    def build(self, values: Mapping[str, np.ndarray]) -> np.ndarray:
        missing = [name for name in self.term_names if name not in values]
        if missing:
            raise ObservationError(f"observation terms missing: {missing}")
        parts = []
        for term in self.metadata.observation:
            value = np.asarray(values[term.name], dtype=np.float64).reshape(-1)
            if value.size != term.size:
                raise ObservationError(f"observation term {term.name!r} has {value.size} values, expected {term.size}")
            if term.clip is not None:
                value = np.clip(value, *term.clip)  # NaN stays NaN and is refused below
            if not np.all(np.isfinite(value)):
                raise ObservationError(f"observation term {term.name!r} is not finite: {value.tolist()}")
            parts.append((value - self._offsets[term.offset]) * term.scale)
        obs = np.clip(np.concatenate(parts), -self.metadata.clip_observations, self.metadata.clip_observations)
        return obs.astype(np.float32).reshape(1, -1)

    def slice_of(self, name: str) -> slice:
        """Where a term lives in the observation vector (for logging and tests)."""
        start = 0
        for term in self.metadata.observation:
            if term.name == name:
                return slice(start, start + term.size)
            start += term.size
        raise KeyError(f"no observation term {name!r}; terms: {list(self.term_names)}")
