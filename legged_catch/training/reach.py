"""How fast the net gets to a target that jumps by a given offset: the reach that a catch needs.

A latched impact point is a step of the target, and a thrown ball leaves a few tenths of a second
between the latch and the impact (the runner latches within 0.4 s of it, docs/experiments/latch.md).
Every world first holds a target on its own net, then the target jumps by one of the given base-frame
offsets and stays there (no resampling). The net-to-target distance is recorded at each control step.
"""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np
import torch

from legged_catch.envs.torch_math import quat_rotate
from legged_catch.simrobot.net_ring import NetRing
from legged_catch.training.policies import Policy
from legged_catch.training.tracking import mean_or_nan

REACH_TIMES_S = (0.25, 0.4, 0.5, 1.0)  # distances are reported this long after the jump


@contextmanager
def _targets_held(env):
    """The task's own target draws are off while the targets are set by hand."""
    env.targets_frozen = True
    try:
        yield
    finally:
        env.targets_frozen = False


def _check_offsets(offsets_b, num_envs: int) -> np.ndarray:
    offsets = np.asarray(offsets_b, dtype=np.float64)
    if offsets.ndim != 2 or offsets.shape[1] != 3 or offsets.shape[0] == 0:
        raise ValueError(f"offsets must have shape (K, 3) with K >= 1, got {offsets.shape}")
    if not np.isfinite(offsets).all():
        raise ValueError("offsets contain NaN or inf")
    if offsets.shape[0] > num_envs:
        raise ValueError(f"{offsets.shape[0]} offsets need at least as many worlds, the env has {num_envs}")
    return offsets


def step_response(env, policy: Policy, offsets_b, settle_s: float = 1.0, hold_s: float = 1.0,
                  radius_m: float = NetRing.radius, times_s: tuple[float, ...] = REACH_TIMES_S,
                  time_to_impact_s: float | None = None) -> dict:
    """Distance to a target that jumps by each of ``offsets_b`` (K, 3), base-frame metres from the net.

    World i takes offset ``i % K``. Worlds that fall or restart during the run are left out (and
    counted). Per offset: the mean distance at ``times_s`` after the jump, the share of worlds whose
    net came within ``radius_m`` of the target (the net ring's radius) by each of those times, and the
    median time at which it first did. While settling no ball is announced; the jump is announced as
    an impact ``time_to_impact_s`` ahead (default: the task's announced time), which only policies
    that observe the time to impact see.
    """
    offsets = _check_offsets(offsets_b, env.num_envs)
    if not (settle_s >= 0 and hold_s > 0 and all(0 < t <= hold_s for t in times_s)):
        raise ValueError(f"need settle_s >= 0 and 0 < times_s <= hold_s, got {settle_s}, {times_s}, {hold_s}")
    n, dev = env.num_envs, env.device
    everyone = torch.arange(n, device=dev)
    which = np.arange(n) % len(offsets)
    offset_of_world = torch.as_tensor(offsets[which], dtype=torch.float32, device=dev)
    settle_steps, hold_steps = int(round(settle_s / env.dt)), int(round(hold_s / env.dt))
    intact = torch.ones(n, dtype=torch.bool, device=dev)
    distances = []
    env.episode_length_buf[:] = 0
    with _targets_held(env), torch.inference_mode():
        env.set_targets_w(everyone, env.net_pos_w, time_to_impact_s=float("inf"))
        obs = env.get_observations()
        for step in range(settle_steps + hold_steps):
            if step == settle_steps:
                jumped = env.net_pos_w + quat_rotate(env.sim.qpos[:, 3:7], offset_of_world)
                env.set_targets_w(everyone, jumped, time_to_impact_s)
                obs = env.get_observations()
            obs, _, dones, _ = env.step(policy(obs["policy"]))
            intact &= ~dones
            if step >= settle_steps:
                distances.append((env.net_pos_w - env.target_pos_w).norm(dim=1))
    trace = torch.stack(distances, dim=1).cpu().numpy()  # (n, hold_steps): after 1, 2, ... steps
    kept = intact.cpu().numpy()
    after = np.arange(1, hold_steps + 1) * env.dt
    inside = trace < radius_m
    first_inside_s = np.where(inside.any(axis=1), after[np.argmax(inside, axis=1)], np.inf)  # inf: never
    at = {t: min(int(round(t / env.dt)), hold_steps) - 1 for t in times_s}
    per_offset = []
    for k, offset in enumerate(offsets):
        rows = (which == k) & kept
        reached = first_inside_s[rows]
        median = float(np.median(reached)) if reached.size else float("inf")
        per_offset.append({
            "offset_b_m": offset.tolist(),
            "worlds": int(rows.sum()),
            "mean_distance_m": {f"{t:g}": mean_or_nan(trace[rows, i]) for t, i in at.items()},
            "within_radius_share": {f"{t:g}": mean_or_nan(reached <= t + 1e-9) for t in times_s},
            # None: half of the worlds or more never got there within hold_s
            "median_time_to_radius_s": median if np.isfinite(median) else None,
        })
    announced = env.cfg.targets.announced_time_to_impact_s if time_to_impact_s is None else time_to_impact_s
    return {"radius_m": radius_m, "settle_s": settle_s, "hold_s": hold_s, "time_to_impact_s": announced,
            "dropped_worlds": int((~kept).sum()), "offsets": per_offset}
