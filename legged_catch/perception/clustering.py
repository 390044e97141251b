"""Object boxes: DBSCAN over the connected components of the moving mask with the paper's cost.

Clustering components instead of pixels (as the paper's public code does) keeps DBSCAN tiny:
a few dozen blobs rather than thousands of pixels. Two blobs are similar when
``w_p * gap + w_v * |flow_a - flow_b| + w_rho * |rho_a - rho_b|`` is small, where ``gap`` is
the distance between their bounding rectangles in pixels. Each cluster is circumscribed by
its minimum-area rotated rectangle.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from sklearn.cluster import DBSCAN


@dataclass(frozen=True)
class ClusteringConfig:
    """Cost weights and DBSCAN parameters (reference values from the paper's public code)."""

    weight_position: float = 0.2
    weight_flow: float = 0.2
    weight_rho: float = 0.8
    eps: float = 16.0
    min_samples: int = 1
    max_components: int = 64  # keep the largest blobs only, bounding the pairwise cost


@dataclass(frozen=True)
class ObjectBox:
    """A clustered moving object in the rectified image."""

    center: tuple[float, float]
    size: tuple[float, float]  # rotated-rect side lengths (px)
    angle_deg: float
    pixel_count: int
    flow: tuple[float, float]  # mean flow (px per frame)
    rho: float  # mean smoothed rho
    bounds: tuple[int, int, int, int]  # axis-aligned x0, y0, x1, y1 (end exclusive)

    @property
    def long_side(self) -> float:
        return max(self.size)

    @property
    def short_side(self) -> float:
        return min(self.size)


def rect_gaps(rects: np.ndarray) -> np.ndarray:
    """Pairwise Euclidean gap (px) between axis-aligned rects (x0, y0, x1, y1); 0 when they touch."""
    x0, y0, x1, y1 = (rects[:, k] for k in range(4))
    dx = np.maximum(0.0, np.maximum(x0[:, None], x0[None, :]) - np.minimum(x1[:, None], x1[None, :]))
    dy = np.maximum(0.0, np.maximum(y0[:, None], y0[None, :]) - np.minimum(y1[:, None], y1[None, :]))
    return np.hypot(dx, dy)


def cluster_cost(rects: np.ndarray, flows: np.ndarray, rhos: np.ndarray, config: ClusteringConfig) -> np.ndarray:
    """The paper's dissimilarity between every pair of components."""
    flow_diff = np.linalg.norm(flows[:, None, :] - flows[None, :, :], axis=-1)
    rho_diff = np.abs(rhos[:, None] - rhos[None, :])
    return config.weight_position * rect_gaps(rects) + config.weight_flow * flow_diff + config.weight_rho * rho_diff


def detect_objects(
    mask: np.ndarray, rho: np.ndarray, flow_u: np.ndarray, flow_v: np.ndarray, config: ClusteringConfig
) -> list[ObjectBox]:
    """Cluster the blobs of ``mask`` and return their boxes, largest rotated rect first."""
    n_labels, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if n_labels <= 1:
        return []
    ys, xs = np.nonzero(mask)
    pixel_labels = labels[ys, xs]
    areas = stats[1:, cv2.CC_STAT_AREA]
    keep = np.argsort(areas)[::-1][: config.max_components] + 1  # label ids, background is 0
    counts = np.bincount(pixel_labels, minlength=n_labels).astype(float)

    def mean_of(image: np.ndarray) -> np.ndarray:
        return np.bincount(pixel_labels, weights=image[ys, xs], minlength=n_labels) / np.maximum(counts, 1)

    flows = np.column_stack([mean_of(flow_u), mean_of(flow_v)])[keep]
    rhos = mean_of(rho)[keep]
    left, top = stats[keep, cv2.CC_STAT_LEFT], stats[keep, cv2.CC_STAT_TOP]
    rects = np.column_stack([left, top, left + stats[keep, cv2.CC_STAT_WIDTH], top + stats[keep, cv2.CC_STAT_HEIGHT]]).astype(float)
    cost = cluster_cost(rects, flows, rhos, config)
    cluster_of = DBSCAN(eps=config.eps, min_samples=config.min_samples, metric="precomputed").fit_predict(cost)
    label_to_cluster = np.full(n_labels, -1)
    label_to_cluster[keep] = cluster_of
    pixel_cluster = label_to_cluster[pixel_labels]
    boxes = []
    for cluster in np.unique(cluster_of[cluster_of >= 0]):
        members = cluster_of == cluster
        in_cluster = pixel_cluster == cluster
        points = np.column_stack([xs[in_cluster], ys[in_cluster]]).astype(np.float32)
        (cu, cv), (w, h), angle = cv2.minAreaRect(points)
        weights = counts[keep][members]
        boxes.append(ObjectBox(
            center=(float(cu), float(cv)),
            size=(float(w) + 1.0, float(h) + 1.0),  # pixel centres -> pixel extents
            angle_deg=float(angle),
            pixel_count=int(in_cluster.sum()),
            flow=tuple(float(f) for f in np.average(flows[members], axis=0, weights=weights)),
            rho=float(np.average(rhos[members], weights=weights)),
            bounds=(int(rects[members, 0].min()), int(rects[members, 1].min()), int(rects[members, 2].max()), int(rects[members, 3].max())),
        ))
    return sorted(boxes, key=lambda b: b.size[0] * b.size[1], reverse=True)
