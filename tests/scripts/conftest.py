"""Script tests share one 2-iteration CPU training run (its env compile dominates their time)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from legged_catch import ROOT_DIR

SCRIPTS = ROOT_DIR / "scripts"


def load_script(name: str):
    """Import scripts/<name>.py as a module so that its main(argv) runs in-process."""
    spec = importlib.util.spec_from_file_location(f"scripts_{name}", SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def trained_root(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("logs")
    assert load_script("train").main(["--num_envs", "8", "--max_iterations", "2", "--device", "cpu",
                                      "--log_root", str(root), "--run_name", "first"]) == 0
    return root
