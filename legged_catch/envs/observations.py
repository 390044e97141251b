"""Observation terms by name, and the observation layout as data.

Each term is a small function of the task returning (num_envs, size). A group ("policy",
"critic") is a list of term names; its layout (names, sizes, scales, noise) is data that the ONNX
metadata and the onboard runner read back, so no code hard-codes observation indices.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Callable

import torch

from legged_catch.named import Registry

if TYPE_CHECKING:
    from legged_catch.envs.legged_robot import LeggedRobot

ObsFn = Callable[["LeggedRobot"], torch.Tensor]
OBSERVATIONS: Registry[ObsFn] = Registry("observation term")
observation = OBSERVATIONS.register


@dataclass(frozen=True)
class ObsTerm:
    """One slice of an observation vector: value = clip((range_clip(term) + U(-noise, noise)) * scale).

    ``offset`` names the reference the term function already subtracts (e.g. dof_pos is q minus the
    nominal joint positions), so that the robot side can rebuild the same value from raw readings.
    ``clip`` bounds the raw value first: a term may be unbounded by nature (the time to an impact is
    infinite while no ball flies) and the policy sees the bound instead; the runner applies the same.
    """

    name: str
    size: int
    scale: float
    noise: float           # half-width of uniform noise, in raw units (legged_gym convention)
    offset: str | None = None  # name of a reference subtracted first (e.g. "default_joint_pos")
    clip: tuple[float, float] | None = None  # raw-unit range, applied before noise and scale


class ObservationGroup:
    """Concatenates named terms; adds uniform noise when ``noisy`` (drawn from the env's own generator,
    so that a seeded run repeats whatever else uses torch's global one)."""

    def __init__(self, terms: list[ObsTerm], noisy: bool, clip: float):
        OBSERVATIONS.require(t.name for t in terms)
        self.terms, self.noisy, self.clip = terms, noisy, clip
        self.size = sum(t.size for t in terms)

    def compute(self, env: "LeggedRobot") -> torch.Tensor:
        parts = []
        for term in self.terms:
            raw = OBSERVATIONS[term.name](env)
            if raw.shape[1] != term.size:
                raise RuntimeError(f"observation {term.name!r} has size {raw.shape[1]}, layout says {term.size}")
            if term.clip is not None:
                raw = raw.clamp(*term.clip)
            if self.noisy and term.noise > 0:
                u = torch.rand(raw.shape, device=raw.device, dtype=raw.dtype, generator=env.gen)
                raw = raw + (2.0 * u - 1.0) * term.noise
            parts.append(raw * term.scale)
        return torch.cat(parts, dim=1).clamp(-self.clip, self.clip)

    def layout(self) -> list[dict]:
        """The terms as plain data; ``clip`` only where a term has one, so older layouts read the same."""
        rows = [asdict(t) for t in self.terms]
        for row in rows:
            if row["clip"] is None:
                del row["clip"]
            else:
                row["clip"] = list(row["clip"])
        return rows


# -- terms shared by legged tasks -------------------------------------------------------------
@observation("projected_gravity")
def projected_gravity(env: "LeggedRobot") -> torch.Tensor:
    return env.projected_gravity


@observation("base_lin_vel")
def base_lin_vel(env: "LeggedRobot") -> torch.Tensor:
    return env.base_lin_vel


@observation("base_ang_vel")
def base_ang_vel(env: "LeggedRobot") -> torch.Tensor:
    return env.base_ang_vel


@observation("dof_pos")
def dof_pos(env: "LeggedRobot") -> torch.Tensor:
    return env.dof_pos - env.default_dof_pos


@observation("dof_vel")
def dof_vel(env: "LeggedRobot") -> torch.Tensor:
    return env.dof_vel


@observation("actions")
def actions(env: "LeggedRobot") -> torch.Tensor:
    return env.actions


@observation("friction")
def friction(env: "LeggedRobot") -> torch.Tensor:
    return env.domain.friction[:, None]


@observation("added_mass")
def added_mass(env: "LeggedRobot") -> torch.Tensor:
    return env.domain.added_mass[:, None]


@observation("foot_contacts")
def foot_contacts(env: "LeggedRobot") -> torch.Tensor:
    return env.foot_contacts.float()
