"""Session-wide fixtures: each compiled model is built once (a cold Warp compile takes 30-45 s)."""

from __future__ import annotations

import pytest
import torch


def quiet_overrides() -> dict:
    """Deterministic flat-ground settings: no noise, no randomisation, no pushes, nominal resets."""
    return {
        "terrain": {"kind": "flat"},
        "noise": {"add_noise": False},
        "domain_rand": {"randomize_friction": False, "randomize_base_mass": False, "push_robots": False},
        "init_state": {"joint_pos_scale_range": [1.0, 1.0], "base_vel_range": 0.0},
    }


@pytest.fixture(scope="session")
def flat_env():
    """8 worlds on flat ground with everything random switched off (tests reset it as they need)."""
    from legged_catch import make_env

    return make_env("anymal_c_catch", 8, "cpu", **quiet_overrides())


@pytest.fixture(scope="session")
def rough_env():
    """The training configuration (rough terrain, noise, randomisation) with 8 worlds."""
    from legged_catch import make_env

    return make_env("anymal_c_catch", 8, "cpu")


@pytest.fixture()
def fresh_flat_env(flat_env):
    """``flat_env`` with every world just reset."""
    flat_env.reset_idx(torch.arange(flat_env.num_envs))
    flat_env._refresh_state()
    flat_env.obs = flat_env._compute_observations()
    return flat_env


@pytest.fixture(scope="session")
def throws_env():
    """The repeated-throws task (anymal_c_catch_throws) with 8 quiet worlds on flat ground."""
    from legged_catch import make_env

    return make_env("anymal_c_catch_throws", 8, "cpu", **quiet_overrides())
