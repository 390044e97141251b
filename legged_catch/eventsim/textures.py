"""Procedural, tileable, band-limited textures (albedo in [0, 1]) and their bilinear lookup.

Band-limited noise (white noise low-passed in the Fourier domain, so it tiles) keeps the
pixel-centre ray caster free of aliasing flicker that would fire spurious events; thresholded
octaves add the sharp-edged patches (posters, tiles, stains) that real clutter has.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from legged_catch.eventsim.validation import require_non_negative, require_positive, require_range


@dataclass(frozen=True)
class TextureConfig:
    """Size and look of a generated texture tile."""

    size: int = 1024
    feature_texels: tuple[float, ...] = (3.0, 12.0, 48.0)  # Gaussian widths of the noise octaves
    patch_fraction: float = 0.5  # weight of the thresholded (sharp-edged) octave
    edge_blur_texels: float = 1.5  # softens patch edges below the pixel footprint
    albedo_range: tuple[float, float] = (0.1, 0.9)

    def __post_init__(self) -> None:
        if not isinstance(self.size, (int, np.integer)) or self.size < 16:
            raise ValueError(f"texture size must be an integer >= 16, got {self.size!r}")
        if len(self.feature_texels) == 0:
            raise ValueError("texture feature_texels needs at least one octave")
        for width in self.feature_texels:
            require_positive("texture feature width", width)
        require_non_negative("texture patch_fraction", self.patch_fraction)
        if self.patch_fraction > 1:
            raise ValueError(f"texture patch_fraction must be in [0, 1], got {self.patch_fraction}")
        require_positive("texture edge_blur_texels", self.edge_blur_texels)
        require_range("texture albedo_range", self.albedo_range, minimum=0.0)
        if self.albedo_range[1] > 1:
            raise ValueError(f"texture albedo_range must lie in [0, 1], got {self.albedo_range}")


def _periodic_lowpass(noise: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian low-pass with wrap-around (via FFT), normalised to zero mean and unit std."""
    fy = np.fft.fftfreq(noise.shape[0])[:, None]
    fx = np.fft.rfftfreq(noise.shape[1])[None, :]
    gain = np.exp(-2.0 * (np.pi * sigma) ** 2 * (fx**2 + fy**2))
    smooth = np.fft.irfft2(np.fft.rfft2(noise) * gain, s=noise.shape)
    return (smooth - smooth.mean()) / max(smooth.std(), 1e-12)


def make_texture(rng: np.random.Generator, config: TextureConfig = TextureConfig(), shape: tuple[int, int] | None = None) -> np.ndarray:
    """A tileable float32 albedo image of ``shape`` (default square ``config.size``)."""
    shape = shape or (config.size, config.size)
    octaves = [_periodic_lowpass(rng.standard_normal(shape), width) for width in config.feature_texels]
    smooth = sum(octaves) / np.sqrt(len(octaves))
    patches = _periodic_lowpass((_periodic_lowpass(rng.standard_normal(shape), config.feature_texels[-1]) > 0.3) * 1.0, config.edge_blur_texels)
    mixed = (1.0 - config.patch_fraction) * smooth + config.patch_fraction * patches
    low, high = config.albedo_range
    unit = (mixed - mixed.min()) / max(np.ptp(mixed), 1e-12)
    return (low + (high - low) * unit).astype(np.float32)


def sample_texture(texture: np.ndarray, u_texels: np.ndarray, v_texels: np.ndarray) -> np.ndarray:
    """Bilinear lookup of a tiling texture at float texel coordinates (any array shape)."""
    shape = np.shape(u_texels)
    # remap wants 2-D maps with sides below 32767: fold the lookups into rows of fixed width.
    width = 512
    count = int(np.prod(shape))
    padded = -(-count // width) * width
    maps = []
    for coordinates in (u_texels, v_texels):
        flat = np.zeros(padded, dtype=np.float32)
        flat[:count] = np.asarray(coordinates, dtype=np.float32).ravel()
        maps.append(flat.reshape(-1, width))
    values = cv2.remap(texture, maps[0], maps[1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
    return values.ravel()[:count].reshape(shape)


class TexturePyramid:
    """Mip-map of a tiling texture: a lookup blends the two levels nearest to the pixel footprint,
    so a surface far away or seen at a grazing angle is averaged like a real pixel averages it
    (instead of aliasing into flicker that would fire spurious events)."""

    def __init__(self, texture: np.ndarray, levels: int = 6):
        self.levels = [texture]
        for _ in range(levels - 1):
            previous = self.levels[-1]
            if min(previous.shape) < 8:
                break
            self.levels.append(cv2.resize(previous, (previous.shape[1] // 2, previous.shape[0] // 2), interpolation=cv2.INTER_AREA))

    def sample(self, u_texels: np.ndarray, v_texels: np.ndarray, footprint_texels: np.ndarray) -> np.ndarray:
        """Albedo at level-0 texel coordinates for pixels covering ``footprint_texels`` texels each."""
        level = np.clip(np.log2(np.maximum(footprint_texels, 1.0)), 0, len(self.levels) - 1).astype(np.float32)
        result = np.zeros(np.shape(u_texels), dtype=np.float32)
        for index in range(int(np.floor(level.min())), int(np.ceil(level.max())) + 1):
            weight = np.maximum(np.float32(1.0) - np.abs(level - np.float32(index)), 0)
            if not weight.any():
                continue
            scale = np.float32(0.5**index)
            result += weight * sample_texture(self.levels[index], u_texels * scale, v_texels * scale)
        return result
