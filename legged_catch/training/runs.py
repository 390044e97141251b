"""Run folders ``logs/<task>/<YYYY-mm-dd_HH-MM-SS>_<run_name>/`` and checkpoint look-up (legged_gym's layout)."""

from __future__ import annotations

import json
import re
from datetime import datetime
from pathlib import Path

from legged_catch import ROOT_DIR

LOG_ROOT = ROOT_DIR / "logs"
_CHECKPOINT = re.compile(r"model_(\d+)\.pt$")
SHIPPED_CHECKPOINT = "model.pt"  # what ship_policy.py names the checkpoint it packages
SHIPPED_METRICS = "metrics.json"  # and its evaluation and training record
RESUMED_FROM = "resumed_from.json"  # written by train.py --resume into the new run folder


def new_run_dir(task: str, run_name: str = "", root: Path = LOG_ROOT) -> Path:
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    return Path(root) / task / (f"{stamp}_{run_name}" if run_name else stamp)


def find_run(task: str, load_run: str = "-1", root: Path = LOG_ROOT) -> Path:
    """A run folder: ``-1`` means the newest one; otherwise a folder name or a path."""
    if load_run not in ("-1", "") and Path(load_run).is_dir():
        return Path(load_run)
    task_dir = Path(root) / task
    runs = sorted(p for p in task_dir.glob("*") if p.is_dir() and any(p.glob("model_*.pt")))
    if not runs:
        raise FileNotFoundError(f"no run with checkpoints under {task_dir}")
    if load_run in ("-1", ""):
        return runs[-1]
    match = task_dir / load_run
    if not match.is_dir():
        raise FileNotFoundError(f"run {load_run!r} not found under {task_dir}; have: {[p.name for p in runs]}")
    return match


def find_checkpoint(run_dir: Path, checkpoint: int = -1) -> Path:
    """``model_<checkpoint>.pt`` in ``run_dir``; ``-1`` picks the highest iteration (or a shipped ``model.pt``)."""
    found = {int(m.group(1)): p for p in Path(run_dir).glob("model_*.pt") if (m := _CHECKPOINT.search(p.name))}
    if not found and checkpoint == -1 and (Path(run_dir) / SHIPPED_CHECKPOINT).is_file():
        return Path(run_dir) / SHIPPED_CHECKPOINT  # a shipped policy folder (scripts/ship_policy.py)
    if not found:
        raise FileNotFoundError(f"no model_*.pt checkpoint in {run_dir}")
    if checkpoint == -1:
        return found[max(found)]
    if checkpoint not in found:
        raise FileNotFoundError(f"checkpoint model_{checkpoint}.pt not in {run_dir}; have {sorted(found)}")
    return found[checkpoint]


def record_resume(run_dir: Path, checkpoint: Path) -> None:
    """Note in a resumed run's folder which run and checkpoint it continues (its curves continue that run's).

    The path too: a fine-tune of a shipped policy continues a folder that is not a sibling run.
    """
    (Path(run_dir) / RESUMED_FROM).write_text(json.dumps({"run": checkpoint.parent.name, "checkpoint": checkpoint.name,
                                                          "path": str(checkpoint.parent.resolve())}))


def run_lineage(run_dir: Path) -> list[Path]:
    """``run_dir`` and the runs it was resumed from (sibling folders, or a shipped policy folder), oldest first."""
    chain = [Path(run_dir)]
    while (link := chain[-1] / RESUMED_FROM).is_file():
        origin = json.loads(link.read_text())
        # The sibling first: a logs folder copied from another machine keeps its run names, not its paths.
        parent = chain[-1].parent / origin["run"]
        if not parent.is_dir() and "path" in origin:
            parent = Path(origin["path"])
        if not parent.is_dir() or parent in chain:
            break
        chain.append(parent)
    return chain[::-1]


def shipped_origin(run_dir: Path) -> dict | None:
    """The metrics of the shipped policy that ``run_dir``'s lineage fine-tunes, or None when it starts from scratch.

    A shipped folder keeps no TensorBoard events, so its training iterations and time are known only from there.
    """
    metrics = run_lineage(run_dir)[0] / SHIPPED_METRICS
    return json.loads(metrics.read_text()) if metrics.is_file() else None
