#!/usr/bin/env python3
"""Export a checkpoint to ONNX with robot-side metadata, checked against torch with onnxruntime.

    python scripts/export_onnx.py                        # newest run, latest checkpoint
    python scripts/export_onnx.py --load_run 2026-12-13_22-00-00_demo --checkpoint 300 --out resources/policies/anymal_c_catch

Writes <out>/policy.onnx (input "obs" (1, 48), output "actions" (1, 12)) and <out>/policy.json
(the same metadata is embedded in the ONNX) and prints the max abs difference (must be < 1e-5).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from legged_catch.registry import task_registry
from legged_catch.training.cli import add_checkpoint_args, default_device
from legged_catch.training.export import ONNX_TOLERANCE, export_policy
from legged_catch.training.runner import make_runner
from legged_catch.training.runs import LOG_ROOT, find_checkpoint, find_run



def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="anymal_c_catch", choices=task_registry.names())
    add_checkpoint_args(p)
    p.add_argument("--log_root", default=str(LOG_ROOT))
    p.add_argument("--out", default=None, help="output folder (default: <run>/exported)")
    p.add_argument("--name", default="policy")
    p.add_argument("--device", default=None, help="device of the env that provides check observations")
    args = p.parse_args(argv)
    device = args.device or default_device()
    run = find_run(args.task, args.load_run, root=Path(args.log_root))
    ckpt = find_checkpoint(run, args.checkpoint)
    env_cfg, runner_cfg = task_registry.make_cfgs(args.task, {"env": {"num_envs": 4}})
    env = task_registry.make_env(args.task, env_cfg, device)
    runner = make_runner(env, runner_cfg, None, device)
    runner.load(str(ckpt), map_location=device)
    out = Path(args.out) if args.out else run / "exported"
    onnx_path, diff = export_policy(runner, env, args.task, out, args.name)
    print(f"exported {ckpt} -> {onnx_path} (+ {args.name}.json)")
    print(f"max abs difference onnxruntime vs torch: {diff:.3e} (tolerance {ONNX_TOLERANCE:.0e})")
    if diff >= ONNX_TOLERANCE:
        print("error: ONNX output differs from torch beyond tolerance", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
