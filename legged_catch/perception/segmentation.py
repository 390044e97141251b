"""Moving-pixel mask: smoothed rho above the adaptive threshold theta0 + theta1 * |w|, cleaned up.

The threshold grows with the angular rate because a faster rotation leaves a larger residual
after first-order compensation (paper Sec. IV-A). A small Gaussian over rho removes sparse events
before thresholding; opening removes isolated noise pixels and closing fills the holes inside the
object.

The threshold is capped at ``theta_max``: rho cannot exceed 1 - mean T (about 0.5), so at the
reference slope a rotation of 0.4 rad/s (a trotting or swaying robot) asks for rho > 0.4 and only
a sliver of the ball's newest pixels passes, which the smoothing and the opening then remove.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import cv2
import numba
import numpy as np

from legged_catch.perception.timestamp_image import TimestampImage

SMOOTHING_TAPS = 7  # the compiled Gaussian's length; shorter kernels are padded with zero taps


@dataclass(frozen=True)
class SegmentationConfig:
    """Threshold and clean-up parameters (reference values from the paper's public code)."""

    theta0: float = 0.2
    theta1: float = 0.5  # per rad/s of mean angular rate
    # Cap (not in the reference code): rho reaches at most 1 - mean, about 0.5; a threshold
    # near that keeps too little of the ball. 0.3 = the reference threshold at 0.2 rad/s. inf = off.
    theta_max: float = 0.3
    smoothing_px: int = 7  # Gaussian taps before thresholding (odd, at most 7; 1 = off)
    smoothing_sigma_px: float = 1.0
    open_px: int = 3
    recover_px: int = 2  # give back the object's rim that smoothing against empty pixels erodes
    close_px: int = 4

    @property
    def margin_px(self) -> int:
        """How far outside the thresholded pixels the clean-up can read or write."""
        return self.open_px + 2 * self.recover_px + 2 * self.close_px

    def __post_init__(self) -> None:
        if self.smoothing_px not in range(1, SMOOTHING_TAPS + 1, 2):
            raise ValueError(f"smoothing_px must be odd and at most the compiled filter's {SMOOTHING_TAPS} taps, got {self.smoothing_px}")
        if not self.theta_max >= self.theta0:  # also rejects NaN
            raise ValueError(f"theta_max must be >= theta0 ({self.theta0}), got {self.theta_max}")
        for name in ("open_px", "close_px"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")


def rho_threshold(config: SegmentationConfig, gyro_rad_s: np.ndarray) -> float:
    """theta0 + theta1 * |w| for the buffer's mean angular rate, at most ``theta_max``."""
    gyro = np.asarray(gyro_rad_s, dtype=float).ravel()
    return min(config.theta0 + config.theta1 * math.sqrt(gyro.dot(gyro)), config.theta_max)  # np.linalg.norm's sum, without its checks


@dataclass(frozen=True)
class Foreground:
    """The moving pixels of one image, on the box that holds them.

    ``mask`` (uint8, 1 = moving) and ``rho`` (float32, smoothed; read only where the mask is
    set) cover the image pixels x0 <= x < x0 + w, y0 <= y < y0 + h; nothing outside moves. Kept
    cropped because the ball is a few hundred pixels of a 400 k pixel canvas: full-size
    arrays passed from stage to stage cost more than the work on the ball.
    """

    mask: np.ndarray
    rho: np.ndarray
    origin: tuple[int, int]  # (x0, y0) of the box in the image
    image_shape: tuple[int, int]  # (height, width) of the image

    @classmethod
    def from_image(cls, mask: np.ndarray, rho: np.ndarray) -> "Foreground":
        """A foreground given as whole-image arrays."""
        if mask.shape != rho.shape:
            raise ValueError(f"mask and rho differ in shape: {mask.shape} vs {rho.shape}")
        return cls(mask, rho, (0, 0), mask.shape)

    @classmethod
    def empty(cls, image_shape: tuple[int, int]) -> "Foreground":
        return cls(np.zeros((0, 0), np.uint8), np.zeros((0, 0), np.float32), (0, 0), image_shape)

    def any(self) -> bool:
        return self.mask.size > 0 and cv2.countNonZero(self.mask) > 0

    @cached_property
    def blobs(self) -> tuple[int, np.ndarray, np.ndarray]:
        """The mask's 8-connected blobs, labelled once for the flow and the clustering: the label
        count (background included), the labels and the stats (x, y, w, h, area in the mask) of
        OpenCV's ``connectedComponentsWithStats`` (:func:`label_blobs`)."""
        if self.mask.size == 0:
            return 1, np.zeros((0, 0), np.int32), np.zeros((1, 5), np.int32)
        return label_blobs(self.mask)

    def full_mask(self) -> np.ndarray:
        """The mask as a whole-image array (for plots and tests)."""
        full = np.zeros(self.image_shape, dtype=np.uint8)
        x0, y0 = self.origin
        full[y0 : y0 + self.mask.shape[0], x0 : x0 + self.mask.shape[1]] = self.mask
        return full


_INT32_MAX, _INT32_MIN = np.iinfo(np.int32).max, np.iinfo(np.int32).min


# Compiled (or loaded from numba's cache) at import. OpenCV's Grana labelling of a sparse mask
# with a few blobs far apart (a box of 130 x 518 pixels, 400 set) took 0.15 ms, 0.1 ms per
# update at 2 Mev/s on average: it visits and labels every pixel of the box; this visits each
# pixel once and labels only the set ones (0.03 ms on average).
@numba.njit("Tuple((i8, i4[:, ::1], i4[:, ::1]))(u1[:, :])", cache=True, nogil=True)
def label_blobs(mask: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    """``cv2.connectedComponentsWithStats(mask, 8, cv2.CV_32S)`` without the centroids: the
    label count (background included), the labels and the stats, bit for bit (tested against
    OpenCV). Union-find over the set pixels in raster order; the blobs are then numbered as
    OpenCV's block-based labellings number them, by the first 2 x 2 block (block rows in turn)
    that holds a pixel of theirs (a block's pixels are all 8-connected, so it holds one blob)."""
    height, width = mask.shape
    labels = np.zeros((height, width), np.int32)
    parent = np.empty((height + 1) // 2 * ((width + 1) // 2) + 1, np.int32)  # a new label's pixel has no set pixel left of or above it
    pixels = np.empty(height * width, np.int64)  # the set pixels, in raster order
    row_count, column_count = np.zeros(height, np.int64), np.zeros(width, np.int64)
    n_provisional, n_set = 0, 0
    for r in range(height):
        for c in range(width):
            if mask[r, c] == 0:
                continue
            label = 0
            for dr, dc in ((0, -1), (-1, -1), (-1, 0), (-1, 1)):  # the neighbours labelled before
                rr, cc = r + dr, c + dc
                if rr < 0 or cc < 0 or cc >= width or labels[rr, cc] == 0:
                    continue
                root = labels[rr, cc]
                while parent[root] != root:
                    root = parent[root]
                if label == 0:
                    label = root
                elif root != label:  # two blobs meet: the larger root joins the smaller
                    parent[max(root, label)] = min(root, label)
                    label = min(root, label)
            if label == 0:
                n_provisional += 1
                parent[n_provisional] = label = n_provisional
            labels[r, c] = label
            pixels[n_set] = r * width + c
            n_set += 1
            row_count[r] += 1
            column_count[c] += 1
    for k in range(1, n_provisional + 1):  # each label to its root (a root is its blob's smallest label)
        root = k
        while parent[root] != root:
            root = parent[root]
        parent[k] = root
    blocks_per_row = (width + 1) // 2
    first_block = np.full(n_provisional + 1, np.iinfo(np.int64).max, np.int64)
    for i in range(n_set):
        r, c = pixels[i] // width, pixels[i] % width
        root = parent[labels[r, c]]
        first_block[root] = min(first_block[root], (r // 2) * blocks_per_row + c // 2)
    roots = np.array([k for k in range(1, n_provisional + 1) if parent[k] == k], np.int64)
    order = roots[np.argsort(first_block[roots])]
    final = np.zeros(n_provisional + 1, np.int32)
    for i in range(order.size):
        final[order[i]] = i + 1
    n_labels = order.size + 1
    low_r, low_c = np.full(n_labels, _INT32_MAX, np.int64), np.full(n_labels, _INT32_MAX, np.int64)
    high_r, high_c = np.full(n_labels, _INT32_MIN, np.int64), np.full(n_labels, _INT32_MIN, np.int64)
    area = np.zeros(n_labels, np.int64)
    for i in range(n_set):
        r, c = pixels[i] // width, pixels[i] % width
        label = final[parent[labels[r, c]]]
        labels[r, c] = label
        low_r[label], low_c[label], high_r[label], high_c[label] = min(low_r[label], r), min(low_c[label], c), max(high_r[label], r), max(high_c[label], c)
        area[label] += 1
    for r in range(height):  # the background's box: the rows and columns with an unset pixel
        if row_count[r] < width:
            low_r[0], high_r[0] = min(low_r[0], r), max(high_r[0], r)
    for c in range(width):
        if column_count[c] < height:
            low_c[0], high_c[0] = min(low_c[0], c), max(high_c[0], c)
    area[0] = height * width - n_set
    if area[0] == 0:  # no background pixel: OpenCV's stats for it (x -1, y INT_MAX, no size)
        low_c[0], low_r[0], high_c[0], high_r[0] = -1, _INT32_MAX, -2, _INT32_MAX - 1
    stats = np.empty((n_labels, 5), np.int32)
    for label in range(n_labels):
        stats[label, 0], stats[label, 1] = low_c[label], low_r[label]
        stats[label, 2], stats[label, 3] = high_c[label] - low_c[label] + 1, high_r[label] - low_r[label] + 1
        stats[label, 4] = area[label]
    return n_labels, labels, stats


def moving_mask(image: TimestampImage, gyro_rad_s: np.ndarray, config: SegmentationConfig) -> Foreground:
    """The independently moving pixels of ``image`` (mask and smoothed rho) on their box.

    Smoothing and thresholding run on T / dT itself: rho is T / dT minus a constant, so the
    Gaussian of rho is the rho of the Gaussian, and ``rho > theta`` is a threshold on T / dT.
    The smoothing and the threshold run on the image's occupied box (:attr:`TimestampImage.box`),
    the clean-up on the box of the thresholded pixels and then of what its erosion keeps (plus
    the reach of its kernels), which is all each can change.
    """
    normalised = image.normalised_t
    height, width = normalised.shape
    # Pixels farther than the Gaussian's reach from every occupied pixel smooth to exactly 0 and
    # never pass the (positive) threshold, and the clean-up reaches a margin beyond the pixels
    # that pass: the occupied box grown by both is all this can read or change.
    if image.box is None:
        x0, y0, x1, y1 = 0, 0, width, height
    else:
        grow = config.smoothing_px // 2 + config.margin_px
        x0, y0, x1, y1 = image.box
        x0, y0, x1, y1 = max(0, x0 - grow), max(0, y0 - grow), min(width, x1 + grow), min(height, y1 + grow)
        if x1 <= x0 or y1 <= y0:
            return Foreground.empty(normalised.shape)
    region = normalised[y0:y1, x0:x1]
    threshold = np.float32(image.normalised_t_of_rho(rho_threshold(config, gyro_rad_s)))
    # The region's edges are the image's (replicated, as for the whole image) or lie beyond the
    # Gaussian's reach from any occupied pixel (zeros, which replicate as zeros). The column pass
    # runs only where a row-smoothed pixel passes within the Gaussian's reach (a weighted mean
    # exceeds the threshold only if one of its terms does): a few % of the region.
    taps = gaussian_taps(config.smoothing_px, config.smoothing_sigma_px)
    passing = np.zeros(region.shape, np.uint8)
    left, top, right, bottom = smooth_and_box(normalised, x0, y0, x1, y1, taps, threshold, _BLOCK_PX, passing)
    # Isolated pixels that pass the threshold can spread over the view while the opening keeps
    # only the blobs (the ball): its erosion runs on the box of the passing pixels, the rest of
    # the clean-up on the box of what the erosion keeps, each grown by the clean-up's reach
    # (the second box lies inside the first). The smoothed values are taken only on the box of
    # the cleaned mask, the one part of them read downstream.
    margin = config.margin_px
    if right <= left:
        return Foreground.empty(normalised.shape)
    outer = slice(max(0, top - margin), min(region.shape[0], bottom + margin)), slice(max(0, left - margin), min(region.shape[1], right + margin))
    eroded = erode_for_opening(passing[outer], config)
    inner = _bounding_box(eroded, margin)
    if inner is None:
        return Foreground.empty(normalised.shape)
    box = _shifted(inner, outer)
    mask = finish_clean_up(eroded[inner], region[box] > threshold, config)
    # Everything downstream works on the box of the cleaned mask.
    tight = _bounding_box(mask, 0)
    if tight is None:
        return Foreground.empty(normalised.shape)
    rows, columns = _shifted(tight, box)
    smoothed = np.empty((rows.stop - rows.start, columns.stop - columns.start), np.float32)
    smooth_box(normalised, x0, y0, x1, y1, taps, columns.start, rows.start, columns.stop, rows.stop, smoothed)
    return Foreground(mask[tight], image.rho_of(smoothed, out=smoothed), (x0 + columns.start, y0 + rows.start), normalised.shape)


# The Gaussian as compiled passes (numba; compiled or loaded from its cache at import). OpenCV's
# sepFilter2D over the whole region plus a pass for the box of the passing pixels cost 0.46 ms
# per image at 2 Mev/s; the row pass alone costs about half, and the column pass is needed only
# near the few row-smoothed pixels that pass. The row-smoothed rows are kept only while the
# column pass reads them (a ring of rows, in the cache): written out for the whole region they
# were 1.5 MB of memory traffic per image at 2 Mev/s, and only the passing pixels (the clean-up's
# input) and the smoothed values on the cleaned mask's box (filtered again there) are used
# (in-pipeline A/B while another process loaded the memory: the mask 10 % faster; on the quiet
# machine about as fast). No fast-math: the taps are applied in order.
_BLOCK_PX = 32  # columns per block of the column pass's skip test
_RING_ROWS = 8  # row-smoothed rows kept: the column pass reads 7 (a power of two: the index is a mask)


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _weighted(taps, s0, s1, s2, s3, s4, s5, s6, out):
    """out = taps[0] * s0 + ... + taps[6] * s6 (equal-length 1-D slices; vectorises)."""
    w0, w1, w2, w3, w4, w5, w6 = taps[0], taps[1], taps[2], taps[3], taps[4], taps[5], taps[6]
    for i in range(out.size):
        out[i] = w0 * s0[i] + w1 * s1[i] + w2 * s2[i] + w3 * s3[i] + w4 * s4[i] + w5 * s5[i] + w6 * s6[i]


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _replicated(src, taps, c):
    """The 7 taps at column c of the row ``src``, its ends replicated (the filter near the ends)."""
    width, total = src.size, np.float32(0.0)
    for j in range(7):
        total += taps[j] * src[min(width - 1, max(0, c + j - 3))]
    return total


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _row_pass(src, taps, c0, c1, dst):
    """dst = src filtered by the 7 taps at the columns c0:c1, the row's ends replicated. A
    column's value does not depend on c0, c1: the same arithmetic for a part of the row."""
    lo, hi = max(c0, 3), min(c1, src.size - 3)  # outputs whose taps all lie inside the row
    if hi <= lo:
        for c in range(c0, c1):
            dst[c - c0] = _replicated(src, taps, c)
        return
    _weighted(taps, src[lo - 3 : hi - 3], src[lo - 2 : hi - 2], src[lo - 1 : hi - 1], src[lo:hi], src[lo + 1 : hi + 1],
              src[lo + 2 : hi + 2], src[lo + 3 : hi + 3], dst[lo - c0 : hi - c0])
    for c in range(c0, lo):
        dst[c - c0] = _replicated(src, taps, c)
    for c in range(hi, c1):
        dst[c - c0] = _replicated(src, taps, c)


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _any_above(values, threshold):
    """1 if a value exceeds ``threshold``, else 0 (no early exit: the loop vectorises)."""
    hit = np.uint8(0)
    for i in range(values.size):
        hit |= np.uint8(values[i] > threshold)
    return hit


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _column_pass(ring, taps, r, last, c0, c1, out):
    """out = the column filter at row r, columns c0:c1 (rows 0..last, replicated at the edges),
    from the ``ring`` that holds row k at k % _RING_ROWS."""
    m = _RING_ROWS - 1
    _weighted(taps, ring[max(0, r - 3) & m, c0:c1], ring[max(0, r - 2) & m, c0:c1], ring[max(0, r - 1) & m, c0:c1], ring[r & m, c0:c1],
              ring[min(last, r + 1) & m, c0:c1], ring[min(last, r + 2) & m, c0:c1], ring[min(last, r + 3) & m, c0:c1], out)


@numba.njit("UniTuple(i8, 4)(f4[:, ::1], i8, i8, i8, i8, f4[::1], f4, i8, u1[:, ::1])", cache=True, nogil=True, error_model="numpy")
def smooth_and_box(image: np.ndarray, x0: int, y0: int, x1: int, y1: int, taps: np.ndarray, threshold: float, block: int,
                   passing: np.ndarray) -> tuple[int, int, int, int]:
    """Set to 1 the pixels of ``passing`` (zeros, shaped like the box ``image[y0:y1, x0:x1]``)
    whose Gaussian by the 7 ``taps`` (the box's edges replicated: OpenCV's BORDER_REPLICATE on
    the box) exceeds ``threshold``, and return their box (x0, y0, x1, y1; end exclusive, in the
    box; x1 <= x0 if none). Rows are row-filtered into a ring; the column filter runs only on
    the blocks of ``block`` columns where a row within its reach has a passing row-filtered
    pixel, three rows behind the row filter."""
    height, width = y1 - y0, x1 - x0
    n_blocks = (width + block - 1) // block
    flags = np.zeros((_RING_ROWS, n_blocks), np.uint8)  # per ring row: blocks with a passing pixel
    n_flags = np.zeros(_RING_ROWS, np.int64)  # per ring row: how many
    near = np.zeros(n_blocks, np.int64)  # flagged rows among those within reach of the centre row
    n_near = 0  # flags within reach: most rows have none, and then the block loops are skipped
    ring = np.empty((_RING_ROWS, width), np.float32)
    bx0, by0, bx1, by1 = width, height, 0, 0
    column = np.empty(block, np.float32)
    m = _RING_ROWS - 1
    for r in range(height + 3):
        if r < height:
            row, row_flags = ring[r & m], flags[r & m]
            _row_pass(image[y0 + r, x0:x1], taps, 0, width, row)
            # The ring row still holds the flags of the row that left the ring (no longer counted in ``near``): overwritten or cleared.
            if _any_above(row, threshold):  # a few rows: find their blocks (a test per block vectorises; a search per pixel did not)
                flagged = 0
                for b in range(n_blocks):
                    hit = _any_above(row[b * block : min(width, (b + 1) * block)], threshold)
                    row_flags[b] = hit
                    near[b] += hit
                    flagged += hit
                n_flags[r & m] = flagged
                n_near += flagged
            elif n_flags[r & m]:
                row_flags[:] = 0
                n_flags[r & m] = 0
        centre = r - 3  # the rows within its reach are filtered now
        if centre - 4 >= 0 and n_flags[(centre - 4) & m]:  # that row left the reach (its ring row is written next)
            for b in range(n_blocks):
                near[b] -= flags[(centre - 4) & m, b]
            n_near -= n_flags[(centre - 4) & m]
        if centre < 0 or n_near == 0:
            continue
        for b in range(n_blocks):
            if near[b] == 0:
                continue
            c0, c1 = b * block, min(width, (b + 1) * block)
            _column_pass(ring, taps, centre, height - 1, c0, c1, column[: c1 - c0])
            for i in range(c1 - c0):
                if column[i] > threshold:
                    passing[centre, c0 + i] = 1
                    bx0, bx1 = min(bx0, c0 + i), max(bx1, c0 + i + 1)
                    by0, by1 = min(by0, centre), centre + 1
    return bx0, by0, bx1, by1


@numba.njit("void(f4[:, ::1], i8, i8, i8, i8, f4[::1], i8, i8, i8, i8, f4[:, ::1])", cache=True, nogil=True, error_model="numpy")
def smooth_box(image: np.ndarray, x0: int, y0: int, x1: int, y1: int, taps: np.ndarray, left: int, top: int, right: int, bottom: int,
               out: np.ndarray) -> None:
    """``out`` = the Gaussian of :func:`smooth_and_box` on its part left <= x < right, top <= y <
    bottom (in the box ``image[y0:y1, x0:x1]``, whose edges are replicated): the same values."""
    height = y1 - y0
    ring = np.empty((_RING_ROWS, right - left), np.float32)
    first, stop = max(0, top - 3), min(height, bottom + 3)  # the rows the column pass reads
    for r in range(first, stop + 3):
        if r < stop:
            _row_pass(image[y0 + r, x0:x1], taps, left, right, ring[r & (_RING_ROWS - 1)])
        centre = r - 3
        if top <= centre < bottom:
            _column_pass(ring, taps, centre, height - 1, 0, right - left, out[centre - top])


def _bounding_box(mask: np.ndarray, margin: int) -> tuple[slice, slice] | None:
    """(rows, columns) of the box of the mask's pixels grown by ``margin`` (clipped to the mask), or None if it has none."""
    left, top, width, height = cv2.boundingRect(mask)
    if not (width and height):
        return None
    rows, columns = mask.shape
    return slice(max(0, top - margin), min(rows, top + height + margin)), slice(max(0, left - margin), min(columns, left + width + margin))


def _shifted(box: tuple[slice, slice], within: tuple[slice, slice]) -> tuple[slice, slice]:
    """``box``, given in the crop ``within``, in the coordinates ``within`` is given in."""
    return tuple(slice(outer.start + inner.start, outer.start + inner.stop) for inner, outer in zip(box, within))


@lru_cache(maxsize=8)
def gaussian_taps(size: int, sigma: float) -> np.ndarray:
    """The 1-D Gaussian of ``cv2.GaussianBlur`` on float32 images (float32 taps), centred in
    :data:`SMOOTHING_TAPS` taps (zeros outside; size 1: the identity)."""
    taps = np.zeros(SMOOTHING_TAPS, np.float32)
    pad = (SMOOTHING_TAPS - size) // 2
    taps[pad : pad + size] = cv2.getGaussianKernel(size, sigma, cv2.CV_32F).ravel() if size > 1 else 1.0
    return taps


def erode_for_opening(mask: np.ndarray, config: SegmentationConfig) -> np.ndarray:
    """The first half of the opening (:func:`finish_clean_up` does the rest)."""
    return cv2.erode(mask, _square(config.open_px)) if config.open_px > 1 else mask


def finish_clean_up(eroded: np.ndarray, above_threshold: np.ndarray, config: SegmentationConfig) -> np.ndarray:
    """Complete the opening of the ``eroded`` mask, give back the rim (pixels whose own T
    passes, ``above_threshold``), close.

    The second half of the opening and of the closing take the mirrored anchor: OpenCV does not
    mirror a kernel between erosion and dilation (``cv2.morphologyEx`` neither), so with an even
    size (the 4 px closing, the 2 px acquisition opening) each moved the mask by a pixel down and
    to the right, and the ball's bearing with it (measured: +1.1 / +0.8 px in x / y)."""
    opening = config.open_px > 1
    if config.recover_px > 0:
        # The opening's dilation and the rim's in one call: two dilations by squares are one by the
        # square of their summed reach (each holds its anchor, so cropping at the border changes
        # nothing; tested against the two calls), one OpenCV call less (about 10 us).
        anchor = config.recover_px + (_mirrored_anchor(config.open_px)[0] if opening else 0)
        grown = cv2.dilate(eroded, _square(2 * config.recover_px + (config.open_px if opening else 1)), anchor=(anchor, anchor))
        mask = grown & above_threshold.view(np.uint8)
    else:
        mask = cv2.dilate(eroded, _square(config.open_px), anchor=_mirrored_anchor(config.open_px)) if opening else eroded
    if config.close_px > 1:
        kernel = _square(config.close_px)
        mask = cv2.erode(cv2.dilate(mask, kernel), kernel, anchor=_mirrored_anchor(config.close_px))
    return mask


def _mirrored_anchor(size: int) -> tuple[int, int]:
    """The anchor of a ``size`` square kernel mirrored about its centre (OpenCV's default: size // 2)."""
    return (size - 1 - size // 2,) * 2


@lru_cache(maxsize=8)
def _square(size: int) -> np.ndarray:
    return np.ones((size, size), np.uint8)
