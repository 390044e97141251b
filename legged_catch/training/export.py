"""Export a trained policy to ONNX plus the metadata the robot side needs (format_version 1).

The metadata names the observation layout term by term (size, scale, offset, noise), the joint
order, nominal joint positions, action scale and control period, so that the onboard runner builds
observations and joint targets without hard-coded indices.  It is written beside the ONNX as
``<name>.json`` and embedded in the ONNX's metadata under the key ``legged_catch``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import torch

from legged_catch.training.policies import actor_policy

METADATA_KEY = "legged_catch"
FORMAT_VERSION = 1
ONNX_TOLERANCE = 1e-5  # max |onnxruntime - torch| accepted for an exported policy


def policy_metadata(env, task: str) -> dict:
    """The robot-side contract of ``env``'s policy observation group and action mapping."""
    limits = env.dof_pos_limits.cpu().numpy()
    return {
        "format_version": FORMAT_VERSION,
        "task": task,
        "observation": env.obs_groups["policy"].layout(),
        "joint_names": list(env.joint_names),
        "default_joint_pos": env.default_dof_pos[0].cpu().tolist(),
        "action_scale": float(env.cfg.control.action_scale),
        "control_dt": float(env.dt),
        "joint_pos_limits": {"lower": limits[:, 0].tolist(), "upper": limits[:, 1].tolist()},
        "clip_observations": float(env.cfg.env.clip_observations),
        "clip_actions": float(env.cfg.env.clip_actions),
        "net_offset_b": env.net_pos_b[0].cpu().tolist(),
    }


def export_policy(runner, env, task: str, out_dir: Path, name: str = "policy") -> tuple[Path, float]:
    """Write ``<name>.onnx`` and ``<name>.json``; return the ONNX path and its max |onnx - torch|."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    runner.export_policy_to_onnx(str(out_dir), f"{name}.onnx")
    onnx_path = out_dir / f"{name}.onnx"
    meta = policy_metadata(env, task)
    (out_dir / f"{name}.json").write_text(json.dumps(meta, indent=2))
    model = onnx.load(str(onnx_path))  # pulls in weights the exporter may have written beside it
    entry = model.metadata_props.add()
    entry.key, entry.value = METADATA_KEY, json.dumps(meta)
    # One self-contained file for the robot PC: the policy is small, so weights stay inline.
    onnx.save(model, str(onnx_path), save_as_external_data=False)
    Path(f"{onnx_path}.data").unlink(missing_ok=True)
    return onnx_path, max_abs_difference(runner, env, onnx_path)


def max_abs_difference(runner, env, onnx_path: Path, samples: int = 256) -> float:
    """Compare ONNX Runtime with the torch policy on real observations of ``env`` plus random ones."""
    obs = env.get_observations()["policy"].cpu()
    rand = torch.randn(samples, obs.shape[1]) * obs.std(dim=0, keepdim=True).clamp(min=0.1)
    x = torch.cat([obs, rand]).float()
    with torch.inference_mode():
        expected = actor_policy(runner, "cpu")(x).numpy()
    session = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    got = np.concatenate([session.run(None, {"obs": row[None].numpy()})[0] for row in x])
    return float(np.max(np.abs(got - expected)))
