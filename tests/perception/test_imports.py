"""The frontend runs on the robot PC: importing it must not pull in torch or warp."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_perception_imports_neither_torch_nor_warp():
    code = (
        "import sys, legged_catch.perception, legged_catch.perception.synthetic, legged_catch.perception.latency; "
        "heavy = sorted(m for m in sys.modules if m.split('.')[0] in ('torch', 'warp')); "
        "assert not heavy, heavy"
    )
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env={"PYTHONPATH": str(ROOT)}, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
