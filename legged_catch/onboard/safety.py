"""The last step before a command leaves the runner: finite, inside the joint limits, or the stance."""

from __future__ import annotations

import numpy as np

from legged_catch.onboard.policy_metadata import PolicyMetadata


class SafetyClamp:
    """Maps a raw policy action to joint targets that are always finite and within the limits."""

    def __init__(self, metadata: PolicyMetadata):
        self.metadata = metadata
        self.lower = np.asarray(metadata.joint_pos_lower)
        self.upper = np.asarray(metadata.joint_pos_upper)
        self.nominal = np.clip(np.asarray(metadata.default_joint_pos), self.lower, self.upper)

    def targets(self, action: np.ndarray) -> np.ndarray | None:
        """Clamped targets, or None when the action is not a finite vector of the right size."""
        action = np.asarray(action, dtype=np.float64).reshape(-1)
        if action.size != self.metadata.num_joints or not np.all(np.isfinite(action)):
            return None
        return np.clip(self.metadata.joint_targets(action), self.lower, self.upper)
