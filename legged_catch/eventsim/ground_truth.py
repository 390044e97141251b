"""True impact point of a throw on the robot's catching plane (paper Sec. III).

The plane passes through the base origin and is spanned by gravity and the base y axis, so its
normal n = e_y x g is horizontal and the ballistic crossing time is linear: n.(p(t) - o) = 0.
"""

from __future__ import annotations

import numpy as np

from legged_catch.eventsim.throw import BallisticThrow


def catching_plane_normals(T_world_base: np.ndarray, gravity: np.ndarray) -> np.ndarray:
    """Unit normals (N, 3) of the catching planes of base poses (N, 4, 4)."""
    normals = np.cross(T_world_base[..., :3, 1], gravity)
    return normals / np.linalg.norm(normals, axis=-1, keepdims=True)


def impact_on_plane(throw: BallisticThrow, T_world_base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each base pose (N, 4, 4): the time (s) the flight crosses that pose's catching plane and
    the crossing point in the world. NaN where the ball flies parallel to the plane."""
    poses = np.asarray(T_world_base, dtype=float).reshape(-1, 4, 4)
    normals = catching_plane_normals(poses, throw.gravity)
    closing = normals @ throw.release_velocity
    with np.errstate(divide="ignore", invalid="ignore"):
        flight = np.einsum("ij,ij->i", normals, poses[:, :3, 3] - throw.release_position) / closing
    flight = np.where(np.abs(closing) > 1e-12, flight, np.nan)
    times = throw.release_time + flight
    points = throw.release_position + throw.release_velocity * flight[:, None] + 0.5 * throw.gravity * flight[:, None] ** 2
    return times, points


def impact_point_in_base(throw: BallisticThrow, T_world_base: np.ndarray) -> np.ndarray:
    """Impact points (N, 3) expressed in each base pose's own frame (what the frontend estimates)."""
    poses = np.asarray(T_world_base, dtype=float).reshape(-1, 4, 4)
    _, points = impact_on_plane(throw, poses)
    return np.einsum("nji,nj->ni", poses[:, :3, :3], points - poses[:, :3, 3])
