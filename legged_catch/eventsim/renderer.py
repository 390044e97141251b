"""Vectorised numpy ray caster for the room scene: one ray per pixel centre, through the lens model.

Works on pixel rectangles so the simulator can re-render only the ball's neighbourhood at a
high rate; boxes and the ball are culled to the pixels their projection can cover. Arrays are
kept as one contiguous float32 plane per axis, which is what makes a full frame cheap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from legged_catch.eventsim.camera import PixelRays
from legged_catch.eventsim.scene import Scene
from legged_catch.eventsim.textures import TexturePyramid, sample_texture

PixelRect = tuple[int, int, int, int]  # (u0, v0, u1, v1), end exclusive
_NEAR = 1e-3  # m; corners closer than this to the image plane disable culling


@dataclass
class BallState:
    """Where the ball is and how it is turned (for its texture) at one instant."""

    center_world: np.ndarray
    rotation_world_ball: np.ndarray


@dataclass
class RenderedRect:
    """Linear intensity and depth (camera z, m) of a pixel rectangle."""

    rect: PixelRect
    intensity: np.ndarray
    depth: np.ndarray


@dataclass
class _Hits:
    """Nearest flat-face hit per pixel: ray distance, face code (axis * 2 + direction positive), surface id."""

    distance: np.ndarray
    face: np.ndarray
    surface: np.ndarray


class Renderer:
    """Renders the scene's intensity image as seen by the camera at a given pose."""

    def __init__(self, scene: Scene, rays: PixelRays):
        self.scene = scene
        self.rays = rays
        self.full_rect: PixelRect = (0, 0, rays.config.width, rays.config.height)
        self._pyramid = TexturePyramid(scene.texture)
        # Side of one pixel's footprint, in texels, per metre of distance on a face seen head-on.
        self._texels_per_pixel_per_metre = np.float32(1.0 / (min(rays.config.fx, rays.config.fy) * scene.config.texel_size))
        surfaces = scene.surfaces
        self._offset_u = np.array([s.offset_texels[0] for s in surfaces], dtype=np.float32)
        self._offset_v = np.array([s.offset_texels[1] for s in surfaces], dtype=np.float32)
        self._albedo_mean = np.array([s.albedo_mean for s in surfaces], dtype=np.float32)
        self._albedo_contrast = np.array([s.albedo_contrast for s in surfaces], dtype=np.float32)
        light = scene.config.light
        # A face seen by a ray moving along +axis faces -axis (and vice versa): Lambert term per face code.
        cosines = [max(-sign * scene.direction_to_light[axis], 0.0) for axis in range(3) for sign in (-1.0, 1.0)]
        self._face_shade = (light.ambient + light.diffuse * np.array(cosines)).astype(np.float32)

    def projected_rect(self, corners_world: np.ndarray, R_world_camera: np.ndarray, camera_position: np.ndarray, within: PixelRect) -> PixelRect | None:
        """Sub-rectangle of ``within`` that a convex object with these corners can cover (None: none)."""
        corners_camera = (np.asarray(corners_world) - camera_position) @ R_world_camera
        depth = corners_camera[:, 2]
        if np.all(depth <= _NEAR):
            return None
        if np.any(depth <= _NEAR):
            return within
        x = corners_camera[:, 0] / depth
        y = corners_camera[:, 1] / depth
        covering = self.rays.rect_covering((x.min(), x.max()), (y.min(), y.max()))
        if covering is None:
            return None
        return intersect_rects(covering, within)

    def ball_rect(self, center_world: np.ndarray, T_world_camera: np.ndarray, within: PixelRect | None = None) -> PixelRect | None:
        """Pixels the ball can cover (None when it is out of view)."""
        within = within or self.full_rect
        R, origin = T_world_camera[:3, :3], T_world_camera[:3, 3]
        radius = self.scene.config.ball_radius
        if not self.rays.may_see_sphere((np.asarray(center_world) - origin) @ R, radius):
            return None
        corners = np.asarray(center_world) + radius * _UNIT_CUBE
        return self.projected_rect(corners, R, origin, within)

    def render(self, T_world_camera: np.ndarray, ball: BallState | None, rect: PixelRect | None = None) -> RenderedRect:
        """Intensity (linear, about [0, 1]) and depth of ``rect`` (default: the full image)."""
        rect = rect or self.full_rect
        u0, v0, u1, v1 = rect
        R = np.asarray(T_world_camera[:3, :3], dtype=np.float32)
        origin = np.asarray(T_world_camera[:3, 3], dtype=np.float32)
        rays_camera = self.rays.directions[:, v0:v1, u0:u1]
        directions = [R[axis, 0] * rays_camera[0] + R[axis, 1] * rays_camera[1] + R[axis, 2] * rays_camera[2] for axis in range(3)]
        with np.errstate(divide="ignore"):
            inverse = [np.float32(1.0) / component for component in directions]
        hits = self._hit_room(origin, directions, inverse)
        self._hit_boxes(rect, R, origin, directions, inverse, hits)
        intensity = self._shade_faces(origin, directions, hits)
        if ball is not None:
            self._draw_ball(rect, T_world_camera, directions, ball, hits.distance, intensity)
        return RenderedRect(rect, intensity, hits.distance * rays_camera[2])

    def _hit_room(self, origin, directions, inverse) -> _Hits:
        """Where every ray leaves the room box (rays along an axis, d = 0, never exit through it)."""
        exits = [
            (np.where(directions[axis] >= 0, np.float32(self.scene.room_max[axis]), np.float32(self.scene.room_min[axis])) - origin[axis]) * inverse[axis]
            for axis in range(3)
        ]
        distance = np.minimum(np.minimum(exits[0], exits[1]), exits[2])
        axis = np.where(exits[0] == distance, 0, np.where(exits[1] == distance, 1, 2)).astype(np.int8)
        along_axis = np.where(axis == 0, directions[0], np.where(axis == 1, directions[1], directions[2]))
        face = axis * 2 + (along_axis > 0)
        return _Hits(distance, face, face.astype(np.int16))

    def _hit_boxes(self, rect, R, origin, directions, inverse, hits: _Hits) -> None:
        """Replace the hit by the nearest box face where a box is closer (slab test, culled per box)."""
        first_box_surface = len(Scene.FACE_NAMES)
        for index, (low, high) in enumerate(zip(self.scene.box_min, self.scene.box_max)):
            corners = np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])])
            sub = self.projected_rect(corners, R, origin, rect)
            if sub is None:
                continue
            view = _view(sub, rect)
            with np.errstate(invalid="ignore"):
                entries, leaves = [], []
                for axis in range(3):
                    to_low = (np.float32(low[axis]) - origin[axis]) * inverse[axis][view]
                    to_high = (np.float32(high[axis]) - origin[axis]) * inverse[axis][view]
                    entries.append(np.fmin(to_low, to_high))
                    leaves.append(np.fmax(to_low, to_high))
            near = np.fmax(np.fmax(entries[0], entries[1]), entries[2])
            far = np.fmin(np.fmin(leaves[0], leaves[1]), leaves[2])
            hit = (near <= far) & (near > 0) & (near < hits.distance[view])
            if not hit.any():
                continue
            axis = np.where(entries[0] == near, 0, np.where(entries[1] == near, 1, 2))[hit]
            along_axis = np.choose(axis, [directions[0][view][hit], directions[1][view][hit], directions[2][view][hit]])
            hits.distance[view][hit] = near[hit]
            hits.face[view][hit] = axis * 2 + (along_axis > 0)
            hits.surface[view][hit] = first_box_surface + index

    def _shade_faces(self, origin, directions, hits: _Hits) -> np.ndarray:
        """Textured albedo times Lambert shading for the flat faces (room and boxes)."""
        points = [origin[axis] + directions[axis] * hits.distance for axis in range(3)]
        axis = hits.face >> 1
        # Texture coordinates are the two world axes spanning the face.
        u = np.where(axis == 0, points[1], points[0])
        v = np.where(axis == 2, points[1], points[2])
        texel = np.float32(1.0 / self.scene.config.texel_size)
        surface = hits.surface
        # A face tilted away by angle a stretches the footprint by 1/cos(a) along one direction.
        facing = np.abs(np.where(axis == 0, directions[0], np.where(axis == 1, directions[1], directions[2])))
        footprint = hits.distance * self._texels_per_pixel_per_metre / np.sqrt(np.maximum(facing, np.float32(1e-3)))
        albedo = self._pyramid.sample(u * texel + self._offset_u[surface], v * texel + self._offset_v[surface], footprint)
        albedo = self._albedo_mean[surface] + self._albedo_contrast[surface] * (albedo - np.float32(0.5))
        return np.clip(albedo, 0, 1) * self._face_shade[hits.face]

    def _draw_ball(self, rect, T_world_camera, directions, ball: BallState, distance, intensity) -> None:
        """Overwrite the pixels whose nearest hit is the textured, shaded ball."""
        sub = self.ball_rect(ball.center_world, T_world_camera, rect)
        if sub is None:
            return
        view = _view(sub, rect)
        radius = np.float32(self.scene.config.ball_radius)
        to_origin = (T_world_camera[:3, 3] - np.asarray(ball.center_world)).astype(np.float32)
        d = [component[view] for component in directions]
        half_b = d[0] * to_origin[0] + d[1] * to_origin[1] + d[2] * to_origin[2]
        discriminant = half_b**2 - (to_origin @ to_origin - radius**2)
        root = np.sqrt(np.maximum(discriminant, 0))
        along = np.where(-half_b - root > 0, -half_b - root, -half_b + root)
        hit = (discriminant >= 0) & (along > 0) & (along < distance[view])
        if not hit.any():
            return
        normals = (to_origin + np.stack([component[hit] for component in d], axis=1) * along[hit, None]) / radius
        body = normals @ np.asarray(ball.rotation_world_ball, dtype=np.float32)
        height, width = self.scene.ball_texture.shape
        u = (np.arctan2(body[:, 1], body[:, 0]) / (2 * np.pi) + 0.5) * width
        v = (np.arcsin(np.clip(body[:, 2], -1, 1)) / np.pi + 0.5) * (height - 1)
        albedo = sample_texture(self.scene.ball_texture, u, v)
        surface = self.scene.ball_surface
        albedo = np.clip(surface.albedo_mean + surface.albedo_contrast * (albedo - 0.5), 0, 1)
        light = self.scene.config.light
        cosine = np.maximum(normals @ self.scene.direction_to_light.astype(np.float32), 0)
        intensity[view][hit] = albedo * (light.ambient + light.diffuse * cosine)
        distance[view][hit] = along[hit]


_UNIT_CUBE = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)


def intersect_rects(a: PixelRect, b: PixelRect) -> PixelRect | None:
    """Overlap of two pixel rectangles, None when they do not overlap."""
    u0, v0 = max(a[0], b[0]), max(a[1], b[1])
    u1, v1 = min(a[2], b[2]), min(a[3], b[3])
    return (u0, v0, u1, v1) if u0 < u1 and v0 < v1 else None


def _view(sub: PixelRect, rect: PixelRect) -> tuple[slice, slice]:
    """Index of ``sub`` inside arrays that cover ``rect``."""
    return slice(sub[1] - rect[1], sub[3] - rect[1]), slice(sub[0] - rect[0], sub[2] - rect[0])
