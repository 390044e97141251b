"""Compiled per-event and per-pixel loops of the timestamp image (numba).

In numpy each step of an event's projection is a pass over all events with a temporary array
(about 25 passes: 18 ns per event), and the normalisation of the canvas five passes over the
whole image. Compiled, each event and each pixel is visited once. The arithmetic follows the
numpy formulation step by step in float32 (no fast-math, so no reassociation or fused
multiply-adds), so an event lands on the same pixel as it would in numpy. The signatures are
explicit, so the kernels are compiled (or loaded from numba's cache) at import rather than in
the first update of a stream.
"""

from __future__ import annotations

import numba
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

_F32 = np.float32
# How many events ahead the per-event loops ask for their random table and canvas rows: the
# lookups miss the caches (2.4 MB of bearings, 3 MB of sums and counts), and the misses the
# out-of-order core finds by itself are too few to hide the memory's latency.
_PREFETCH_EVENTS = 64
_INT32_LOW, _INT32_HIGH = -(2**31), 2**31  # exclusive bounds of the offsets the int32 path takes


@intrinsic
def _prefetch(typingctx, array, row):
    """Ask the CPU to fetch the cache line of ``array[row]`` (the start of that row of a C-contiguous
    1-D or 2-D array) for reading and writing soon (LLVM's prefetch; it cannot fault)."""

    def codegen(context, builder, signature, args):
        array_type = signature.args[0]
        row = context.cast(builder, args[1], signature.args[1], types.intp)
        index = [row] + [context.get_constant(types.intp, 0)] * (array_type.ndim - 1)
        pointer = cgutils.get_item_pointer(context, builder, array_type, context.make_array(array_type)(context, builder, args[0]), index)
        byte_pointer, i32 = ir.IntType(8).as_pointer(), ir.IntType(32)
        function = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.VoidType(), [byte_pointer, i32, i32, i32]), "llvm.prefetch.p0i8")
        builder.call(function, [builder.bitcast(pointer, byte_pointer), ir.Constant(i32, 1), ir.Constant(i32, 3), ir.Constant(i32, 1)])  # write, keep, data
        return context.get_dummy_value()

    return types.void(array, row), codegen


@numba.njit("UniTuple(i8, 5)(i2[::1], i2[::1], i8[::1], i8, f4[:, ::1], i8, f4[::1], f4[:, ::1], i8, i8, i8, f4[:, ::1], i8[::1], f4[::1])",
            cache=True, nogil=True, error_model="numpy")
def project_and_add(
    x: np.ndarray, y: np.ndarray, t_us: np.ndarray, t_mid_us: int, bearings: np.ndarray, sensor_width: int,
    rate: np.ndarray, homography: np.ndarray, anchor_t_us: int, canvas_width: int, canvas_height: int,
    sums_counts: np.ndarray, canvas_pixel: np.ndarray, seconds: np.ndarray,
) -> tuple[int, int, int, int, int]:
    """Rotate each event's bearing into the anchor frame, project it into the canvas and add it.

    ``bearings`` (sensor pixels, 2) holds the undistorted normalised x, y of each sensor pixel
    (row-major, ``sensor_width`` per row). The rotation is the batch's (``homography`` =
    K_canvas R, float32 3x3) corrected to first order by ``rate`` (rad/s, float32) for the
    event's offset from ``t_mid_us``. Writes each event's flat canvas pixel (``canvas_width *
    canvas_height`` when outside) and its seconds since the anchor, adds both to the pixel's
    row of ``sums_counts`` (time sum, count: one cache line per event), and returns the box
    (x0, y0, x1, y1, end exclusive; empty: x0 >= x1) of the events inside and how many pixels
    they occupied anew (-1, and nothing added, if an event lies outside the sensor). Gathers,
    arithmetic, the canvas test and scatters run as separate loops: interleaved, the random
    lookups stall the arithmetic (2.5x slower here), and without branches the arithmetic and the
    test vectorise (the rounded rows and columns reuse the gathered bearings' arrays).
    """
    n = t_us.size
    sensor_height = bearings.shape[0] // sensor_width
    xs, ys = np.empty(n, dtype=np.float32), np.empty(n, dtype=np.float32)
    for i in range(n):
        if not (0 <= x[i] < sensor_width and 0 <= y[i] < sensor_height):
            return 0, 0, 0, 0, -1  # an event outside the sensor: nothing added
        ahead = min(i + _PREFETCH_EVENTS, n - 1)  # checked when its turn comes; a prefetch cannot fault
        _prefetch(bearings, np.intp(y[ahead]) * sensor_width + np.intp(x[ahead]))
        sensor_pixel = np.intp(y[i]) * sensor_width + np.intp(x[i])
        xs[i], ys[i] = bearings[sensor_pixel, 0], bearings[sensor_pixel, 1]
    one, micro = _F32(1.0), _F32(1e-6)
    offset_s = np.empty(n, dtype=np.float32)  # from the mid time
    # The times as float32 seconds from the mid time and the anchor. Through int32 when the offsets fit (always in
    # the frontend: a batch spans one window and the anchor is re-set every second), as AVX2 converts int32 to float
    # in vectors but int64 one at a time: the same floats (each offset is an exact integer either way).
    if n and _INT32_LOW < min(t_us[0] - t_mid_us, t_us[0] - anchor_t_us) and max(t_us[n - 1] - t_mid_us, t_us[n - 1] - anchor_t_us) < _INT32_HIGH:
        for i in range(n):
            offset_s[i] = _F32(np.int32(t_us[i] - t_mid_us)) * micro
            seconds[i] = _F32(np.int32(t_us[i] - anchor_t_us)) * micro
    else:
        for i in range(n):
            offset_s[i] = _F32(t_us[i] - t_mid_us) * micro
            seconds[i] = _F32(t_us[i] - anchor_t_us) * micro
    h00, h01, h02, h10, h11, h12, h20, h21, h22 = homography.ravel()
    wx, wy, wz = rate[0], rate[1], rate[2]
    for i in range(n):  # xs, ys: bearing in, rounded canvas column and row out
        xn, yn, dt = xs[i], ys[i], offset_s[i]
        gx = (yn * -wz + wy) * dt + xn
        gy = (xn * wz - wx) * dt + yn
        gz = (yn * wx - xn * wy) * dt + one
        z = gx * h20 + gy * h21 + gz * h22
        ys[i] = np.rint((gx * h10 + gy * h11 + gz * h12) / z)
        xs[i] = np.rint((gx * h00 + gy * h01 + gz * h02) / z)
    outside = canvas_width * canvas_height
    height, width = _F32(canvas_height), _F32(canvas_width)
    x0, y0, x1, y1 = canvas_width, canvas_height, 0, 0
    for i in range(n):
        row, column = ys[i], xs[i]
        inside = (row >= 0) & (row < height) & (column >= 0) & (column < width)  # NaN fails too
        r, c = (np.int32(row), np.int32(column)) if inside else (np.int32(0), np.int32(0))
        canvas_pixel[i] = r * canvas_width + c if inside else outside
        x0, y0 = min(x0, c if inside else canvas_width), min(y0, r if inside else canvas_height)
        x1, y1 = max(x1, c + 1 if inside else 0), max(y1, r + 1 if inside else 0)
    occupied = 0
    for i in range(n):
        _prefetch(sums_counts, canvas_pixel[min(i + _PREFETCH_EVENTS, n - 1)])
        pixel = canvas_pixel[i]
        occupied += sums_counts[pixel, 1] == 0 and pixel != outside
        sums_counts[pixel, 0] += seconds[i]
        sums_counts[pixel, 1] += one
    return x0, y0, x1, y1, occupied


@numba.njit("i8(i8[::1], f4[::1], f4[:, ::1])", cache=True, nogil=True, error_model="numpy")
def remove_placed(canvas_pixel: np.ndarray, seconds: np.ndarray, sums_counts: np.ndarray) -> int:
    """Subtract events placed by :func:`project_and_add`; returns how many canvas pixels they
    left empty. An emptied pixel keeps no rounding residue of its removed times."""
    outside, n = sums_counts.shape[0] - 1, canvas_pixel.size
    emptied = 0
    for i in range(n):
        _prefetch(sums_counts, canvas_pixel[min(i + _PREFETCH_EVENTS, n - 1)])
        pixel = canvas_pixel[i]
        sums_counts[pixel, 0] -= seconds[i]
        sums_counts[pixel, 1] -= 1
        if sums_counts[pixel, 1] == 0:
            sums_counts[pixel, 0] = 0
            emptied += pixel != outside
    return emptied


# Reassociation lets the sum vectorise (in order, each add waits for the previous one: about
# 0.3 ms more over the rows of a 533 x 696 image); it changes the mean by float32 rounding of
# partial sums, far below what matters.
@numba.njit("f8(f4[::1])", cache=True, nogil=True, fastmath={"reassoc", "nsz"})
def _sum(values: np.ndarray) -> float:
    """The float32 sum of ``values`` (one image row), as float64."""
    total = _F32(0.0)
    for i in range(values.size):
        total += values[i]
    return total


@numba.njit("f8(f4[:, ::1], f8, f8, f4[:, ::1], i8, i8, i8, i8)", cache=True, nogil=True, error_model="numpy")
def normalise_window(
    sums_counts: np.ndarray, offset_s: float, inverse_duration: float, out: np.ndarray, x0: int, y0: int, x1: int, y1: int,
) -> float:
    """``out`` = (sum of (t - t_start)) / (count * dT) on the box and 0 outside it (every pixel is
    written: ``out`` may be uninitialised), from the flat canvas ``sums_counts`` (per pixel: the
    sum of the times since the anchor, the count; ``offset_s`` = anchor - window start). Empty
    pixels hold exactly 0 in both, so 0 / 1 keeps them 0. Returns the sum of ``out`` (float64
    per row, for the image's mean: a second pass over the box cost 0.06 ms at 2 Mev/s). Row by
    row on 1-D slices of the flat buffer, which the compiler vectorises (2-D indexing ran 2.4x
    slower: its strided pair loads stay scalar); writing the zeros here saves a separate pass
    over a fresh array."""
    height, width = out.shape
    offset, scale, one, zero = _F32(offset_s), _F32(inverse_duration), _F32(1.0), _F32(0.0)
    flat_in, flat_out = sums_counts.reshape(-1), out.reshape(-1)
    total = 0.0
    for y in range(height):
        row_out = flat_out[y * width : (y + 1) * width]
        if y < y0 or y >= y1:
            row_out[:] = zero
            continue
        row_out[:x0] = zero
        row_out[x1:] = zero
        start = y * width + x0
        pairs, box_out = flat_in[2 * start : 2 * (start + x1 - x0)], row_out[x0:x1]
        for i in range(x1 - x0):
            count = pairs[2 * i + 1]
            box_out[i] = (count * offset + pairs[2 * i]) * scale / max(count, one)
        total += _sum(box_out)
    return total


@numba.njit("i8(i2[::1], i2[::1], i8[::1], i8, i8, i8, i8, i8, i8, i2[::1], i2[::1], i8[::1], i8)", cache=True, nogil=True)
def gather_in_box(x: np.ndarray, y: np.ndarray, t_us: np.ndarray, x0: int, y0: int, x1: int, y1: int, since_us: int, stride: int,
                  out_x: np.ndarray, out_y: np.ndarray, out_t: np.ndarray, count: int) -> int:
    """Append every ``stride``-th event (0, stride, ...) with x0 <= x < x1, y0 <= y < y1 and t > since_us to
    ``out_*`` from index ``count`` (room for ``x.size // stride + 1`` more); the new count. The pixels are
    scanned branch-free (each index is written and kept only if inside), then the few kept are copied with
    their times: at 24 Mev/s (about 10^5 events a batch, out of the caches) a branch per event, or reading
    every time, cost more, and numpy's comparisons, nonzero, gathers and concatenation were a dozen calls."""
    step = max(stride, 1)
    inside = np.empty(x.size // step + 1, np.int64)
    width, height = np.uint32(max(x1 - x0, 0)), np.uint32(max(y1 - y0, 0))
    n = 0
    for i in range(0, x.size, step):
        inside[n] = i
        n += (np.uint32(np.int32(x[i]) - x0) < width) & (np.uint32(np.int32(y[i]) - y0) < height)
    for k in range(n):
        i = inside[k]
        if t_us[i] > since_us:
            out_x[count], out_y[count], out_t[count] = x[i], y[i], t_us[i]
            count += 1
    return count
