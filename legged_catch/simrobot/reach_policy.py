"""A hand-made linear stand-in for the trained policy: shift the body toward the net target.

Not a learned policy and no lunge: it translates the base with the feet planted, using the legs'
kinematics at the nominal stance. As one linear ONNX layer (the export contract, no torch):

    action = gain * M (impact_point_b - net_offset_b) / action_scale

where M (12 x 3) maps a base translation to the joint offsets that keep every foot in place.
Proportional on the base-frame error, so it gets part of the way (about 10 cm sideways before
the body rolls); it is there to check the frames and signs of the whole loop (a latched target
must move the net toward it) and to measure the loop with a robot that moves, not to catch.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from legged_catch.onboard.linear_policy import write_linear_policy
from legged_catch.onboard.observation import ObservationBuilder
from legged_catch.onboard.policy_metadata import PolicyMetadata


def base_shift_jacobian(model: mujoco.MjModel, metadata: PolicyMetadata, step: float = 1e-4) -> np.ndarray:
    """M (num_joints x 3): joint offsets per metre of base translation with the feet fixed."""
    data = mujoco.MjData(model)
    joints = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) for name in metadata.joint_names]
    qpos_idx = np.array([model.jnt_qposadr[j] for j in joints])
    legs = sorted({name.split("_")[0] for name in metadata.joint_names})
    shift = np.zeros((metadata.num_joints, 3))
    for leg in legs:
        foot = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{leg}_FOOT")
        if foot < 0:
            raise ValueError(f"the robot MJCF has no site {leg}_FOOT")
        rows = [i for i, name in enumerate(metadata.joint_names) if name.startswith(f"{leg}_")]
        jacobian = np.zeros((3, len(rows)))
        for column, row in enumerate(rows):
            for sign in (1.0, -1.0):
                data.qpos[:] = model.qpos0
                data.qpos[qpos_idx] = metadata.default_joint_pos
                data.qpos[qpos_idx[row]] += sign * step
                mujoco.mj_kinematics(model, data)
                jacobian[:, column] += sign * data.site_xpos[foot] / (2 * step)
        # Base +d with the feet fixed = every foot -d in the (unrotated) base frame.
        shift[rows] = np.linalg.solve(jacobian, -np.eye(3))
    return shift


def write_reach_policy(path: str | Path, model: mujoco.MjModel, metadata: PolicyMetadata, gain: float = 1.0) -> Path:
    target = ObservationBuilder(metadata).slice_of("impact_point_b")
    target_scale = metadata.observation[[t.name for t in metadata.observation].index("impact_point_b")].scale
    per_metre = gain * base_shift_jacobian(model, metadata) / metadata.action_scale  # (12, 3)
    weight = np.zeros((metadata.obs_size, metadata.num_joints))
    weight[target] = per_metre.T / target_scale
    bias = -per_metre @ np.asarray(metadata.net_offset_b)
    return write_linear_policy(path, metadata, weight=weight, bias=bias)
