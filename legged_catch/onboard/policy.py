"""The exported ONNX policy, checked against its metadata before the robot moves."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnxruntime as ort

from legged_catch.onboard.policy_metadata import (
    ACTION_OUTPUT_NAME,
    OBS_INPUT_NAME,
    PolicyMetadata,
    PolicyMetadataError,
    load_metadata_json,
    metadata_from_onnx_props,
)


class OnnxPolicy:
    """actions = policy(obs) on onnxruntime's CPU provider, one observation at a time.

    Metadata comes from ``metadata_path`` when given, else the ONNX file's embedded entry, else a
    ``.json`` sidecar with the same stem. Every disagreement is a one-line ``PolicyMetadataError``.
    """

    def __init__(self, onnx_path: str | Path, metadata_path: str | Path | None = None, num_threads: int = 1):
        onnx_path = Path(onnx_path)
        if not onnx_path.is_file():
            raise PolicyMetadataError(f"policy file not found: {onnx_path}")
        options = ort.SessionOptions()
        options.intra_op_num_threads = num_threads
        options.inter_op_num_threads = 1
        try:
            self.session = ort.InferenceSession(str(onnx_path), options, providers=["CPUExecutionProvider"])
        except Exception as err:  # onnxruntime raises several unrelated types for unreadable files
            raise PolicyMetadataError(f"{onnx_path}: not a loadable ONNX model ({type(err).__name__})") from None
        self.metadata = self._find_metadata(onnx_path, metadata_path)
        self._check_graph(onnx_path)

    def _find_metadata(self, onnx_path: Path, metadata_path: str | Path | None) -> PolicyMetadata:
        if metadata_path is not None:
            return load_metadata_json(metadata_path)
        props = self.session.get_modelmeta().custom_metadata_map
        sidecar = onnx_path.with_suffix(".json")
        try:
            return metadata_from_onnx_props(props, str(onnx_path))
        except PolicyMetadataError:
            if sidecar.is_file():
                return load_metadata_json(sidecar)
            raise

    def _check_graph(self, onnx_path: Path) -> None:
        inputs, outputs = self.session.get_inputs(), self.session.get_outputs()
        if len(inputs) != 1 or inputs[0].name != OBS_INPUT_NAME:
            raise PolicyMetadataError(f"{onnx_path}: expected one input named {OBS_INPUT_NAME!r}, "
                                      f"got {[i.name for i in inputs]}")
        if not outputs or outputs[0].name != ACTION_OUTPUT_NAME:
            raise PolicyMetadataError(f"{onnx_path}: expected an output named {ACTION_OUTPUT_NAME!r}, "
                                      f"got {[o.name for o in outputs]}")
        if inputs[0].type != "tensor(float)":
            raise PolicyMetadataError(f"{onnx_path}: input {OBS_INPUT_NAME!r} is {inputs[0].type}, expected float32")
        obs_width, action_width = inputs[0].shape[-1], outputs[0].shape[-1]
        if obs_width != self.metadata.obs_size:
            raise PolicyMetadataError(f"{onnx_path}: ONNX input has {obs_width} values but the metadata's "
                                      f"observation terms sum to {self.metadata.obs_size}")
        if action_width != self.metadata.num_joints:
            raise PolicyMetadataError(f"{onnx_path}: ONNX output has {action_width} values but the metadata "
                                      f"names {self.metadata.num_joints} joints")

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Raw action (num_joints,) float64 for one observation of shape (1, obs_size)."""
        (actions,) = self.session.run([ACTION_OUTPUT_NAME], {OBS_INPUT_NAME: obs})
        return np.asarray(actions, dtype=np.float64).reshape(-1)
