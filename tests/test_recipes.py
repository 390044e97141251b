"""The experiment recipes of docs/experiments/recipes.md still apply to the registered tasks' configs."""

from __future__ import annotations

import shlex

import pytest

from legged_catch import ROOT_DIR
from tests.scripts.conftest import load_script


def _recipes() -> list[str]:
    text = (ROOT_DIR / "docs" / "experiments" / "recipes.md").read_text()
    block = text.split("```bash\n", 1)[1].split("```", 1)[0]
    return [line for line in block.splitlines() if line.startswith("python scripts/train.py")]


def test_there_are_recipes():
    assert len(_recipes()) >= 9


@pytest.mark.parametrize("command", _recipes())
def test_a_recipe_parses_and_its_overrides_apply(command):
    args = load_script("train").parse_args(shlex.split(command)[2:])  # parse_args applies every --cfg
    assert args.task.startswith("anymal_c_catch")


def test_a_bad_runner_override_names_the_flag_and_the_key(capsys):
    with pytest.raises(SystemExit):
        load_script("train").parse_args(["--runner_cfg", "algorithm.entropy=0.1"])
    assert "--runner_cfg algorithm.entropy: unknown config key 'algorithm.entropy'" in capsys.readouterr().err
