"""Shared fixtures: a tiny linear ONNX policy that follows the export contract."""

from __future__ import annotations

import numpy as np
import pytest

from legged_catch.onboard.linear_policy import write_linear_policy
from legged_catch.onboard.policy_metadata import PolicyMetadata


@pytest.fixture
def metadata() -> PolicyMetadata:
    return PolicyMetadata()


@pytest.fixture
def policy_path(tmp_path, metadata):
    """A policy whose action is 0.1 * (obs @ ones): non-trivial but bounded."""
    weight = np.full((metadata.obs_size, metadata.num_joints), 0.01)
    return write_linear_policy(tmp_path / "policy.onnx", metadata, weight=weight)
