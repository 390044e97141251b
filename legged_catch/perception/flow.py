"""Dense Lucas-Kanade flow between consecutive timestamp images, restricted to the foreground.

OpenCV's headless build has no dense LK (``cv2.optflow`` is contrib only), and Farneback / DIS
want 8-bit images, so the classic single-scale LK is written here with box filters: pre-smooth
both images, sum the structure tensor and the temporal terms over a window, solve the 2x2
system per pixel and smooth the result. Only the moving pixels inside a box of mean +- k std of
them get a flow, which keeps the cost independent of the image size.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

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
        n = s1 = s2 = 0  # the row's set pixels, and their columns' sum and sum of squares (branch-free: vectorises)
        for c in range(width):
            set_ = np.int64(mask[r, c] != 0)
            n += set_
            s1 += set_ * c
            s2 += set_ * c * c
        m00 += n
        m10 += s1
        m20 += s2
        m01 += n * r
        m02 += n * r * r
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


def lucas_kanade(previous: np.ndarray, current: np.ndarray, config: FlowConfig) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel flow (u, v) in pixels per frame from ``previous`` to ``current`` (same-size float images)."""
    if previous.shape != current.shape:
        raise ValueError(f"flow images differ in shape: {previous.shape} vs {current.shape}")
    height, width = current.shape
    return _lucas_kanade_on(np.ascontiguousarray(previous, np.float32), np.ascontiguousarray(current, np.float32), (0, 0, width, height), config)


def _lucas_kanade_on(previous: np.ndarray, current: np.ndarray, box: tuple[int, int, int, int], config: FlowConfig) -> tuple[np.ndarray, np.ndarray]:
    """The flow of the whole float32 images on ``box`` (x0, y0, x1, y1, end exclusive): one compiled call
    (:func:`_flow_on_box`)."""
    x0, y0, x1, y1 = (int(value) for value in box)
    flow = np.empty((2, y1 - y0, x1 - x0), np.float32)
    _flow_on_box(previous, current, x0, y0, x1, y1, config.prefilter_px // 2, config.window_px // 2, config.postfilter_px // 2,
                 config.min_determinant, flow)
    return flow[0], flow[1]


# The flow as one compiled pass per stage on the part of the images each later stage reads. It was OpenCV's
# box filters and Sobel with numpy between them: some 25 calls, 0.17 ms per ball box on this machine (hot), of
# which the pixels' work was a small part. The arithmetic is OpenCV's: float32 images, box sums in float64
# (sliding, rows then columns), Sobel's 3-tap derivative and [1 2 1] / 8 smoothing; the box filters'
# and Sobel's borders replicate and reflect (101) at the image's edges as OpenCV's did.
@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _clamped(i: int, n: int) -> int:
    return min(max(i, 0), n - 1)


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _reflected(i: int, n: int) -> int:
    """OpenCV's BORDER_REFLECT_101 index (gfedcb|abcdefgh|gfedcba)."""
    if n == 1:
        return 0
    return -i if i < 0 else (2 * n - 2 - i if i >= n else i)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _box_mean(src: np.ndarray, src_x0: int, src_y0: int, radius: int, out: np.ndarray, out_x0: int, out_y0: int) -> None:
    """``out`` (channels, h, w) at image pixel (out_x0, out_y0) = the mean of ``src`` (channels, hs, ws) at image
    pixel (src_x0, src_y0) over the (2 radius + 1)^2 box, ``src``'s edges replicated: the column sums slide down
    the rows (vectorised along a row), then each row's box sum slides along it (float64)."""
    channels, height, width = src.shape
    _, out_height, out_width = out.shape
    size = 2 * radius + 1
    scale = 1.0 / (size * size)
    first = max(0, out_x0 - src_x0 - radius)  # the columns the row sums read
    stop = min(width, out_x0 - src_x0 + out_width + radius)
    column_sums = np.zeros((channels, stop - first))
    extended = np.empty(out_width + 2 * radius)  # one row's column sums, its ends replicated
    x = out_x0 - src_x0 - radius
    for j in range(out_height):
        centre = out_y0 + j - src_y0
        for ch in range(channels):
            sums = column_sums[ch]
            if j == 0:
                for d in range(-radius, radius + 1):
                    row = src[ch, _clamped(centre + d, height), first:stop]
                    for c in range(stop - first):
                        sums[c] += row[c]
            else:
                entering = src[ch, _clamped(centre + radius, height), first:stop]
                leaving = src[ch, _clamped(centre - radius - 1, height), first:stop]
                for c in range(stop - first):
                    sums[c] += np.float64(entering[c]) - np.float64(leaving[c])
            for k in range(extended.size):
                extended[k] = sums[_clamped(x + k, width) - first]
            total = 0.0
            for k in range(size):
                total += extended[k]
            target = out[ch, j]
            target[0] = np.float32(total * scale)
            for i in range(1, out_width):
                total += extended[i + size - 1] - extended[i - 1]
                target[i] = np.float32(total * scale)


@numba.njit("void(f4[:, ::1], f4[:, ::1], i8, i8, i8, i8, i8, i8, i8, f8, f4[:, :, ::1])", cache=True, nogil=True, error_model="numpy")
def _flow_on_box(previous: np.ndarray, current: np.ndarray, x0: int, y0: int, x1: int, y1: int, prefilter_radius: int, window_radius: int,
                 post_radius: int, min_determinant: float, out: np.ndarray) -> None:
    """The Lucas-Kanade flow (``out``: u and v, (2, y1 - y0, x1 - x0)) on the box of the images: both images box-smoothed, their
    mean's Sobel gradients and their difference, the structure tensor's and the temporal terms' window sums,
    the 2x2 solve per pixel (Cramer's rule; zero flow where the determinant is too small) and the result
    box-smoothed. Each stage runs on the box grown by the reach of the stages after it, within the images."""
    height, width = current.shape

    def grown(reach):
        return max(0, x0 - reach), max(0, y0 - reach), min(width, x1 + reach), min(height, y1 + reach)

    sx0, sy0, sx1, sy1 = grown(post_radius)  # solved
    px0, py0, px1, py1 = grown(post_radius + window_radius)  # products
    mx0, my0, mx1, my1 = grown(post_radius + window_radius + 1)  # smoothed images
    smoothed = np.empty((2, my1 - my0, mx1 - mx0), np.float32)
    _box_mean(previous.reshape((1, height, width)), 0, 0, prefilter_radius, smoothed[0:1], mx0, my0)
    _box_mean(current.reshape((1, height, width)), 0, 0, prefilter_radius, smoothed[1:2], mx0, my0)
    # The mean image around the products' box, its rows and columns beyond the image's edges reflected (Sobel's border).
    rows, columns = py1 - py0, px1 - px0
    mean = np.empty((rows + 2, columns + 2), np.float32)
    half = np.float32(0.5)
    for i in range(rows + 2):
        r = _reflected(py0 - 1 + i, height) - my0
        for j in range(columns + 2):
            c = _reflected(px0 - 1 + j, width) - mx0
            mean[i, j] = half * (smoothed[0, r, c] + smoothed[1, r, c])
    eighth, quarter = np.float32(0.125), np.float32(0.25)
    products = np.empty((5, rows, columns), np.float32)  # xx, yy, xy, xt, yt
    for i in range(rows):
        up, mid, down = mean[i], mean[i + 1], mean[i + 2]
        before, after = smoothed[0, py0 + i - my0, px0 - mx0 : px1 - mx0], smoothed[1, py0 + i - my0, px0 - mx0 : px1 - mx0]
        xx, yy, xy, xt, yt = products[0, i], products[1, i], products[2, i], products[3, i], products[4, i]
        for j in range(columns):
            ix = eighth * (up[j + 2] - up[j]) + quarter * (mid[j + 2] - mid[j]) + eighth * (down[j + 2] - down[j])
            iy = (eighth * down[j] + quarter * down[j + 1] + eighth * down[j + 2]) - (eighth * up[j] + quarter * up[j + 1] + eighth * up[j + 2])
            it = after[j] - before[j]
            xx[j], yy[j], xy[j], xt[j], yt[j] = ix * ix, iy * iy, ix * iy, ix * it, iy * it
    sums = np.empty((5, sy1 - sy0, sx1 - sx0), np.float32)
    _box_mean(products, px0, py0, window_radius, sums, sx0, sy0)
    flow = np.empty((2, sy1 - sy0, sx1 - sx0), np.float32)
    smallest, zero = np.float32(min_determinant), np.float32(0.0)
    for r in range(sy1 - sy0):
        for c in range(sx1 - sx0):
            sxx, syy, sxy, sxt, syt = sums[0, r, c], sums[1, r, c], sums[2, r, c], sums[3, r, c], sums[4, r, c]
            det = sxx * syy - sxy * sxy
            valid = det > smallest
            safe = det if valid else np.float32(1.0)
            flow[0, r, c] = (sxy * syt - syy * sxt) / safe if valid else zero
            flow[1, r, c] = (sxy * sxt - sxx * syt) / safe if valid else zero
    _box_mean(flow, sx0, sy0, post_radius, out, x0, y0)


@numba.njit("i8[:, ::1](i4[:, ::1], i8, i8, i8, i8, i8, i8)", cache=True, nogil=True)
def _flow_rects(stats: np.ndarray, n_blobs: int, x0: int, y0: int, x1: int, y1: int, margin: int) -> np.ndarray:
    """The rectangles (k, 4: x0, y0, x1, y1) to take the flow on: the parts of the blobs' rectangles (``stats`` of
    :func:`label_blobs`) in the box, or the box itself if those, each grown by ``margin``, cover as much
    (compiled: a sparse mask has hundreds of blobs, and a loop over them in Python cost tens of microseconds)."""
    rects = np.empty((max(n_blobs - 1, 0), 4), np.int64)
    k = area = 0
    for label in range(1, n_blobs):
        left, top = max(x0, stats[label, 0]), max(y0, stats[label, 1])
        right, bottom = min(x1, stats[label, 0] + stats[label, 2]), min(y1, stats[label, 1] + stats[label, 3])
        if right > left and bottom > top:
            rects[k, 0], rects[k, 1], rects[k, 2], rects[k, 3] = left, top, right, bottom
            area += (right - left + margin) * (bottom - top + margin)
            k += 1
    if area >= (x1 - x0 + margin) * (y1 - y0 + margin):
        whole = np.empty((1, 4), np.int64)
        whole[0, 0], whole[0, 1], whole[0, 2], whole[0, 3] = x0, y0, x1, y1
        return whole
    return rects[:k].copy()


def foreground_flow(previous: np.ndarray, current: np.ndarray, foreground: Foreground, config: FlowConfig) -> tuple[np.ndarray, np.ndarray]:
    """Flow (u, v) at the moving pixels inside the mean +- k std box of them (zero elsewhere in
    the box and outside it), from the whole images ``previous`` and ``current``; arrays shaped
    like the foreground's mask (only its pixels are read downstream).

    Where the moving pixels are a few blobs spread over a large box (sparse scenes), the flow is
    taken on each blob's rectangle instead of the whole box: the same values at those pixels (to
    float rounding: the box sums slide from another start) for a fraction of the area."""
    flow_u = np.zeros(foreground.mask.shape, dtype=np.float32)
    flow_v = np.zeros(foreground.mask.shape, dtype=np.float32)
    box = foreground_box(foreground.mask, config.roi_std) if foreground.mask.size else None
    if box is None:
        return flow_u, flow_v
    n_blobs, _, stats = foreground.blobs
    rects = _flow_rects(stats, n_blobs, *box, 2 * config.margin_px)
    left, top = foreground.origin
    previous, current = np.ascontiguousarray(previous, np.float32), np.ascontiguousarray(current, np.float32)
    for x0, y0, x1, y1 in rects:
        u, v = _lucas_kanade_on(previous, current, (x0 + left, y0 + top, x1 + left, y1 + top), config)
        flow_u[y0:y1, x0:x1], flow_v[y0:y1, x0:x1] = u, v
    return flow_u, flow_v
