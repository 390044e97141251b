"""Batched MuJoCo Warp simulation with zero-copy torch views and graph-captured stepping.

One ``Simulator`` holds one compiled model for ``num_worlds`` worlds. Physics runs as a captured
Warp graph (CUDA graph on the GPU, Warp's CPU graph on the CPU), launched on torch's current stream
so that torch code between substeps (the actuator model) is ordered with it without syncs.
Resets write the state of selected worlds through the torch views instead of calling
``mujoco_warp.reset_data``, whose masked form corrupts the shared contact buffer (upstream bug).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import mujoco_warp as mjw
import torch
import warp as wp

# Kernel compile/load timings and the init banner are noise in training logs; warnings still show.
wp.config.quiet = True
wp.config.log_level = wp.LOG_WARNING


# Buffer overflows drop contacts or constraints silently: such a world is corrupt. Reaching the solver's
# iteration limits only means a less converged step; it is counted, not treated as corruption.
SOLVER_LIMITS = int(mjw.OverflowType.ITERATIONS | mjw.OverflowType.LS_ITERATIONS)
BUFFER_OVERFLOWS = int(mjw.OverflowType.ALL) & ~SOLVER_LIMITS


@dataclass
class SimConfig:
    """Solver and buffer sizes; ``nconmax`` / ``njmax`` are per world."""

    nconmax: int = 48
    njmax: int = 200
    batched_fields: tuple[str, ...] = ("geom_friction", "body_mass")


def resolve_device(device: str) -> tuple[torch.device, "wp.context.Device"]:
    """Map "cpu" / "cuda" / "cuda:N" to matching torch and Warp devices, with a clear error."""
    if not isinstance(device, str) or not (device in ("cpu", "cuda")
                                           or (device.startswith("cuda:") and device[5:].isdigit())):
        raise ValueError(f"device must be 'cpu', 'cuda' or 'cuda:N', got {device!r}")
    if device.startswith("cuda"):
        if not torch.cuda.is_available():
            raise ValueError(f"device {device!r} requested but torch sees no CUDA GPU on this machine")
        index = 0 if device == "cuda" else int(device.split(":")[1])
        if index >= torch.cuda.device_count():
            raise ValueError(f"device {device!r} does not exist: {torch.cuda.device_count()} CUDA device(s) found")
        device = f"cuda:{index}"
    wp.init()
    return torch.device(device), wp.get_device(device)


class Simulator:
    """A compiled model, its batched data and the torch views the task reads and writes."""

    def __init__(self, mj_model: mujoco.MjModel, num_worlds: int, device: str, cfg: SimConfig | None = None):
        if num_worlds < 1:
            raise ValueError(f"num_worlds must be >= 1, got {num_worlds}")
        self.cfg = cfg or SimConfig()
        self.mj_model = mj_model
        self.num_worlds = num_worlds
        self.torch_device, self.wp_device = resolve_device(device)
        with wp.ScopedDevice(self.wp_device):
            self.model = mjw.put_model(mj_model, batch_sizes={f: num_worlds for f in self.cfg.batched_fields})
            self.model.opt.warn_overflow = 0  # overflows are read from d.overflow and counted instead
            self.data = mjw.make_data(mj_model, nworld=num_worlds, nconmax=self.cfg.nconmax, njmax=self.cfg.njmax)
        self._make_views()
        self._step_graph = self._capture(lambda: mjw.step(self.model, self.data))

    # -- views ---------------------------------------------------------------------------------
    def _make_views(self) -> None:
        d, m = self.data, self.model
        t = wp.to_torch
        self.qpos, self.qvel, self.ctrl = t(d.qpos), t(d.qvel), t(d.ctrl)
        self.qacc_warmstart = t(d.qacc_warmstart)
        self.overflow = t(d.overflow)
        self.nacon = t(d.nacon)
        self.contact_geom = t(d.contact.geom)
        self.contact_worldid = t(d.contact.worldid)
        self.contact_dist = t(d.contact.dist)
        self._fields = {name: t(getattr(m, name)) for name in self.cfg.batched_fields}

    def field(self, name: str) -> torch.Tensor:
        """Torch view of a per-world (batched) model field, e.g. ``geom_friction`` (nworld, ngeom, 3)."""
        if name not in self._fields:
            raise KeyError(f"model field {name!r} is not batched; batched: {self.cfg.batched_fields}")
        return self._fields[name]

    # -- stepping ------------------------------------------------------------------------------
    def _launch_scope(self):
        """Launch on torch's current stream so torch work before/after is ordered without syncs."""
        if self.wp_device.is_cuda:
            return wp.ScopedStream(wp.stream_from_torch(torch.cuda.current_stream(self.torch_device)))
        return wp.ScopedDevice(self.wp_device)

    def _capture(self, fn) -> "wp.Graph":
        """Warm up (compiles kernels), then record ``fn`` as a graph. CUDA cannot capture on torch's
        legacy default stream, so capture happens on a stream of its own, after a device sync."""
        with self._launch_scope():
            fn()
        if self.wp_device.is_cuda:
            torch.cuda.synchronize(self.torch_device)
            scope = wp.ScopedStream(wp.Stream(self.wp_device))
        else:
            scope = wp.ScopedDevice(self.wp_device)
        with scope:
            with wp.ScopedCapture() as capture:
                fn()
        if self.wp_device.is_cuda:
            wp.synchronize_device(self.wp_device)
        return capture.graph

    def step(self) -> None:
        """Advance every world by one physics step (model timestep)."""
        with self._launch_scope():
            wp.capture_launch(self._step_graph)

    # -- resets and health ---------------------------------------------------------------------
    def set_state(self, env_ids: torch.Tensor, qpos: torch.Tensor, qvel: torch.Tensor) -> None:
        """Overwrite the state of the worlds ``env_ids`` and clear what carries over between steps."""
        self.qpos[env_ids] = qpos
        self.qvel[env_ids] = qvel
        self.ctrl[env_ids] = 0.0
        self.qacc_warmstart[env_ids] = 0.0
        self.overflow[env_ids] = 0

    def health(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Per-world masks: buffers overflowed (constraints dropped), state not finite, solver hit its
        iteration limit since the last call. The sticky solver-limit bits are cleared here."""
        overflowed = (self.overflow & BUFFER_OVERFLOWS) != 0
        nonfinite = ~(torch.isfinite(self.qpos).all(dim=1) & torch.isfinite(self.qvel).all(dim=1))
        solver_limit = (self.overflow & SOLVER_LIMITS) != 0
        self.overflow &= BUFFER_OVERFLOWS
        return overflowed, nonfinite, solver_limit
