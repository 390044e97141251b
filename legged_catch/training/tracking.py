"""Tracking quality of a policy: net-to-target distance some time after each target change, falls."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from legged_catch.training.policies import Policy


REACH_DELAYS_S = (0.25, 0.5)  # a thrown ball leaves the policy a few tenths of a second: how fast is the net there
# Targets drawn around the current net random-walk in height; the paper's box is +-0.15 m around the net.
HEIGHT_BINS_M = {"below -0.15": (-np.inf, -0.15), "within 0.15": (-0.15, 0.15), "above 0.15": (0.15, np.inf)}


def evaluate(env, policy: Policy, delay_s: float = 1.0, seconds: float | None = None,
             reach_delays_s: tuple[float, ...] = REACH_DELAYS_S,
             on_step: Callable[[int, int], None] | None = None) -> dict:
    """Run ``policy`` on ``env`` for one episode per world; collect distances and falls (and what fell).

    The main figure is the distance ``delay_s`` after each target change; ``reach_delays_s`` give the
    mean distance at those earlier times (the speed of the reach, which catching needs). From
    ``delay_s`` on, until the next change, the base's angular speed is averaged: how still it holds.
    ``on_step(step, steps)`` is called after every step (progress output).
    """
    n, dev = env.num_envs, env.device
    steps = int(round((seconds or env.max_episode_length_s) / env.dt))
    since_change = torch.zeros(n, dtype=torch.long, device=dev)
    last_target = env.target_pos_w.clone()
    first_episode = torch.ones(n, dtype=torch.bool, device=dev)
    fell = torch.zeros(n, dtype=torch.bool, device=dev)
    bodies = list(env.cfg.asset.termination_bodies)
    falls_by_body = torch.zeros(len(bodies), dtype=torch.long, device=dev)
    fall_times: list[float] = []
    env.episode_length_buf[:] = 0
    distance_trace = []
    sample_steps = {d: int(round(d / env.dt)) for d in (delay_s, *reach_delays_s)}
    samples = {d: [] for d in sample_steps}
    target_heights = []  # of the delay_s samples: target height above the net's height at the spawn
    holding_ang_speed = []
    obs = env.get_observations()
    with torch.inference_mode():
        for step in range(steps):
            obs, _, dones, extras = env.step(policy(obs["policy"]))
            falls = extras["falls"] & first_episode
            fell |= falls
            falls_by_body += env.termination_contacts[falls].sum(dim=0)
            fall_times += [round((step + 1) * env.dt, 3)] * int(falls.sum())
            first_episode &= ~dones
            changed = (env.target_pos_w - last_target).norm(dim=1) > 1e-6
            since_change = torch.where(changed | dones, torch.zeros_like(since_change), since_change + 1)
            last_target = env.target_pos_w.clone()
            dist = (env.net_pos_w - env.target_pos_w).norm(dim=1)
            distance_trace.append(dist.mean().item())
            for d, k in sample_steps.items():
                due = (since_change == k) & first_episode
                samples[d].append(dist[due])
                if d == delay_s:
                    target_heights.append((env.target_pos_w[:, 2] - env.spawn_net_z_w)[due])
            holding = (since_change >= sample_steps[delay_s]) & first_episode
            holding_ang_speed.append(env.base_ang_vel[holding].norm(dim=1))
            if on_step is not None:
                on_step(step + 1, steps)
    at = {d: torch.cat(v).cpu().numpy() if v else np.zeros(0) for d, v in samples.items()}
    d = at[delay_s]
    heights = torch.cat(target_heights).cpu().numpy()
    by_height = {}
    for name, (lo, hi) in HEIGHT_BINS_M.items():
        inside = (heights >= lo) & (heights < hi)
        by_height[name] = {"count": int(inside.sum()), "mean_distance_m": mean_or_nan(d[inside])}
    return {
        "num_envs": n, "seconds": steps * env.dt, "delay_s": delay_s, "num_samples": int(d.size),
        "mean_distance_m": mean_or_nan(d),
        "p95_distance_m": float(np.percentile(d, 95)) if d.size else float("nan"),
        # Where the misses are: targets far above the spawn height are out of the legs' reach.
        "mean_distance_by_target_height_m": by_height,
        "reach_mean_distance_m": {f"{r:g}": mean_or_nan(at[r]) for r in reach_delays_s},
        # How still the base holds a reached target. The camera rides on it, and the frontend's latched
        # impact points were twice as far off behind a policy that swayed twice as much (docs/experiments/training.md).
        "holding_base_ang_speed_rad_s": mean_or_nan(torch.cat(holding_ang_speed).cpu().numpy()),
        "fall_rate": float(fell.float().mean().item()),
        # What touched the ground in each first-episode fall (a fall can involve several bodies), and when.
        "falls_by_body": dict(zip(bodies, falls_by_body.tolist())),
        "fall_times_s": fall_times,
        "health": dict(env.unhealthy_counts),
        "mean_distance_trace_m": distance_trace,
    }


def mean_or_nan(values: np.ndarray) -> float:
    """Mean of ``values``; NaN for none (an empty bin prints as nan, not as an error)."""
    return float(values.mean()) if values.size else float("nan")
