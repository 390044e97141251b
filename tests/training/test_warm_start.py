"""A policy widened to a task with more observation terms acts exactly as before until it learns to use them."""

from __future__ import annotations

import json

import pytest
import torch

import legged_catch.envs.anymal_c_catch.task  # noqa: F401  (registers impact_point_b, time_to_impact)
from legged_catch.envs.observations import ObservationGroup, ObsTerm
from legged_catch.training.warm_start import source_layouts, widen_first_layer

SOURCE = [("impact_point_b", 3, 1.0), ("base_lin_vel", 3, 2.0), ("dof_pos", 12, 1.0)]


def _target(lin_vel_scale: float = 2.0) -> ObservationGroup:
    terms = [ObsTerm("impact_point_b", 3, 1.0, 0.0), ObsTerm("time_to_impact", 1, 1.0, 0.0),
             ObsTerm("base_lin_vel", 3, lin_vel_scale, 0.0), ObsTerm("dof_pos", 12, 1.0, 0.0)]
    return ObservationGroup(terms, noisy=False, clip=100.0)


def _raw_terms(gen: torch.Generator) -> dict[str, torch.Tensor]:
    sizes = {"impact_point_b": 3, "time_to_impact": 1, "base_lin_vel": 3, "dof_pos": 12}
    return {name: torch.randn(5, size, generator=gen) for name, size in sizes.items()}


@pytest.mark.parametrize("lin_vel_scale", [2.0, 0.5])
def test_widened_layer_gives_the_source_outputs_whatever_the_new_term(lin_vel_scale):
    gen = torch.Generator().manual_seed(0)
    weight = torch.randn(16, 18, generator=gen)
    widened = widen_first_layer(weight, SOURCE, _target(lin_vel_scale), "actor")
    assert widened.shape == (16, 19)
    raw = _raw_terms(gen)
    source_in = torch.cat([raw[name] * scale for name, _, scale in SOURCE], dim=1)
    for time_to_impact in (0.0, 0.3, 1.0):
        raw["time_to_impact"] = torch.full((5, 1), time_to_impact)
        target_in = torch.cat([raw[t.name] * t.scale for t in _target(lin_vel_scale).terms], dim=1)
        torch.testing.assert_close(target_in @ widened.T, source_in @ weight.T, rtol=1e-5, atol=1e-5)


def test_widening_refuses_a_term_the_new_task_lacks_and_a_wrong_width():
    weight = torch.zeros(4, 18)
    with pytest.raises(ValueError, match="does not observe \\['foot_contacts'\\]"):
        widen_first_layer(torch.zeros(4, 22), SOURCE + [("foot_contacts", 4, 1.0)], _target(), "critic")
    with pytest.raises(ValueError, match="first layer takes 17 inputs"):
        widen_first_layer(weight[:, :17], SOURCE, _target(), "actor")


def test_source_layout_is_read_from_the_runs_env_cfg(tmp_path):
    obs = {"policy": ["impact_point_b", "base_lin_vel"], "critic_extra": ["dof_pos"], "scales": {"base_lin_vel": 2.0}}
    (tmp_path / "env_cfg.json").write_text(json.dumps({"observations": obs}))
    layouts = source_layouts(tmp_path, {"impact_point_b": 3, "base_lin_vel": 3, "dof_pos": 12})
    assert layouts["actor"] == [("impact_point_b", 3, 1.0), ("base_lin_vel", 3, 2.0)]
    assert [row[0] for row in layouts["critic"]] == ["impact_point_b", "base_lin_vel", "dof_pos"]
    with pytest.raises(ValueError, match="the source observes \\['dof_pos'\\]"):
        source_layouts(tmp_path, {"impact_point_b": 3, "base_lin_vel": 3})
    with pytest.raises(FileNotFoundError, match="no env_cfg.json"):
        source_layouts(tmp_path / "missing", {})
