"""The shipped actuator-net files: ``<name>.pt`` (state dict) and ``<name>.json`` (how to feed it).

The JSON carries everything a runtime needs besides the weights: the architecture, the input
order, input and output scales, the history offsets and the sample rate they assume, a format
version and the SHA-256 of the weights file, so that a corrupt or mismatched pair fails loudly.

Inputs of the MLP, in order: the position error q* - q (rad) at each history offset, then the
joint velocity (rad/s) at each offset. The LSTM takes (q* - q, qd) of the current sample.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import torch
from torch import nn

from actuator_net.models import ActuatorLSTM, ActuatorMLP

FORMAT = "legged_catch.actuator_net"
FORMAT_VERSION = 1
INPUTS = ("joint_pos_error", "joint_vel")
ARCHITECTURES = ("mlp", "lstm")
# The shipped net, in the repository's resources/ (actuator_net imports nothing of legged_catch).
DEFAULT_WEIGHTS = Path(__file__).resolve().parent.parent / "resources" / "actuator_nets" / "anydrive_mlp.pt"


class ActuatorNetFileError(ValueError):
    """Missing, corrupt or mutually inconsistent actuator-net weights or JSON."""


@dataclass(frozen=True)
class NetSpec:
    """Architecture and input convention of one actuator net."""

    architecture: str = "mlp"
    hidden_sizes: tuple[int, ...] = (32, 32)
    activation: str = "softsign"
    # Hwangbo et al. 2019: 0, 7.5 and 15 ms (7.5 ms is interpolated at 200 Hz, see history.py).
    history_offsets_s: tuple[float, ...] = (0.0, 0.0075, 0.015)
    sample_dt_s: float = 0.005
    input_scale: tuple[float, float] = (1.0, 1.0)  # rad, rad/s: each input kind is divided by it
    output_scale_nm: float = 20.0  # the net's output times this is torque in N m
    inputs: tuple[str, ...] = field(default=INPUTS)

    def __post_init__(self) -> None:
        problems = []
        if self.architecture not in ARCHITECTURES:
            problems.append(f"architecture {self.architecture!r} not in {ARCHITECTURES}")
        if tuple(self.inputs) != INPUTS:
            problems.append(f"inputs {list(self.inputs)} are not {list(INPUTS)}")
        if not self.hidden_sizes or any(int(h) < 1 for h in self.hidden_sizes):
            problems.append(f"hidden_sizes {list(self.hidden_sizes)} must be positive")
        if self.architecture == "lstm" and (len(set(self.hidden_sizes)) != 1 or tuple(self.history_offsets_s) != (0.0,)):
            problems.append("an LSTM needs equal hidden_sizes (one per layer) and history_offsets_s [0.0]")
        if len(self.input_scale) != len(INPUTS) or any(not s > 0 for s in self.input_scale):
            problems.append(f"input_scale {list(self.input_scale)} must be {len(INPUTS)} positive numbers")
        if not self.output_scale_nm > 0 or not self.sample_dt_s > 0:
            problems.append("output_scale_nm and sample_dt_s must be positive")
        if problems:
            raise ActuatorNetFileError("invalid actuator-net spec: " + "; ".join(problems))

    def build_model(self) -> nn.Module:
        """A fresh (untrained) model of this architecture with the scales as fixed buffers."""
        if self.architecture == "mlp":
            per_input = [scale for scale in self.input_scale for _ in self.history_offsets_s]
            return ActuatorMLP(per_input, self.output_scale_nm, self.hidden_sizes, self.activation)
        return ActuatorLSTM(self.input_scale, self.output_scale_nm, self.hidden_sizes[0], len(self.hidden_sizes))


def json_path(weights: str | Path) -> Path:
    """The JSON that belongs to a weights file: same name, ``.json``."""
    return Path(weights).with_suffix(".json")


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def save_net(model: nn.Module, spec: NetSpec, weights: str | Path, training: dict[str, Any] | None = None) -> Path:
    """Write the weights and their JSON; returns the JSON path."""
    weights = Path(weights)
    weights.parent.mkdir(parents=True, exist_ok=True)
    torch.save({key: value.detach().cpu() for key, value in model.state_dict().items()}, weights)
    meta = {"format": FORMAT, "format_version": FORMAT_VERSION, "weights_file": weights.name,
            "weights_sha256": _sha256(weights), "net": asdict(spec), "training": training or {}}
    path = json_path(weights)
    path.write_text(json.dumps(meta, indent=2) + "\n")
    return path


def load_net(weights: str | Path) -> tuple[nn.Module, NetSpec, dict[str, Any]]:
    """Load and check a weights/JSON pair; returns (model in eval mode, spec, JSON contents)."""
    weights = Path(weights)
    meta_path = json_path(weights)
    for path in (weights, meta_path):
        if not path.is_file():
            raise ActuatorNetFileError(f"actuator-net file {path} does not exist (need both {weights.name} "
                                       f"and {meta_path.name})")
    try:
        meta = json.loads(meta_path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ActuatorNetFileError(f"{meta_path} is not valid JSON ({error})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ActuatorNetFileError(f"{meta_path} is not an actuator-net JSON (format must be {FORMAT!r})")
    if meta.get("format_version") != FORMAT_VERSION:
        raise ActuatorNetFileError(f"{meta_path} has format_version {meta.get('format_version')!r}; this "
                                   f"code reads version {FORMAT_VERSION}")
    if meta.get("weights_sha256") != _sha256(weights):
        raise ActuatorNetFileError(f"{weights} does not match {meta_path} (SHA-256 differs): the weights are "
                                   "corrupt or belong to another net; save both files together")
    try:
        net = dict(meta["net"])
        net = {key: tuple(value) if isinstance(value, list) else value for key, value in net.items()}
        spec = NetSpec(**net)
    except (KeyError, TypeError) as error:
        raise ActuatorNetFileError(f"{meta_path}: malformed 'net' section ({error})") from None
    try:
        state = torch.load(weights, map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises several types for unreadable files
        raise ActuatorNetFileError(f"cannot read weights {weights} ({type(error).__name__}: {error})") from None
    model = spec.build_model()
    try:
        model.load_state_dict(state)
    except (RuntimeError, TypeError, AttributeError) as error:
        raise ActuatorNetFileError(f"weights {weights} do not fit the architecture in {meta_path}: {error}") from None
    return model.eval(), spec, meta
