"""actuator_net stands on its own: legged_catch uses it, never the reverse (no import circle)."""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import actuator_net


def test_importing_every_actuator_net_module_imports_nothing_of_legged_catch():
    modules = [f"actuator_net.{m.name}" for m in pkgutil.iter_modules(actuator_net.__path__)]
    code = ("import importlib, sys\n"
            f"for name in {modules!r}: importlib.import_module(name)\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'legged_catch'))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"
    assert len(modules) >= 10


def test_the_shipped_weights_are_found_by_actuator_net_itself():
    from actuator_net.artifact import DEFAULT_WEIGHTS, load_net

    assert DEFAULT_WEIGHTS.is_file() and DEFAULT_WEIGHTS.with_suffix(".json").is_file()
    load_net(DEFAULT_WEIGHTS)
