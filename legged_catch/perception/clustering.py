"""Object boxes: DBSCAN over the connected components of the moving mask with the paper's cost.

Clustering components instead of pixels (as the paper's public code does) keeps DBSCAN tiny:
a few dozen blobs rather than thousands of pixels. Two blobs are similar when
``w_p * gap + w_v * |flow_a - flow_b| + w_rho * |rho_a - rho_b|`` is small, where ``gap`` is
the distance between their bounding rectangles in pixels. Each cluster is circumscribed by
its minimum-area rotated rectangle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import cv2
import numba
import numpy as np
import sklearn
from sklearn.cluster import DBSCAN

from legged_catch.perception.segmentation import Foreground


@dataclass(frozen=True)
class ClusteringConfig:
    """Cost weights and DBSCAN parameters (reference values from the paper's public code)."""

    weight_position: float = 0.2
    weight_flow: float = 0.2
    weight_rho: float = 0.8
    eps: float = 16.0
    min_samples: int = 1
    max_components: int = 64  # keep the largest blobs only, bounding the pairwise cost

    def scaled(self, pixels_per_pixel: float) -> "ClusteringConfig":
        """The cost for a camera with ``pixels_per_pixel`` of its pixels per one of these: gaps and
        flows (pixels) weigh less by that factor, so that eps means the same angles."""
        return replace(self, weight_position=self.weight_position / pixels_per_pixel, weight_flow=self.weight_flow / pixels_per_pixel)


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
    pixels: np.ndarray = field(repr=False, compare=False)  # (N, 2) float32 x, y of the cluster's pixels
    # (H, 2) float32 vertices of the pixels' convex hull: the rotated rect, the bounds and the
    # size (depth.py) are the hull's, which is a tenth of the pixels.
    hull: np.ndarray = field(repr=False, compare=False)

    def transformed(self, homography: np.ndarray) -> "ObjectBox":
        """This box in another image of the same rays (3x3 homography of pixels, e.g. an anchor
        frame's image into the current camera's): pixels, hull, centre and flow mapped, the
        rotated rect and the bounds taken again (a homography keeps convex hulls)."""
        pixels = cv2.perspectiveTransform(self.pixels.reshape(-1, 1, 2), homography).reshape(-1, 2)
        hull = cv2.perspectiveTransform(self.hull.reshape(-1, 1, 2), homography).reshape(-1, 2)
        start = np.array([self.center, (self.center[0] + self.flow[0], self.center[1] + self.flow[1])], dtype=np.float64)
        center, moved = cv2.perspectiveTransform(start.reshape(-1, 1, 2), homography).reshape(-1, 2)
        (_, _), (w, h), angle = cv2.minAreaRect(hull)
        x0, y0, width, height = cv2.boundingRect(hull)  # floor of the least, floor of the largest + 1 (float points)
        # The constructor, not dataclasses.replace: replace's field introspection cost about 10 us a box.
        return ObjectBox(
            center=(float(center[0]), float(center[1])), size=(float(w) + 1.0, float(h) + 1.0), angle_deg=float(angle),
            pixel_count=self.pixel_count, flow=(float(moved[0] - center[0]), float(moved[1] - center[1])), rho=self.rho,
            bounds=(x0, y0, x0 + width, y0 + height), pixels=pixels, hull=hull,
        )

    @property
    def long_side(self) -> float:
        return max(self.size)

    @property
    def short_side(self) -> float:
        return min(self.size)


def rect_gaps(rects: np.ndarray) -> np.ndarray:
    """Pairwise Euclidean gap (px) between axis-aligned rects (x0, y0, x1, y1); 0 when they touch."""
    return _rect_gaps(np.ascontiguousarray(rects, dtype=np.float64))


def cluster_cost(rects: np.ndarray, flows: np.ndarray, rhos: np.ndarray, config: ClusteringConfig) -> np.ndarray:
    """The paper's dissimilarity between every pair of components."""
    return _cluster_cost(np.ascontiguousarray(rects, dtype=np.float64), np.ascontiguousarray(flows, dtype=np.float64),
                         np.ascontiguousarray(rhos, dtype=np.float64), config.weight_position, config.weight_flow, config.weight_rho)


# Compiled (or loaded from numba's cache) at import, in numpy's order of operations (the same costs
# bit for bit): with a few dozen components the broadcast numpy version was about 15 calls (0.03 ms).
@numba.njit("f8[:, ::1](f8[:, ::1])", cache=True, nogil=True)
def _rect_gaps(rects: np.ndarray) -> np.ndarray:
    k = rects.shape[0]
    gaps = np.empty((k, k))
    for a in range(k):
        for b in range(k):
            dx = max(0.0, max(rects[a, 0], rects[b, 0]) - min(rects[a, 2], rects[b, 2]))
            dy = max(0.0, max(rects[a, 1], rects[b, 1]) - min(rects[a, 3], rects[b, 3]))
            gaps[a, b] = math.hypot(dx, dy)
    return gaps


@numba.njit("f8[:, ::1](f8[:, ::1], f8[:, ::1], f8[::1], f8, f8, f8)", cache=True, nogil=True)
def _cluster_cost(rects: np.ndarray, flows: np.ndarray, rhos: np.ndarray, weight_position: float, weight_flow: float, weight_rho: float) -> np.ndarray:
    cost = _rect_gaps(rects)
    for a in range(cost.shape[0]):
        for b in range(cost.shape[1]):
            du, dv = flows[a, 0] - flows[b, 0], flows[a, 1] - flows[b, 1]
            cost[a, b] = weight_position * cost[a, b] + weight_flow * math.sqrt(du * du + dv * dv) + weight_rho * abs(rhos[a] - rhos[b])
    return cost


_FIRST_BLOB = np.array([1], np.int64)


@dataclass(frozen=True)
class Components:
    """The connected blobs of a mask (largest ``max_components`` only) and their pixels."""

    rects: np.ndarray  # (K, 4) x0, y0, x1, y1 (end exclusive), image coordinates
    flows: np.ndarray  # (K, 2) mean flow
    rhos: np.ndarray  # (K,) mean rho
    sizes: np.ndarray  # (K,) pixel counts
    pixel_xy: np.ndarray  # (P, 2) float32 image coordinates of the kept pixels
    pixel_component: np.ndarray  # (P,) index into the K components


def find_components(foreground: Foreground, flow_u: np.ndarray, flow_v: np.ndarray, max_components: int) -> Components | None:
    """The foreground's blobs (:attr:`Foreground.blobs`), the largest ``max_components``, with
    their mean flow and rho; ``flow_u``, ``flow_v`` cover the foreground's box. Coordinates are
    the image's. None when empty."""
    n_labels, labels, stats = foreground.blobs
    if n_labels <= 1:
        return None
    # background is label 0; one blob (the ball alone, most updates) needs no sort
    keep = _FIRST_BLOB if n_labels == 2 and max_components >= 1 else np.argsort(stats[1:, cv2.CC_STAT_AREA])[::-1][:max_components] + 1
    flow_u, flow_v, rho = (np.asarray(a, dtype=np.float32) for a in (flow_u, flow_v, foreground.rho))
    if not flow_u.shape == flow_v.shape == rho.shape == labels.shape:
        raise ValueError(f"flow and rho must cover the foreground's mask {labels.shape}, got {flow_u.shape}, {flow_v.shape}, {rho.shape}")
    x0, y0 = foreground.origin  # the mask's box in the image
    return Components(*_gather_components(labels, stats, keep, flow_u, flow_v, rho, x0, y0))


# Compiled (or loaded from numba's cache) at import: in numpy this was about 20 calls (nonzero
# pixels, label lookups, one bincount per mean, the rects stacked), more than the pixels' work.
@numba.njit("Tuple((f8[:, ::1], f8[:, ::1], f8[::1], f8[::1], f4[:, ::1], i8[::1]))(i4[:, :], i4[:, :], i8[:], f4[:, :], f4[:, :], f4[:, :], i8, i8)",
            cache=True, nogil=True)
def _gather_components(labels: np.ndarray, stats: np.ndarray, keep: np.ndarray, flow_u: np.ndarray, flow_v: np.ndarray, rho: np.ndarray,
                       x0: int, y0: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The fields of :class:`Components` for the labels ``keep`` (in that order; ``stats`` as
    OpenCV's labelling gives them) from one raster pass over the labels: each kept pixel's image
    coordinates (offset by x0, y0) and component, per component its rect, its pixel count and
    its mean flow u, v and rho (float64 sums added in raster order, as np.bincount adds them)."""
    k = keep.size
    label_to_component = np.full(stats.shape[0], -1, np.int64)
    rects, n_pixels = np.empty((k, 4)), 0
    for component in range(k):
        label = keep[component]
        label_to_component[label] = component
        left, top = stats[label, 0] + x0, stats[label, 1] + y0
        rects[component, 0], rects[component, 1] = left, top
        rects[component, 2], rects[component, 3] = left + stats[label, 2], top + stats[label, 3]
        n_pixels += stats[label, 4]
    sums = np.zeros((k, 4))
    pixel_xy, pixel_component = np.empty((n_pixels, 2), np.float32), np.empty(n_pixels, np.int64)
    written = 0
    for r in range(labels.shape[0]):
        for c in range(labels.shape[1]):
            component = label_to_component[labels[r, c]] if labels[r, c] > 0 else -1
            if component < 0:
                continue
            sums[component, 0] += 1.0
            sums[component, 1] += flow_u[r, c]
            sums[component, 2] += flow_v[r, c]
            sums[component, 3] += rho[r, c]
            pixel_xy[written, 0], pixel_xy[written, 1] = c + x0, r + y0
            pixel_component[written] = component
            written += 1
    sizes, flows, rhos = sums[:, 0].copy(), np.empty((k, 2)), np.empty(k)
    for component in range(k):
        flows[component, 0], flows[component, 1] = sums[component, 1] / sizes[component], sums[component, 2] / sizes[component]
        rhos[component] = sums[component, 3] / sizes[component]
    return rects, flows, rhos, sizes, pixel_xy, pixel_component


def cluster_components(components: Components, config: ClusteringConfig) -> np.ndarray:
    """DBSCAN label (-1 = noise) of each component under the paper's cost."""
    if components.sizes.size == 1:  # the common case of the ball alone: DBSCAN's answer is known
        return np.array([0 if config.min_samples <= 1 else -1])
    cost = cluster_cost(components.rects, components.flows, components.rhos, config)
    if config.min_samples <= 1:
        # Every component is then a core point, so DBSCAN's clusters are the connected
        # components of the eps-graph (same labels, in the same order), at a tenth of the cost.
        return graph_components(cost <= config.eps)
    # Inputs are validated already; sklearn's per-call checks would cost more than DBSCAN itself.
    with sklearn.config_context(assume_finite=True, skip_parameter_validation=True):
        return DBSCAN(eps=config.eps, min_samples=config.min_samples, metric="precomputed").fit_predict(cost)


@numba.njit("i8[::1](b1[:, :])", cache=True, nogil=True)
def graph_components(adjacent: np.ndarray) -> np.ndarray:
    """Connected-component label of each node of the symmetric (K, K) boolean ``adjacent``,
    numbered in the order of each component's first node (as DBSCAN and scipy number them).
    A compiled search over a few dozen nodes: scipy's connected_components spent about 0.1 ms
    per call on checks and conversions, and the search in Python a microsecond per node."""
    k = adjacent.shape[0]
    labels, frontier = np.full(k, -1, np.int64), np.empty(k, np.int64)  # each node enters the frontier once
    count = 0
    for start in range(k):
        if labels[start] >= 0:
            continue
        labels[start], frontier[0], size = count, start, 1
        while size:
            size -= 1
            node = frontier[size]
            for other in range(k):
                if adjacent[node, other] and labels[other] < 0:
                    labels[other] = count
                    frontier[size] = other
                    size += 1
        count += 1
    return labels


@numba.njit("f4[:, ::1](f4[:, ::1])", cache=True, nogil=True)
def row_ends(points: np.ndarray) -> np.ndarray:
    """The first and the last of each row's points (N, 2) x, y given in raster order: their
    convex hull is that of all the points, and OpenCV's hull of them is the same, vertex for
    vertex (it drops points inside and on the edges: tested), at a tenth of the points (the
    hull of a blob's every pixel cost 0.03 ms)."""
    n = points.shape[0]
    keep = np.zeros(n, np.bool_)
    for i in range(n):
        keep[i] = i == 0 or i == n - 1 or points[i, 1] != points[i - 1, 1] or points[i, 1] != points[i + 1, 1]
    return points[keep]


def _box(components: Components, members: np.ndarray, every_component: bool) -> ObjectBox:
    """Rotated rect and mean motion of the components flagged in ``members`` (all of them if ``every_component``)."""
    # All components in one cluster (the ball alone, most updates): no boolean gather of every pixel.
    points = components.pixel_xy if every_component else components.pixel_xy[members[components.pixel_component]]
    hull = cv2.convexHull(row_ends(points)).reshape(-1, 2)
    (cu, cv), (w, h), angle = cv2.minAreaRect(hull)  # the points' rect: it is found on their hull
    flow_u, flow_v, rho, x0, y0, x1, y1 = _cluster_summary(components.sizes, components.flows, components.rhos, components.rects, members)
    return ObjectBox(
        center=(float(cu), float(cv)),
        size=(float(w) + 1.0, float(h) + 1.0),  # pixel centres -> pixel extents
        angle_deg=float(angle),
        pixel_count=int(points.shape[0]),
        flow=(flow_u, flow_v),
        rho=rho,
        bounds=(x0, y0, x1, y1),
        pixels=points,
        hull=hull,
    )


@numba.njit(cache=True, nogil=True)
def _pairwise_block(values: np.ndarray, start: int, n: int) -> float:
    """numpy's pairwise sum of values[start:start + n] for n <= 128: in order below 8, else eight
    partial sums combined as a tree, then the rest in order."""
    if n < 8:
        total = -0.0
        for i in range(n):
            total += values[start + i]
        return total
    partial = values[start : start + 8].copy()
    i = 8
    while i < n - n % 8:
        for j in range(8):
            partial[j] += values[start + i + j]
        i += 8
    total = ((partial[0] + partial[1]) + (partial[2] + partial[3])) + ((partial[4] + partial[5]) + (partial[6] + partial[7]))
    for j in range(i, n):
        total += values[start + j]
    return total


@numba.njit(cache=True, nogil=True)
def _numpy_sum(values: np.ndarray) -> float:
    """``np.sum`` of the 1-D float64 ``values``, bit for bit (tested): blocks of up to 128 by
    :func:`_pairwise_block`, longer runs halved at a multiple of 8 and the halves added. The
    halving runs on an explicit stack (numba cannot cache a recursive function)."""
    n = values.size
    if n <= 128:
        return _pairwise_block(values, 0, n)
    starts, counts, stage = np.empty(64, np.int64), np.empty(64, np.int64), np.zeros(64, np.int64)
    sums, n_sums, depth = np.empty(64), 0, 0
    starts[0], counts[0] = 0, n
    while depth >= 0:
        start, count = starts[depth], counts[depth]
        if count <= 128:
            sums[n_sums] = _pairwise_block(values, start, count)
            n_sums += 1
            depth -= 1
            continue
        half = count // 2
        half -= half % 8
        if stage[depth] == 2:  # both halves summed
            n_sums -= 1
            sums[n_sums - 1] = sums[n_sums - 1] + sums[n_sums]
            depth -= 1
            continue
        offset = 0 if stage[depth] == 0 else half
        stage[depth] += 1
        depth += 1
        starts[depth], counts[depth], stage[depth] = start + offset, half if offset == 0 else count - half, 0
    return sums[0]


# Compiled (or loaded from numba's cache) at import: the size-weighted means and the bounds of a
# cluster were about ten small-array calls per box in numpy (0.03-0.05 ms), here in numpy's order of
# operations (np.average's weighted sum: the components' rows added in turn; np.sum's pairwise sum).
@numba.njit("Tuple((f8, f8, f8, i8, i8, i8, i8))(f8[::1], f8[:, ::1], f8[::1], f8[:, ::1], b1[::1])", cache=True, nogil=True)
def _cluster_summary(sizes: np.ndarray, flows: np.ndarray, rhos: np.ndarray, rects: np.ndarray, members: np.ndarray) -> tuple[float, float, float, int, int, int, int]:
    """The mean flow (u, v) and rho weighted by size, and the bounds (x0, y0, x1, y1) of the
    components flagged in ``members`` (at least one)."""
    index = np.flatnonzero(members)
    weights, weighted_rho = sizes[index], rhos[index] * sizes[index]
    total = _numpy_sum(weights)
    flow_u, flow_v = flows[index[0], 0] * weights[0], flows[index[0], 1] * weights[0]
    x0, y0, x1, y1 = rects[index[0], 0], rects[index[0], 1], rects[index[0], 2], rects[index[0], 3]
    for i in range(1, index.size):
        flow_u += flows[index[i], 0] * weights[i]
        flow_v += flows[index[i], 1] * weights[i]
        x0, y0 = min(x0, rects[index[i], 0]), min(y0, rects[index[i], 1])
        x1, y1 = max(x1, rects[index[i], 2]), max(y1, rects[index[i], 3])
    return flow_u / total, flow_v / total, _numpy_sum(weighted_rho) / total, int(x0), int(y0), int(x1), int(y1)


def detect_objects(foreground: Foreground, flow_u: np.ndarray, flow_v: np.ndarray, config: ClusteringConfig) -> list[ObjectBox]:
    """Cluster the foreground's blobs and return their boxes (image coordinates), largest
    rotated rect first; ``flow_u``, ``flow_v`` cover the foreground's box."""
    components = find_components(foreground, flow_u, flow_v, config.max_components)
    if components is None:
        return []
    labels = cluster_components(components, config)
    # DBSCAN and graph_components number the clusters 0, 1, ... (noise: -1): in Python, a few labels
    # (np.unique and the reductions cost more than the list here).
    ids = labels.tolist()
    n_clusters = max(ids) + 1
    every_component = n_clusters == 1 and min(ids) == 0
    boxes = [_box(components, labels == cluster, every_component) for cluster in range(n_clusters)]
    return sorted(boxes, key=lambda b: b.size[0] * b.size[1], reverse=True)
