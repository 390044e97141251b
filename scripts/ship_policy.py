#!/usr/bin/env python3
"""Package a trained run as the shipped policy: checkpoint, ONNX + metadata, metrics, learning curve.

    python scripts/train.py --num_envs 4096 --max_iterations 1000 --seed 1 --run_name shipped
    python scripts/ship_policy.py --load_run -1 --out resources/policies/anymal_c_catch

Writes into --out: model.pt (the checkpoint), policy.onnx and policy.json (export_onnx.py, checked
against torch), metrics.json (evaluate_tracking.py on --eval_envs envs, plus the training time
read from the run's TensorBoard events) and learning_curve.png (plot_training.py).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import shutil
import sys
from pathlib import Path

from legged_catch import ROOT_DIR
from legged_catch.training.cli import add_checkpoint_args
from legged_catch.training.runs import LOG_ROOT, find_checkpoint, find_run

SCRIPTS = Path(__file__).resolve().parent


def _script(name: str):
    spec = importlib.util.spec_from_file_location(f"scripts_{name}", SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="anymal_c_catch")
    add_checkpoint_args(p)
    p.add_argument("--log_root", default=str(LOG_ROOT))
    p.add_argument("--out", default=str(ROOT_DIR / "resources" / "policies" / "anymal_c_catch"))
    p.add_argument("--device", default=None)
    p.add_argument("--eval_envs", type=int, default=1024)
    args = p.parse_args(argv)
    run = find_run(args.task, args.load_run, root=Path(args.log_root))
    ckpt = find_checkpoint(run, args.checkpoint)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    shutil.copy(ckpt, out / "model.pt")
    common = ["--task", args.task, "--log_root", args.log_root, "--load_run", str(run),
              "--checkpoint", str(args.checkpoint)] + (["--device", args.device] if args.device else [])
    if _script("export_onnx").main(common + ["--out", str(out)]) != 0:
        return 1
    metrics_path = out / "metrics.json"
    _script("evaluate_tracking").main(common + ["--num_envs", str(args.eval_envs), "--json", str(metrics_path)])
    metrics = json.loads(metrics_path.read_text())
    metrics.pop("mean_distance_trace_m", None)
    events = sorted(run.glob("events.out.tfevents*"))
    plot = _script("plot_training")
    if events:
        scalars = plot.load_scalars(events[-1])
        plot.plot(scalars, out / "learning_curve.png", f"{args.task}: {run.name}")
        wall = scalars.get("Train/mean_reward/time")
        if wall:
            metrics["training_wall_time_s"] = float(max(wall[0]))
        metrics["training_iterations"] = int(max(scalars["Train/mean_reward"][0])) + 1
    metrics.update({"checkpoint": ckpt.name, "run": run.name})
    metrics_path.write_text(json.dumps(metrics, indent=2))
    print(f"shipped {ckpt} -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
