"""Dense Lucas-Kanade flow between consecutive timestamp images, restricted to the foreground.

OpenCV's headless build has no dense LK (``cv2.optflow`` is contrib only), and Farneback / DIS
want 8-bit images, so the classic single-scale LK is written here with box filters: pre-smooth
both images, sum the structure tensor and the temporal terms over a window, solve the 2x2
system per pixel and smooth the result. Only the moving pixels inside a box of mean +- k std of
them get a flow, which keeps the cost independent of the image size.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numba
import numpy as np

from legged_catch.perception.segmentation import Foreground


@dataclass(frozen=True)
class FlowConfig:
    """Box-filter sizes (pixels) and the foreground box (reference values)."""

    prefilter_px: int = 15
    window_px: int = 25
    postfilter_px: int = 15
    roi_std: float = 2.5
    min_determinant: float = 1e-9

    def scaled(self, pixels_per_pixel: float) -> "FlowConfig":
        """The filter sizes for a camera with ``pixels_per_pixel`` of its pixels per one of these (odd, >= 3)."""
        def odd(size: int) -> int:
            return max(3, 2 * int(round((size * pixels_per_pixel - 1) / 2)) + 1)
        return replace(self, prefilter_px=odd(self.prefilter_px), window_px=odd(self.window_px), postfilter_px=odd(self.postfilter_px))

    @property
    def margin_px(self) -> int:
        """Context each filter stage needs outside the processed box."""
        return (self.prefilter_px + self.window_px + self.postfilter_px) // 2 + 1


def foreground_box(mask: np.ndarray, roi_std: float) -> tuple[int, int, int, int] | None:
    """(x0, y0, x1, y1), end exclusive, of mean +- ``roi_std`` std of the (uint8) mask pixels, or None if empty.
    From the mask's moments (compiled: ``cv2.moments`` and the arithmetic on its dict cost
    about 0.05 ms per update, the pixels' work a few microseconds)."""
    found, x0, y0, x1, y1 = _moment_box(mask, roi_std)
    return (x0, y0, x1, y1) if found else None


@numba.njit("UniTuple(i8, 5)(u1[:, :], f8)", cache=True, nogil=True)
def _moment_box(mask: np.ndarray, roi_std: float) -> tuple[int, int, int, int, int]:
    """(1, x0, y0, x1, y1) of :func:`foreground_box` ((0, ...) for an empty mask). The raw
    moments are integers (exact); the central ones are taken as ``cv2.moments`` takes them
    (m20 - m10 * (m10 * (1 / m00))), so the box is the one of OpenCV's moments."""
    height, width = mask.shape
    m00 = m10 = m01 = m20 = m02 = 0
    for r in range(height):
        for c in range(width):
            if mask[r, c]:
                m00 += 1
                m10 += c
                m01 += r
                m20 += c * c
                m02 += r * r
    if m00 == 0:
        return 0, 0, 0, 0, 0
    count = float(m00)
    inverse = 1.0 / count
    mu20, mu02 = m20 - m10 * (m10 * inverse), m02 - m01 * (m01 * inverse)
    centre_x, centre_y = m10 / count, m01 / count
    spread_x, spread_y = np.sqrt(mu20 / count), np.sqrt(mu02 / count)
    x0, y0 = max(0.0, np.floor(centre_x - roi_std * spread_x)), max(0.0, np.floor(centre_y - roi_std * spread_y))
    x1, y1 = min(width, int(np.ceil(centre_x + roi_std * spread_x)) + 1), min(height, int(np.ceil(centre_y + roi_std * spread_y)) + 1)
    return 1, int(x0), int(y0), x1, y1


def _box(image: np.ndarray, size: int) -> np.ndarray:
    return cv2.boxFilter(image, cv2.CV_32F, (size, size), borderType=cv2.BORDER_REPLICATE)


def lucas_kanade(previous: np.ndarray, current: np.ndarray, config: FlowConfig) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel flow (u, v) in pixels per frame from ``previous`` to ``current`` (same-size float images)."""
    if previous.shape != current.shape:
        raise ValueError(f"flow images differ in shape: {previous.shape} vs {current.shape}")
    height, width = current.shape
    return _lucas_kanade_on(previous.astype(np.float32, copy=False), current.astype(np.float32, copy=False), (0, 0, width, height), config)


def _lucas_kanade_on(previous: np.ndarray, current: np.ndarray, box: tuple[int, int, int, int], config: FlowConfig) -> tuple[np.ndarray, np.ndarray]:
    """The flow of the whole float32 images on ``box`` (x0, y0, x1, y1, end exclusive).

    Each stage runs on the part of the images that the stages after it read: the box grown by
    their reach, within the images (their edges are replicated as for the whole images). Sobel
    and the per-pixel steps read only a pixel's neighbours, and a box filter sums float32 values
    in double precision, exactly here, so a filtered pixel does not depend on where the
    filtered crop starts (checked: the whole images' flow, bit for bit). On the ball's boxes
    this filters 1.6x fewer pixels than one crop for all stages."""
    height, width = current.shape
    x0, y0, x1, y1 = box

    def grown(reach: int, within: tuple[int, int] = (0, 0)) -> tuple[slice, slice]:
        """The box grown by ``reach`` within the images, relative to the corner ``within``."""
        top, left = within
        return (slice(max(0, y0 - reach) - top, min(height, y1 + reach) - top), slice(max(0, x0 - reach) - left, min(width, x1 + reach) - left))

    def corner(area: tuple[slice, slice], within: tuple[int, int] = (0, 0)) -> tuple[int, int]:
        return area[0].start + within[0], area[1].start + within[1]

    # Reach of each stage after the one it follows: u, v on the box + post, the products on that
    # + window, the mean image on that + Sobel's 1, the inputs on that + prefilter.
    reach_post = config.postfilter_px // 2
    reach_products = reach_post + config.window_px // 2
    reach_mean = reach_products + 1
    reach_input = reach_mean + config.prefilter_px // 2
    inputs = grown(reach_input)
    i0, i1 = _box(previous[inputs], config.prefilter_px), _box(current[inputs], config.prefilter_px)
    at_inputs = corner(inputs)
    mean_area = grown(reach_mean, at_inputs)
    i0, i1 = np.ascontiguousarray(i0[mean_area]), np.ascontiguousarray(i1[mean_area])
    mean_image, it = np.empty_like(i0), np.empty_like(i0)
    _mean_and_difference(i0, i1, mean_image, it)
    ix = cv2.Sobel(mean_image, cv2.CV_32F, 1, 0, ksize=3, scale=0.125)
    iy = cv2.Sobel(mean_image, cv2.CV_32F, 0, 1, ksize=3, scale=0.125)
    at_mean = corner(mean_area, at_inputs)
    product_area = grown(reach_products, at_mean)
    ix, iy, it = (np.ascontiguousarray(image[product_area]) for image in (ix, iy, it))
    products = np.empty((5,) + ix.shape, dtype=np.float32)
    _gradient_products(ix, iy, it, products)
    sums = np.empty_like(products)
    for k in range(5):  # sxx, syy, sxy, sxt, syt
        cv2.boxFilter(products[k], cv2.CV_32F, (config.window_px, config.window_px), dst=sums[k], borderType=cv2.BORDER_REPLICATE)
    at_products = corner(product_area, at_mean)
    solve_area = grown(reach_post, at_products)
    sums = np.ascontiguousarray(sums[(slice(None),) + solve_area])
    u, v = np.empty(sums.shape[1:], np.float32), np.empty(sums.shape[1:], np.float32)
    _solve_structure_tensor(sums, config.min_determinant, u, v)
    out = grown(0, corner(solve_area, at_products))
    return _box(u, config.postfilter_px)[out], _box(v, config.postfilter_px)[out]


# The per-pixel arithmetic between OpenCV's filters, compiled (about 25 numpy passes with
# temporaries before); float32 and in numpy's order, without fast-math, so the flow is the same.
@numba.njit("void(f4[:, ::1], f4[:, ::1], f4[:, ::1], f4[:, ::1])", cache=True, nogil=True)
def _mean_and_difference(i0: np.ndarray, i1: np.ndarray, mean: np.ndarray, difference: np.ndarray) -> None:
    half = np.float32(0.5)
    for r in range(i0.shape[0]):
        for c in range(i0.shape[1]):
            mean[r, c] = half * (i0[r, c] + i1[r, c])
            difference[r, c] = i1[r, c] - i0[r, c]


@numba.njit("void(f4[:, ::1], f4[:, ::1], f4[:, ::1], f4[:, :, ::1])", cache=True, nogil=True)
def _gradient_products(ix: np.ndarray, iy: np.ndarray, it: np.ndarray, out: np.ndarray) -> None:
    """The structure tensor's and the temporal terms' products: xx, yy, xy, xt, yt."""
    for r in range(ix.shape[0]):
        for c in range(ix.shape[1]):
            x, y, t = ix[r, c], iy[r, c], it[r, c]
            out[0, r, c], out[1, r, c], out[2, r, c], out[3, r, c], out[4, r, c] = x * x, y * y, x * y, x * t, y * t


@numba.njit("void(f4[:, :, ::1], f8, f4[:, ::1], f4[:, ::1])", cache=True, nogil=True)
def _solve_structure_tensor(sums: np.ndarray, min_determinant: float, u: np.ndarray, v: np.ndarray) -> None:
    """The 2x2 solve per pixel (Cramer's rule); zero flow where the determinant is too small."""
    smallest, zero = np.float32(min_determinant), np.float32(0.0)
    for r in range(u.shape[0]):
        for c in range(u.shape[1]):
            sxx, syy, sxy, sxt, syt = sums[0, r, c], sums[1, r, c], sums[2, r, c], sums[3, r, c], sums[4, r, c]
            det = sxx * syy - sxy * sxy
            if det > smallest:
                u[r, c] = (sxy * syt - syy * sxt) / det
                v[r, c] = (sxy * sxt - sxx * syt) / det
            else:
                u[r, c] = v[r, c] = zero


def foreground_flow(previous: np.ndarray, current: np.ndarray, foreground: Foreground, config: FlowConfig) -> tuple[np.ndarray, np.ndarray]:
    """Flow (u, v) at the moving pixels inside the mean +- k std box of them (zero elsewhere in
    the box and outside it), from the whole images ``previous`` and ``current``; arrays shaped
    like the foreground's mask (only its pixels are read downstream).

    Where the moving pixels are a few blobs spread over a large box (sparse scenes), the flow is
    taken on each blob's rectangle instead of the whole box: the same values at those pixels
    for a fraction of the area."""
    flow_u = np.zeros(foreground.mask.shape, dtype=np.float32)
    flow_v = np.zeros(foreground.mask.shape, dtype=np.float32)
    box = foreground_box(foreground.mask, config.roi_std) if foreground.mask.size else None
    if box is None:
        return flow_u, flow_v
    bx0, by0, bx1, by1 = box
    n_blobs, _, stats = foreground.blobs
    rects = [(max(bx0, x), max(by0, y), min(bx1, x + w), min(by1, y + h)) for x, y, w, h in stats[1:n_blobs, :4]]  # in the mask
    rects = [(x0, y0, x1, y1) for x0, y0, x1, y1 in rects if x1 > x0 and y1 > y0]  # the blobs' parts in the box
    margin = 2 * config.margin_px
    if sum((x1 - x0 + margin) * (y1 - y0 + margin) for x0, y0, x1, y1 in rects) >= (bx1 - bx0 + margin) * (by1 - by0 + margin):
        rects = [box]
    left, top = foreground.origin
    previous, current = previous.astype(np.float32, copy=False), current.astype(np.float32, copy=False)
    for x0, y0, x1, y1 in rects:
        u, v = _lucas_kanade_on(previous, current, (x0 + left, y0 + top, x1 + left, y1 + top), config)
        flow_u[y0:y1, x0:x1], flow_v[y0:y1, x0:x1] = u, v
    return flow_u, flow_v
