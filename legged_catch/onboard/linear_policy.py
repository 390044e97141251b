"""Write a tiny linear ONNX policy that follows the export contract (tests and stand-in runs).

``actions = obs @ weight + bias``, built with the ``onnx`` package alone (no torch), opset 18,
input ``"obs"`` (1, obs_size), output ``"actions"`` (1, num_joints), metadata embedded under
``METADATA_KEY`` and written as a ``.json`` sidecar. A zero weight is the "hold the stance"
policy; the knobs that break the contract exist so that tests can check the runner's errors.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

from legged_catch.onboard.policy_metadata import ACTION_OUTPUT_NAME, METADATA_KEY, OBS_INPUT_NAME, PolicyMetadata

ONNX_OPSET = 18


def write_linear_policy(
    path: str | Path,
    metadata: PolicyMetadata,
    weight: np.ndarray | None = None,
    bias: np.ndarray | None = None,
    embed_metadata: bool = True,
    write_sidecar: bool = True,
    obs_size: int | None = None,
) -> Path:
    """Write ``path`` (.onnx) and, if asked, ``path.with_suffix('.json')``; return the ONNX path.

    ``obs_size`` overrides the input width (to make a deliberately wrong model).
    """
    path = Path(path)
    width = metadata.obs_size if obs_size is None else obs_size
    weight = np.zeros((width, metadata.num_joints)) if weight is None else np.asarray(weight)
    bias = np.zeros(metadata.num_joints) if bias is None else np.asarray(bias)
    if weight.shape != (width, metadata.num_joints) or bias.shape != (metadata.num_joints,):
        raise ValueError(f"weight must be ({width}, {metadata.num_joints}) and bias ({metadata.num_joints},), "
                         f"got {weight.shape} and {bias.shape}")
    graph = helper.make_graph(
        nodes=[helper.make_node("MatMul", [OBS_INPUT_NAME, "weight"], ["hidden"]),
               helper.make_node("Add", ["hidden", "bias"], [ACTION_OUTPUT_NAME])],
        name="linear_policy",
        inputs=[helper.make_tensor_value_info(OBS_INPUT_NAME, TensorProto.FLOAT, [1, width])],
        outputs=[helper.make_tensor_value_info(ACTION_OUTPUT_NAME, TensorProto.FLOAT, [1, metadata.num_joints])],
        initializer=[numpy_helper.from_array(weight.astype(np.float32), "weight"),
                     numpy_helper.from_array(bias.astype(np.float32).reshape(1, -1), "bias")],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", ONNX_OPSET)],
                              producer_name="legged_catch.onboard.linear_policy")
    model.ir_version = 10  # readable by onnxruntime >= 1.18
    if embed_metadata:
        helper.set_model_props(model, {METADATA_KEY: metadata.to_json()})
    onnx.checker.check_model(model)
    path.parent.mkdir(parents=True, exist_ok=True)
    onnx.save(model, str(path))
    if write_sidecar:
        path.with_suffix(".json").write_text(metadata.to_json())
    return path
