"""Start a task's policy from another task's trained one, matching the observations by term name.

A task that adds an observation term (the throws task's ``time_to_impact``) cannot ``--resume`` the
shipped tracker: its first layers are wider. The tracker already reaches; the new task only has to make
it faster. So its weights are copied term by term into the new layout (each input column moved to where
its term sits now, rescaled if the term's scale changed), and the columns of new terms start at zero:
the widened policy acts exactly as the old one until it learns to use them. The optimizer starts fresh.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch

from legged_catch.envs.observations import ObservationGroup

FIRST_LAYER = "mlp.0.weight"


def source_layouts(run_dir: Path, sizes: dict[str, int]) -> dict[str, list[tuple[str, int, float]]]:
    """The (term, size, scale) rows of the actor's and the critic's inputs of the run in ``run_dir``,
    read from its ``env_cfg.json``; term sizes come from ``sizes`` (the new task's, same names same sizes)."""
    cfg_path = Path(run_dir) / "env_cfg.json"
    if not cfg_path.is_file():
        raise FileNotFoundError(f"warm start: no env_cfg.json in {run_dir} (a run folder or a shipped policy folder)")
    obs = json.loads(cfg_path.read_text())["observations"]
    unknown = [t for t in obs["policy"] + obs["critic_extra"] if t not in sizes]
    if unknown:
        raise ValueError(f"warm start: the source observes {unknown}, which the new task does not")
    groups = {"actor": obs["policy"], "critic": obs["policy"] + obs["critic_extra"]}
    return {model: [(t, sizes[t], float(obs["scales"].get(t, 1.0))) for t in terms] for model, terms in groups.items()}


def widen_first_layer(weight: torch.Tensor, source: list[tuple[str, int, float]], target: ObservationGroup,
                      model: str) -> torch.Tensor:
    """``weight`` (hidden, source width) as (hidden, target width): each source term's columns at the
    target term's place, times source scale / target scale (the input is raw value x scale); zeros elsewhere."""
    width = sum(size for _, size, _ in source)
    if weight.shape[1] != width:
        raise ValueError(f"warm start: the {model}'s first layer takes {weight.shape[1]} inputs, its env_cfg.json "
                         f"names terms of {width}")
    start, at = {}, 0
    for term in target.terms:
        start[term.name] = (at, term.scale)
        at += term.size
    missing = [name for name, _, _ in source if name not in start]
    if missing:
        raise ValueError(f"warm start: the new task's {model} does not observe {missing}")
    widened = weight.new_zeros(weight.shape[0], target.size)
    col = 0
    for name, size, scale in source:
        to, new_scale = start[name]
        widened[:, to:to + size] = weight[:, col:col + size] * (scale / new_scale)
        col += size
    return widened


def widened_state(checkpoint: Path, groups: dict[str, ObservationGroup]) -> dict:
    """The actor and critic state dicts of ``checkpoint`` (its folder holds the run's env_cfg.json) for the
    observation ``groups`` ("policy", "critic") of the new task, in the form ``PPO.load`` takes."""
    loaded = torch.load(checkpoint, map_location="cpu", weights_only=False)
    sizes = {t.name: t.size for g in groups.values() for t in g.terms}
    layouts = source_layouts(Path(checkpoint).parent, sizes)
    state = {}
    for model, group in (("actor", groups["policy"]), ("critic", groups["critic"])):
        weights = dict(loaded[f"{model}_state_dict"])
        weights[FIRST_LAYER] = widen_first_layer(weights[FIRST_LAYER], layouts[model], group, model)
        state[f"{model}_state_dict"] = weights
    return state


def warm_start(runner, env, checkpoint: Path) -> None:
    """Load ``checkpoint``'s actor and critic into ``runner``, widened to ``env``'s observations (the
    optimizer and the iteration count start fresh)."""
    state = widened_state(checkpoint, env.obs_groups)
    runner.alg.load(state, {"actor": True, "critic": True}, strict=True)
