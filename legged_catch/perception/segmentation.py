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

from dataclasses import dataclass
from functools import cached_property, lru_cache

import cv2
import numba
import numpy as np

from legged_catch.perception.timestamp_image import TimestampImage


@dataclass(frozen=True)
class SegmentationConfig:
    """Threshold and clean-up parameters (reference values from the paper's public code)."""

    theta0: float = 0.2
    theta1: float = 0.5  # per rad/s of mean angular rate
    # Cap (not in the reference code): rho reaches at most 1 - mean, about 0.5; a threshold
    # near that keeps too little of the ball. 0.3 = the reference threshold at 0.2 rad/s. inf = off.
    theta_max: float = 0.3
    smoothing_px: int = 7  # Gaussian taps before thresholding (odd; 1 = off)
    smoothing_sigma_px: float = 1.0
    open_px: int = 3
    recover_px: int = 2  # give back the object's rim that smoothing against empty pixels erodes
    close_px: int = 4

    @property
    def margin_px(self) -> int:
        """How far outside the thresholded pixels the clean-up can read or write."""
        return self.open_px + 2 * self.recover_px + 2 * self.close_px

    def __post_init__(self) -> None:
        if self.smoothing_px < 1 or self.smoothing_px % 2 == 0:
            raise ValueError(f"smoothing_px must be odd and >= 1, got {self.smoothing_px}")
        if not self.theta_max >= self.theta0:  # also rejects NaN
            raise ValueError(f"theta_max must be >= theta0 ({self.theta0}), got {self.theta_max}")
        for name in ("open_px", "close_px"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")


def rho_threshold(config: SegmentationConfig, gyro_rad_s: np.ndarray) -> float:
    """theta0 + theta1 * |w| for the buffer's mean angular rate, at most ``theta_max``."""
    return min(config.theta0 + config.theta1 * float(np.linalg.norm(gyro_rad_s)), config.theta_max)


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
        count (background included), the labels and OpenCV's stats (x, y, w, h, area in the
        mask). Grana's block-based labelling: 3x faster than the default on sparse masks."""
        if self.mask.size == 0:
            return 1, np.zeros((0, 0), np.int32), np.zeros((1, 5), np.int32)
        n_labels, labels, stats, _ = cv2.connectedComponentsWithStatsWithAlgorithm(self.mask, 8, cv2.CV_32S, cv2.CCL_GRANA)
        return n_labels, labels, stats

    def full_mask(self) -> np.ndarray:
        """The mask as a whole-image array (for plots and tests)."""
        full = np.zeros(self.image_shape, dtype=np.uint8)
        x0, y0 = self.origin
        full[y0 : y0 + self.mask.shape[0], x0 : x0 + self.mask.shape[1]] = self.mask
        return full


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
    smoothed = region
    if config.smoothing_px > 1:
        # The region's edges are the image's (replicated, as for the whole image) or lie beyond
        # the Gaussian's reach from any occupied pixel (zeros, which replicate as zeros).
        taps = gaussian_taps(config.smoothing_px, config.smoothing_sigma_px)
        smoothed = cv2.sepFilter2D(region, cv2.CV_32F, taps, taps, borderType=cv2.BORDER_REPLICATE)
    threshold = np.float32(image.normalised_t_of_rho(rho_threshold(config, gyro_rad_s)))
    # Isolated pixels that pass the threshold can spread over the view while the opening keeps
    # only the blobs (the ball): its erosion runs on the box of the passing pixels, the rest of
    # the clean-up on the box of what the erosion keeps, each grown by the clean-up's reach
    # (the second box lies inside the first).
    margin = config.margin_px
    left, top, right, bottom = box_above(np.ascontiguousarray(smoothed), threshold)
    if right <= left:
        return Foreground.empty(normalised.shape)
    outer = slice(max(0, top - margin), bottom + margin), slice(max(0, left - margin), right + margin)
    eroded = erode_for_opening(np.greater(smoothed[outer], threshold).view(np.uint8), config)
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
    return Foreground(mask[tight], image.rho_of(smoothed[rows, columns]), (x0 + columns.start, y0 + rows.start), normalised.shape)


# Compiled (or loaded from numba's cache) at import: np.greater and cv2.boundingRect over the
# whole region were two passes (0.18 ms at 2 Mev/s); this is one, most rows left at their count.
@numba.njit("UniTuple(i8, 4)(f4[:, ::1], f4)", cache=True, nogil=True)
def box_above(image: np.ndarray, threshold: float) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1), end exclusive, of the pixels above ``threshold``; x1 <= x0 if none."""
    rows, columns = image.shape
    x0, y0, x1, y1 = columns, rows, 0, 0
    for r in range(rows):
        row = image[r]
        passing = 0
        for c in range(columns):  # a count, which vectorises, before any search
            passing += row[c] > threshold
        if passing == 0:
            continue
        y0, y1 = min(y0, r), r + 1
        first, last = 0, columns - 1
        while not row[first] > threshold:
            first += 1
        while not row[last] > threshold:
            last -= 1
        x0, x1 = min(x0, first), max(x1, last + 1)
    return x0, y0, x1, y1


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
    """The 1-D Gaussian of ``cv2.GaussianBlur`` on float32 images (float32 taps): applied with
    ``cv2.sepFilter2D`` it gives GaussianBlur's result, 1.3x faster on the whole canvas."""
    return cv2.getGaussianKernel(size, sigma, cv2.CV_32F)


def erode_for_opening(mask: np.ndarray, config: SegmentationConfig) -> np.ndarray:
    """The first half of the opening (:func:`finish_clean_up` does the rest)."""
    return cv2.erode(mask, _square(config.open_px)) if config.open_px > 1 else mask


def finish_clean_up(eroded: np.ndarray, above_threshold: np.ndarray, config: SegmentationConfig) -> np.ndarray:
    """Complete the opening of the ``eroded`` mask, give back the rim (pixels whose own T
    passes, ``above_threshold``), close."""
    mask = cv2.dilate(eroded, _square(config.open_px)) if config.open_px > 1 else eroded
    if config.recover_px > 0:
        grown = cv2.dilate(mask, _square(2 * config.recover_px + 1))
        mask = grown & above_threshold.view(np.uint8)
    if config.close_px > 1:
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, _square(config.close_px))
    return mask


@lru_cache(maxsize=8)
def _square(size: int) -> np.ndarray:
    return np.ones((size, size), np.uint8)
