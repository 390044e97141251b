"""Config variants from the command line: one value by its dotted path, checked like any override."""

from __future__ import annotations

import argparse

import pytest

from legged_catch.registry import task_registry
from legged_catch.training.cli import cfg_assignment


def test_a_dotted_assignment_sets_one_value_and_keeps_the_rest():
    cfg, _ = task_registry.make_cfgs("anymal_c_catch_throws")
    scales = dict(cfg.rewards.scales)
    cfg.assign("rewards.scales.catch_bonus", 6)
    assert cfg.rewards.scales == {**scales, "catch_bonus": 6}
    cfg.assign("throws.wait_s", [0.2, 1.0])
    cfg.assign("env.num_envs", 16)
    assert cfg.throws.wait_s == [0.2, 1.0] and cfg.env.num_envs == 16
    # the class defaults are untouched: variants of one process never leak into another config
    assert task_registry.make_cfgs("anymal_c_catch_throws")[0].rewards.scales == scales


@pytest.mark.parametrize("key, value, error, match", [
    ("rewards.scalez.x", 1, KeyError, "unknown config key 'rewards.scalez'"),
    ("throws.wait_s.low", 1, KeyError, "'throws.wait_s' is a list; it has no 'low'"),
    ("env.num_envs", "many", TypeError, "'env.num_envs' expects int"),
    ("rewards.scales.a.b", 1, KeyError, "does not name an entry of a dict"),
])
def test_a_bad_assignment_names_the_key(key, value, error, match):
    cfg, _ = task_registry.make_cfgs("anymal_c_catch_throws")
    with pytest.raises(error, match=match):
        cfg.assign(key, value)


def test_command_line_values_are_json_or_words():
    assert cfg_assignment("rewards.scales.catch_bonus=6") == ("rewards.scales.catch_bonus", 6)
    assert cfg_assignment("throws.hold_s=[0.2, 0.6]") == ("throws.hold_s", [0.2, 0.6])
    assert cfg_assignment("terrain.kind=flat") == ("terrain.kind", "flat")
    for bad in ("nokey", "=3", "a..b=1"):
        with pytest.raises(argparse.ArgumentTypeError, match="expected KEY.PATH=VALUE"):
            cfg_assignment(bad)
