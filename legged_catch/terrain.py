"""Ground for the catching task: a gently rough heightfield (the paper's "slight roughness") or flat.

Heights are drawn uniformly on a coarse grid and bilinearly refined, as legged_gym's
random-uniform terrain does, and written into the model's heightfield before it is compiled
onto the device.  Spawn origins are drawn over the inner part of the field.
"""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.ndimage import zoom

from legged_catch.config import ConfigNode


class TerrainCfg(ConfigNode):
    kind = "rough"            # "rough" | "flat"
    size = 20.0             # side of the square field, m
    horizontal_scale = 0.1  # m per sample
    coarse_scale = 0.2      # m between random control heights
    roughness = 0.03        # heights uniform in +-roughness, m
    spawn_margin = 3.0      # keep spawn origins this far from the edge, m
    seed = 0


class Terrain:
    """Heights on a square grid centred at the world origin, plus height look-ups for spawning."""

    def __init__(self, cfg: TerrainCfg):
        if cfg.kind not in ("rough", "flat"):
            raise ValueError(f"terrain kind must be 'rough' or 'flat', got {cfg.kind!r}")
        if cfg.size <= 2 * cfg.spawn_margin:
            raise ValueError(f"terrain size {cfg.size} m leaves no room inside the spawn margin {cfg.spawn_margin} m")
        self.cfg = cfg
        n = int(round(cfg.size / cfg.horizontal_scale)) + 1
        if cfg.kind == "flat" or cfg.roughness <= 0:
            self.heights = np.zeros((n, n))
        else:
            rng = np.random.default_rng(cfg.seed)
            nc = int(round(cfg.size / cfg.coarse_scale)) + 1
            coarse = rng.uniform(-cfg.roughness, cfg.roughness, size=(nc, nc))
            self.heights = zoom(coarse, n / nc, order=1)[:n, :n]

    @property
    def resolution(self) -> int:
        return self.heights.shape[0]

    def apply_to_spec(self, spec: "mujoco.MjSpec", hfield_name: str = "terrain", geom_name: str = "terrain") -> None:
        """Write the heights into the heightfield asset of an ``MjSpec`` before it is compiled."""
        lo, hi = float(self.heights.min()), float(self.heights.max())
        span = max(hi - lo, 1e-4)
        hf = spec.hfield(hfield_name)
        hf.nrow = hf.ncol = self.resolution
        hf.size = [self.cfg.size / 2, self.cfg.size / 2, span, 0.1]
        hf.userdata = ((self.heights - lo) / span).ravel().tolist()
        spec.geom(geom_name).pos = [0.0, 0.0, lo]

    def height_at(self, xy: np.ndarray) -> np.ndarray:
        """Bilinear terrain height under points ``xy`` (..., 2) in the world frame."""
        s = self.cfg.horizontal_scale
        u = (np.asarray(xy) + self.cfg.size / 2) / s
        i = np.clip(np.floor(u).astype(int), 0, self.resolution - 2)
        f = np.clip(u - i, 0.0, 1.0)
        h = self.heights
        # Heightfield rows run along y, columns along x (MuJoCo convention).
        r, c, fr, fc = i[..., 1], i[..., 0], f[..., 1], f[..., 0]
        return ((1 - fr) * (1 - fc) * h[r, c] + (1 - fr) * fc * h[r, c + 1]
                + fr * (1 - fc) * h[r + 1, c] + fr * fc * h[r + 1, c + 1])

    def sample_origins(self, num: int, rng: np.random.Generator) -> np.ndarray:
        """Spawn points (num, 3): uniform over the inner field, z on the ground."""
        half = self.cfg.size / 2 - self.cfg.spawn_margin
        xy = rng.uniform(-half, half, size=(num, 2))
        return np.concatenate([xy, self.height_at(xy)[:, None]], axis=1)
