"""The room the ball flies through: textured walls, floor and ceiling, box clutter and the ball.

World frame: z up, the robot's base starts at the origin facing +x, the thrower stands near
x = 4 m. Clutter is kept out of the flight corridor so the ball is never hidden behind a box.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from legged_catch.eventsim.textures import TextureConfig, make_texture
from legged_catch.eventsim.validation import require_non_negative, require_positive, require_range, require_shape


@dataclass(frozen=True)
class ClutterConfig:
    """Boxes standing on the floor along the walls."""

    count: int = 12
    size_range: tuple[float, float] = (0.3, 1.2)  # m, per side
    corridor_half_width: float = 1.3  # m either side of the x axis kept free of boxes
    corridor_x_range: tuple[float, float] = (-1.0, 5.5)
    max_placement_tries: int = 2000

    def __post_init__(self) -> None:
        if not isinstance(self.count, (int, np.integer)) or self.count < 0:
            raise ValueError(f"clutter count must be a non-negative integer, got {self.count!r}")
        require_range("clutter size_range", self.size_range, minimum=1e-3)
        require_non_negative("clutter corridor_half_width", self.corridor_half_width)
        require_range("clutter corridor_x_range", self.corridor_x_range)


@dataclass(frozen=True)
class LightConfig:
    """White ambient plus one directional light (Lambert), as the paper's Phong-lit scenes."""

    ambient: float = 0.45
    diffuse: float = 0.55
    direction_to_light: tuple[float, float, float] = (-0.3, 0.2, 1.0)

    def __post_init__(self) -> None:
        require_non_negative("light ambient", self.ambient)
        require_non_negative("light diffuse", self.diffuse)
        if self.ambient + self.diffuse <= 0:
            raise ValueError("light ambient + diffuse must be > 0 (the scene would be black)")
        direction = require_shape("light direction_to_light", self.direction_to_light, (3,))
        if np.linalg.norm(direction) == 0:
            raise ValueError("light direction_to_light must not be the zero vector")


@dataclass(frozen=True)
class SceneConfig:
    """Room size, texture scale, clutter, lighting and the ball (10 cm, paper Sec. V)."""

    room_min: tuple[float, float, float] = (-3.0, -4.0, 0.0)
    room_max: tuple[float, float, float] = (7.0, 4.0, 3.0)
    texel_size: float = 0.01  # m per texel on walls, floor and boxes
    texture: TextureConfig = field(default_factory=TextureConfig)
    clutter: ClutterConfig = field(default_factory=ClutterConfig)
    light: LightConfig = field(default_factory=LightConfig)
    ball_radius: float = 0.05
    ball_texture: TextureConfig = field(default_factory=lambda: TextureConfig(size=256, feature_texels=(4.0, 16.0), patch_fraction=0.7))

    def __post_init__(self) -> None:
        low = require_shape("scene room_min", self.room_min, (3,))
        high = require_shape("scene room_max", self.room_max, (3,))
        if np.any(high - low <= 0):
            raise ValueError(f"scene room_max {self.room_max} must exceed room_min {self.room_min} on every axis")
        require_positive("scene texel_size", self.texel_size)
        require_positive("scene ball_radius", self.ball_radius)
        if self.clutter.count and not (low[1] < -self.clutter.corridor_half_width and self.clutter.corridor_half_width < high[1]):
            raise ValueError("the room is narrower than the clutter-free flight corridor; widen the room or the corridor")


@dataclass(frozen=True)
class Surface:
    """Texture placement and brightness of one face or box: albedo = mean + contrast * (tex - 0.5)."""

    offset_texels: tuple[float, float]
    albedo_mean: float
    albedo_contrast: float


class Scene:
    """A concrete room drawn from a seed: textures, box positions and per-surface looks."""

    # Room faces are indexed axis * 2 + (0 for the min side, 1 for the max side).
    FACE_NAMES = ("back wall (-x)", "front wall (+x)", "right wall (-y)", "left wall (+y)", "floor", "ceiling")

    def __init__(self, config: SceneConfig, rng: np.random.Generator):
        self.config = config
        self.room_min = np.asarray(config.room_min, dtype=float)
        self.room_max = np.asarray(config.room_max, dtype=float)
        self.texture = make_texture(rng, config.texture)
        self.ball_texture = make_texture(rng, config.ball_texture, shape=(config.ball_texture.size // 2, config.ball_texture.size))
        self.box_min, self.box_max = self._place_boxes(rng)
        surface_count = len(self.FACE_NAMES) + len(self.box_min)
        self.surfaces = [
            Surface(tuple(rng.uniform(0, config.texture.size, 2)), float(rng.uniform(0.35, 0.65)), float(rng.uniform(0.6, 1.0)))
            for _ in range(surface_count)
        ]
        self.ball_surface = Surface((0.0, 0.0), float(rng.uniform(0.3, 0.8)), float(rng.uniform(0.8, 1.2)))
        light = np.asarray(config.light.direction_to_light, dtype=float)
        self.direction_to_light = light / np.linalg.norm(light)

    def _place_boxes(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        clutter = self.config.clutter
        boxes_min, boxes_max = [], []
        for _ in range(clutter.max_placement_tries):
            if len(boxes_min) == clutter.count:
                break
            size = rng.uniform(*clutter.size_range, 3)
            size[2] = min(size[2], self.room_max[2] - self.room_min[2])
            low = np.array(
                [
                    rng.uniform(self.room_min[0], self.room_max[0] - size[0]),
                    rng.uniform(self.room_min[1], self.room_max[1] - size[1]),
                    self.room_min[2],
                ]
            )
            high = low + size
            in_corridor_x = high[0] > clutter.corridor_x_range[0] and low[0] < clutter.corridor_x_range[1]
            in_corridor_y = high[1] > -clutter.corridor_half_width and low[1] < clutter.corridor_half_width
            if in_corridor_x and in_corridor_y:
                continue
            overlaps = any(np.all(high > other_low) and np.all(low < other_high) for other_low, other_high in zip(boxes_min, boxes_max))
            if not overlaps:
                boxes_min.append(low)
                boxes_max.append(high)
        if len(boxes_min) < clutter.count:
            raise ValueError(f"could place only {len(boxes_min)} of {clutter.count} clutter boxes outside the flight corridor; use fewer or smaller boxes or a larger room")
        return np.reshape(boxes_min, (-1, 3)), np.reshape(boxes_max, (-1, 3))

    def contains(self, point: np.ndarray, margin: float = 0.0) -> bool:
        """Whether ``point`` lies inside the room, at least ``margin`` from walls, and outside every box."""
        point = np.asarray(point, dtype=float)
        inside_room = bool(np.all(point > self.room_min + margin) and np.all(point < self.room_max - margin))
        in_box = np.any(np.all(point > self.box_min - margin, axis=1) & np.all(point < self.box_max + margin, axis=1))
        return inside_room and not bool(in_box)
