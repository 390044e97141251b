"""The contract between the training export and the robot: what ``policy.json`` says.

The export writes ``policy.onnx`` (input ``"obs"`` float32 (1, obs_size), output ``"actions"``
(1, num_joints)) and this metadata twice: as the sidecar ``policy.json`` and inside the ONNX file
under ``metadata_props[METADATA_KEY]``. The runner reads it back so that it never hard-codes the
observation layout, the joint order, the nominal stance or the action scaling.

Schema (``format_version`` 1)::

    {"format_version": 1, "task": str,
     "observation": [{"name": str, "size": int, "scale": float,
                      "offset": "default_joint_pos" | null, "noise": float,
                      "clip": [low, high]  (optional: raw-unit range applied first)}, ...],   # in order
     "joint_names": [str x 12], "default_joint_pos": [float x 12],
     "action_scale": float, "control_dt": float,
     "joint_pos_limits": {"lower": [float x 12], "upper": [float x 12]},
     "clip_observations": float, "clip_actions": float, "net_offset_b": [float x 3]}

Joint position target = default_joint_pos + action_scale * clip(action, +-clip_actions).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

FORMAT_VERSION = 1
METADATA_KEY = "legged_catch"
OBS_INPUT_NAME = "obs"
ACTION_OUTPUT_NAME = "actions"
OFFSET_DEFAULT_JOINT_POS = "default_joint_pos"
_KNOWN_OFFSETS = (None, OFFSET_DEFAULT_JOINT_POS)

LEGS = ("LF", "LH", "RF", "RH")
LEG_JOINTS = ("HAA", "HFE", "KFE")
ANYMAL_C_JOINT_NAMES = tuple(f"{leg}_{joint}" for leg in LEGS for joint in LEG_JOINTS)
# legged_gym's nominal stance: HFE +0.4 front / -0.4 hind, KFE -0.8 front / +0.8 hind.
ANYMAL_C_DEFAULT_JOINT_POS = (0.0, 0.4, -0.8, 0.0, -0.4, 0.8, 0.0, 0.4, -0.8, 0.0, -0.4, 0.8)
# ANYmal C URDF limits: HAA left [-0.72, 0.49], right [-0.49, 0.72]; HFE, KFE +-9.42 rad.
ANYMAL_C_JOINT_LOWER = (-0.72, -9.42, -9.42, -0.72, -9.42, -9.42, -0.49, -9.42, -9.42, -0.49, -9.42, -9.42)
ANYMAL_C_JOINT_UPPER = (0.49, 9.42, 9.42, 0.49, 9.42, 9.42, 0.72, 9.42, 9.42, 0.72, 9.42, 9.42)


class PolicyMetadataError(ValueError):
    """The policy metadata is missing, malformed or disagrees with the ONNX graph (one line)."""


@dataclass(frozen=True)
class ObservationTerm:
    """One named slice of the policy input: obs = (clip(value) - offset) * scale.

    ``clip`` bounds a raw value that may be unbounded by nature: the time to impact is infinite while
    no ball flies, and the policy was trained to see the upper bound then.
    """

    name: str
    size: int
    scale: float = 1.0
    offset: str | None = None
    noise: float = 0.0
    clip: tuple[float, float] | None = None

    def to_dict(self) -> dict[str, Any]:
        data = {"name": self.name, "size": self.size, "scale": self.scale, "offset": self.offset, "noise": self.noise}
        if self.clip is not None:
            data["clip"] = list(self.clip)
        return data


# The paper's 48-dim observation, in order (Sec. IV), with legged_gym's scales.
PAPER_OBSERVATION = (
    ObservationTerm("impact_point_b", 3, 1.0),
    ObservationTerm("projected_gravity", 3, 1.0, noise=0.05),
    ObservationTerm("base_lin_vel", 3, 2.0, noise=0.1),
    ObservationTerm("base_ang_vel", 3, 0.25, noise=0.2),
    ObservationTerm("dof_pos", 12, 1.0, offset=OFFSET_DEFAULT_JOINT_POS, noise=0.01),
    ObservationTerm("dof_vel", 12, 0.05, noise=1.5),
    ObservationTerm("actions", 12, 1.0),
)


@dataclass(frozen=True)
class PolicyMetadata:
    """Everything the runner needs besides the ONNX graph; defaults are ANYmal C / the paper."""

    task: str = "anymal_c_catch"
    observation: tuple[ObservationTerm, ...] = PAPER_OBSERVATION
    joint_names: tuple[str, ...] = ANYMAL_C_JOINT_NAMES
    default_joint_pos: tuple[float, ...] = ANYMAL_C_DEFAULT_JOINT_POS
    action_scale: float = 0.5
    control_dt: float = 0.02
    joint_pos_lower: tuple[float, ...] = ANYMAL_C_JOINT_LOWER
    joint_pos_upper: tuple[float, ...] = ANYMAL_C_JOINT_UPPER
    clip_observations: float = 100.0
    clip_actions: float = 100.0
    net_offset_b: tuple[float, float, float] = (0.0, 0.0, 0.5)
    format_version: int = field(default=FORMAT_VERSION)

    def __post_init__(self) -> None:
        _validate(self)

    @property
    def obs_size(self) -> int:
        return sum(term.size for term in self.observation)

    @property
    def num_joints(self) -> int:
        return len(self.joint_names)

    def joint_targets(self, action: np.ndarray) -> np.ndarray:
        """Joint position targets for a raw policy action (before the safety clamp)."""
        clipped = np.clip(np.asarray(action, dtype=np.float64), -self.clip_actions, self.clip_actions)
        return np.asarray(self.default_joint_pos) + self.action_scale * clipped

    def to_dict(self) -> dict[str, Any]:
        return {
            "format_version": self.format_version,
            "task": self.task,
            "observation": [term.to_dict() for term in self.observation],
            "joint_names": list(self.joint_names),
            "default_joint_pos": list(self.default_joint_pos),
            "action_scale": self.action_scale,
            "control_dt": self.control_dt,
            "joint_pos_limits": {"lower": list(self.joint_pos_lower), "upper": list(self.joint_pos_upper)},
            "clip_observations": self.clip_observations,
            "clip_actions": self.clip_actions,
            "net_offset_b": list(self.net_offset_b),
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)

    @classmethod
    def from_dict(cls, data: Any, source: str = "metadata") -> "PolicyMetadata":
        """Parse and validate a decoded ``policy.json``; errors name the field and the source."""
        try:
            return _parse(data)
        except PolicyMetadataError as err:
            raise PolicyMetadataError(f"{source}: {err}") from None


def _require(data: Mapping[str, Any], key: str) -> Any:
    if key not in data:
        raise PolicyMetadataError(f"missing field {key!r}")
    return data[key]


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise PolicyMetadataError(f"{what} must be a finite number, got {value!r}")
    return float(value)


def _vector(value: Any, size: int, what: str) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != size:
        raise PolicyMetadataError(f"{what} must be a list of {size} numbers, got {value!r}")
    return tuple(_number(v, f"{what}[{i}]") for i, v in enumerate(value))


def _parse_term(index: int, data: Any) -> ObservationTerm:
    what = f"observation[{index}]"
    if not isinstance(data, Mapping):
        raise PolicyMetadataError(f"{what} must be an object, got {data!r}")
    name, size = _require(data, "name"), _require(data, "size")
    if not isinstance(name, str) or not name:
        raise PolicyMetadataError(f"{what}.name must be a non-empty string, got {name!r}")
    if isinstance(size, bool) or not isinstance(size, int):
        raise PolicyMetadataError(f"{what}.size must be an integer, got {size!r}")
    clip = data.get("clip")
    return ObservationTerm(name=name, size=size, scale=_number(_require(data, "scale"), f"{what}.scale"),
                           offset=_require(data, "offset"), noise=_number(data.get("noise", 0.0), f"{what}.noise"),
                           clip=None if clip is None else _vector(clip, 2, f"{what}.clip"))


def _parse(data: Any) -> PolicyMetadata:
    if not isinstance(data, Mapping):
        raise PolicyMetadataError(f"top level must be a JSON object, got {type(data).__name__}")
    version = _require(data, "format_version")
    if version != FORMAT_VERSION:
        raise PolicyMetadataError(f"format_version {version!r} is not supported (expected {FORMAT_VERSION})")
    terms = _require(data, "observation")
    if not isinstance(terms, list) or not terms:
        raise PolicyMetadataError("observation must be a non-empty list of terms")
    joint_names = _require(data, "joint_names")
    if not isinstance(joint_names, list) or not all(isinstance(n, str) for n in joint_names):
        raise PolicyMetadataError(f"joint_names must be a list of strings, got {joint_names!r}")
    num_joints = len(joint_names)
    limits = _require(data, "joint_pos_limits")
    if not isinstance(limits, Mapping):
        raise PolicyMetadataError(f"joint_pos_limits must be an object with lower/upper, got {limits!r}")
    task = _require(data, "task")
    if not isinstance(task, str):
        raise PolicyMetadataError(f"task must be a string, got {task!r}")
    return PolicyMetadata(
        task=task,
        observation=tuple(_parse_term(i, term) for i, term in enumerate(terms)),
        joint_names=tuple(joint_names),
        default_joint_pos=_vector(_require(data, "default_joint_pos"), num_joints, "default_joint_pos"),
        action_scale=_number(_require(data, "action_scale"), "action_scale"),
        control_dt=_number(_require(data, "control_dt"), "control_dt"),
        joint_pos_lower=_vector(_require(limits, "lower"), num_joints, "joint_pos_limits.lower"),
        joint_pos_upper=_vector(_require(limits, "upper"), num_joints, "joint_pos_limits.upper"),
        clip_observations=_number(_require(data, "clip_observations"), "clip_observations"),
        clip_actions=_number(_require(data, "clip_actions"), "clip_actions"),
        net_offset_b=_vector(_require(data, "net_offset_b"), 3, "net_offset_b"),
        format_version=version,
    )


def _validate(meta: PolicyMetadata) -> None:
    """Consistency checks that hold however the metadata was made (parsed or constructed)."""
    names = [term.name for term in meta.observation]
    if len(set(names)) != len(names):
        raise PolicyMetadataError(f"observation term names repeat: {names}")
    for term in meta.observation:
        if term.size <= 0:
            raise PolicyMetadataError(f"observation term {term.name!r} has size {term.size}, must be > 0")
        if term.offset not in _KNOWN_OFFSETS:
            raise PolicyMetadataError(f"observation term {term.name!r} has unknown offset {term.offset!r}; "
                                      f"known: {list(_KNOWN_OFFSETS)}")
        if term.clip is not None and not (len(term.clip) == 2 and term.clip[0] < term.clip[1]):
            raise PolicyMetadataError(f"observation term {term.name!r} has clip {list(term.clip)}, "
                                      f"expected [low, high] with low < high")
        if term.offset == OFFSET_DEFAULT_JOINT_POS and term.size != meta.num_joints:
            raise PolicyMetadataError(f"observation term {term.name!r} is offset by default_joint_pos but has "
                                      f"size {term.size}, not {meta.num_joints}")
    if len(set(meta.joint_names)) != meta.num_joints or meta.num_joints == 0:
        raise PolicyMetadataError(f"joint_names must be unique and non-empty, got {list(meta.joint_names)}")
    for what in ("default_joint_pos", "joint_pos_lower", "joint_pos_upper"):
        if len(getattr(meta, what)) != meta.num_joints:
            raise PolicyMetadataError(f"{what} has {len(getattr(meta, what))} values for {meta.num_joints} joints")
    lower, upper = np.asarray(meta.joint_pos_lower), np.asarray(meta.joint_pos_upper)
    if np.any(lower >= upper):
        raise PolicyMetadataError("joint_pos_limits: every lower limit must be below its upper limit")
    default = np.asarray(meta.default_joint_pos)
    if np.any(default < lower) or np.any(default > upper):
        raise PolicyMetadataError("default_joint_pos lies outside joint_pos_limits")
    for what in ("action_scale", "control_dt", "clip_observations", "clip_actions"):
        if not getattr(meta, what) > 0:
            raise PolicyMetadataError(f"{what} must be > 0, got {getattr(meta, what)!r}")
    if len(meta.net_offset_b) != 3:
        raise PolicyMetadataError(f"net_offset_b must have 3 values, got {len(meta.net_offset_b)}")


def _decode_json(text: str, source: str) -> PolicyMetadata:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise PolicyMetadataError(f"{source}: not valid JSON ({err.msg} at line {err.lineno})") from None
    return PolicyMetadata.from_dict(data, source)


def load_metadata_json(path: str | Path) -> PolicyMetadata:
    """Read a sidecar ``policy.json``."""
    path = Path(path)
    if not path.is_file():
        raise PolicyMetadataError(f"policy metadata file not found: {path}")
    return _decode_json(path.read_text(), str(path))


def metadata_from_onnx_props(props: Mapping[str, str], source: str) -> PolicyMetadata:
    """Read the metadata embedded in an ONNX model's ``metadata_props`` (a name -> string map)."""
    if METADATA_KEY not in props:
        raise PolicyMetadataError(f"{source}: ONNX metadata has no {METADATA_KEY!r} entry "
                                  f"(export it with the policy metadata, or pass the policy.json)")
    return _decode_json(props[METADATA_KEY], f"{source} metadata")


def load_metadata(path: str | Path) -> PolicyMetadata:
    """Load the metadata from a ``.json`` sidecar or from an ``.onnx`` file's embedded props."""
    path = Path(path)
    if path.suffix == ".json":
        return load_metadata_json(path)
    if not path.is_file():
        raise PolicyMetadataError(f"policy file not found: {path}")
    import onnxruntime as ort  # local: keeps this module importable for pure-JSON use

    try:
        session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    except Exception as err:  # onnxruntime raises several unrelated types for unreadable files
        raise PolicyMetadataError(f"{path}: not a loadable ONNX model ({type(err).__name__})") from None
    return metadata_from_onnx_props(session.get_modelmeta().custom_metadata_map, str(path))
