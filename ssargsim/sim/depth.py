"""Simulated RealSense D435i depth: stereo noise, edge dropout, range limits, robust depth (Eq. 1).

Depth images are float32 metres along the camera's optical axis (z in the camera frame), shape
(H, W), row-major image coordinates; 0.0 marks an invalid pixel.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

from ssargsim.errors import ConfigError, InputError

CAMERA_RATE_HZ = 30.0
"""Depth stream rate of the paper's D435i (Sec. V: "captured and published at 30Hz")."""

FRAME_PERIOD_S = 1.0 / CAMERA_RATE_HZ
"""Time between two depth frames, s; frame i of a capture is stamped i * FRAME_PERIOD_S."""

_CV2_FLOAT_MEDIAN_KERNELS = (3, 5)  # cv2.medianBlur accepts float32 only for these sizes


@dataclass(frozen=True)
class DepthNoiseConfig:
    """D435i depth error model; lengths in metres, image quantities in pixels.

    Axial noise follows the stereo relation sigma_z = z^2 * subpixel_rms_px / (fx * baseline_m).
    A fraction `correlated_variance_fraction` of that variance is a smooth field (stereo matching
    windows correlate neighbouring errors) with node spacing `correlation_length_px`; the rest is
    per-pixel white noise. Pixels within `edge_dilation_px` of a depth jump larger than
    `edge_threshold_m` between 4-neighbours are dropped (set to 0) with probability
    `edge_drop_prob`.
    """

    enabled: bool = True
    min_range_m: float = 0.2
    max_range_m: float = 10.0
    baseline_m: float = 0.050
    subpixel_rms_px: float = 0.08
    fx_px: float = 910.0
    """Nominal D435i focal length at 1280x720, px; used when a caller passes fx=None."""
    edge_threshold_m: float = 0.02
    edge_drop_prob: float = 0.5
    edge_dilation_px: int = 1
    correlated_variance_fraction: float = 0.2
    correlation_length_px: int = 16

    def __post_init__(self) -> None:
        if not 0.0 <= self.min_range_m < self.max_range_m:
            raise ConfigError(
                "DepthNoiseConfig needs 0 <= min_range_m < max_range_m, got "
                f"{self.min_range_m} and {self.max_range_m}; give the valid range in m."
            )
        for name in ("baseline_m", "fx_px", "edge_threshold_m"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"DepthNoiseConfig.{name} must be > 0, got {getattr(self, name)}.")
        if self.subpixel_rms_px < 0.0:
            raise ConfigError(
                f"DepthNoiseConfig.subpixel_rms_px must be >= 0, got {self.subpixel_rms_px}."
            )
        for name in ("edge_drop_prob", "correlated_variance_fraction"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ConfigError(
                    f"DepthNoiseConfig.{name} is a fraction in [0, 1], got {getattr(self, name)}."
                )
        if self.edge_dilation_px < 0 or self.correlation_length_px < 1:
            raise ConfigError(
                "DepthNoiseConfig needs edge_dilation_px >= 0 and correlation_length_px >= 1, got "
                f"{self.edge_dilation_px} and {self.correlation_length_px}."
            )


def stereo_depth_sigma(z_m: np.ndarray | float, fx: float, config: DepthNoiseConfig) -> np.ndarray:
    """Axial noise standard deviation, m, at depth z_m (m): z^2 * subpixel / (fx * baseline)."""
    z = np.asarray(z_m, dtype=np.float64)
    return z * z * (config.subpixel_rms_px / (fx * config.baseline_m))


def apply_depth_noise(
    depth_true: np.ndarray,
    fx: float | None,
    config: DepthNoiseConfig,
    rng: np.random.Generator,
) -> np.ndarray:
    """One noisy D435i frame (float32 m, 0 = invalid) from a rendered depth image (m).

    fx is the focal length in px from the render's intrinsics (None: config.fx_px). Pixels that are
    non-finite or outside [min_range_m, max_range_m], before or after noise, become 0. With
    config.enabled False only that range clipping is applied (no random numbers are drawn).
    The same rng state gives the same frame.
    """
    return _draw_frame(_NoiseModel.build(depth_true, fx, config), config, rng)


def robust_depth(frames: Sequence[np.ndarray] | np.ndarray, kernel: int = 5) -> np.ndarray:
    """Robust depth image, float32 m, from n frames of one static view (Eq. 1).

    D(x, y) = (1/n) sum_i median(F_i(a, b) | (a, b) in S_xy), S_xy the kernel x kernel window.
    Invalid pixels (0 or non-finite) are left out: each window's median is taken over its valid
    values (mean of the two middle ones when their count is even), so a hole with valid neighbours
    is filled; the mean over frames uses only frames whose window held a valid value, and the
    result is 0 where none did. Borders replicate the edge pixels. `frames` is a (n, H, W) array,
    a sequence of (H, W) arrays, or one (H, W) array (n = 1).
    """
    _check_kernel(kernel)
    return _robust_mean(_check_frames(frames), kernel)


def _check_kernel(kernel: int) -> None:
    if kernel < 1 or kernel % 2 == 0:
        raise InputError(f"kernel must be an odd window size >= 1 in px, got {kernel}.")


def _robust_mean(frames: Sequence[np.ndarray], kernel: int) -> np.ndarray:
    """Eq. 1 on clean frames: float32 (H, W) arrays of one shape, 0 where invalid, finite."""
    total = np.zeros(frames[0].shape, dtype=np.float64)
    count = np.zeros(frames[0].shape, dtype=np.int32)
    for frame in frames:
        median, has_valid = _valid_median(frame, kernel)
        total += median
        count += has_valid
    mean = np.divide(total, count, out=np.zeros_like(total), where=count > 0)  # Eq. 1
    return mean.astype(np.float32)


def capture_robust_depth(
    depth_true: np.ndarray,
    fx: float | None,
    n_frames: int,
    config: DepthNoiseConfig,
    rng: np.random.Generator,
    kernel: int = 5,
) -> np.ndarray:
    """Robust depth (Eq. 1), float32 m, of n_frames noisy frames captured at CAMERA_RATE_HZ.

    The scene is static over the capture, so the frames are n independent noise draws on the one
    render `depth_true` (m); they would be stamped i * FRAME_PERIOD_S, i = 0..n_frames-1.
    """
    if n_frames < 1:
        raise InputError(
            f"n_frames must be >= 1, got {n_frames}; Eq. 1 averages at least one frame."
        )
    _check_kernel(kernel)
    model = _NoiseModel.build(depth_true, fx, config)
    return _robust_mean([_draw_frame(model, config, rng) for _ in range(n_frames)], kernel)  # clean by construction


@dataclass(frozen=True)
class _NoiseModel:
    """What every noise draw on one render shares; white_sigma is None when noise is disabled.

    depth: range-clipped render, m. white_sigma, smooth_sigma: per-pixel noise scales, m (the
    smooth one already divided by the interpolated field's std). smooth_nodes: node grid shape.
    edge_idx: flat indices of the pixels that may be dropped.
    """

    depth: np.ndarray
    valid: np.ndarray
    white_sigma: np.ndarray | None = None
    smooth_sigma: np.ndarray | None = None
    smooth_nodes: tuple[int, int] | None = None
    edge_idx: np.ndarray | None = None

    @classmethod
    def build(
        cls, depth_true: np.ndarray, fx: float | None, config: DepthNoiseConfig
    ) -> _NoiseModel:
        depth = _check_depth_image(depth_true, "depth_true")
        valid = _in_range(depth, config)
        depth[~valid] = 0.0
        if not config.enabled:
            return cls(depth, valid)
        focal = config.fx_px if fx is None else float(fx)
        if not focal > 0.0:
            raise InputError(f"fx must be a positive focal length in px, got {fx}.")
        sigma = stereo_depth_sigma(depth, focal, config).astype(np.float32)
        fraction = config.correlated_variance_fraction
        white = sigma * np.float32(np.sqrt(1.0 - fraction))
        smooth, nodes = None, None
        if fraction > 0.0:
            nodes, unit = _smooth_field_grid(depth.shape, config.correlation_length_px)
            smooth = sigma * np.float32(np.sqrt(fraction)) * unit
        edges = np.flatnonzero(_depth_edges(depth, config))
        return cls(depth, valid, white, smooth, nodes, edges)


def _draw_frame(
    model: _NoiseModel, config: DepthNoiseConfig, rng: np.random.Generator
) -> np.ndarray:
    """One frame (m): depth + white and smooth stereo noise, edge dropout, range clipping."""
    if model.white_sigma is None:
        return model.depth.copy()
    height, width = model.depth.shape
    noisy = rng.standard_normal((height, width), dtype=np.float32)
    noisy *= model.white_sigma
    noisy += model.depth
    if model.smooth_nodes is not None:
        nodes = rng.standard_normal(model.smooth_nodes, dtype=np.float32)
        smooth = cv2.resize(nodes, (width, height), interpolation=cv2.INTER_LINEAR)
        smooth *= model.smooth_sigma
        noisy += smooth
    dropped = model.edge_idx[rng.random(model.edge_idx.size) < config.edge_drop_prob]
    keep = model.valid & _in_range(noisy, config)
    np.put(keep, dropped, False)
    np.copyto(noisy, np.float32(0.0), where=~keep)
    return noisy


def _check_depth_image(depth: np.ndarray, name: str) -> np.ndarray:
    array = np.asarray(depth)
    if array.ndim != 2 or array.size == 0:
        raise InputError(
            f"{name} must be a non-empty (H, W) depth image in metres, got shape {array.shape}."
        )
    return array.astype(np.float32, copy=True)


def _check_frames(frames: Sequence[np.ndarray] | np.ndarray) -> list[np.ndarray]:
    """The frames as float32 (H, W) copies with every invalid value (<= 0, non-finite) set to 0."""
    if isinstance(frames, np.ndarray) and frames.ndim == 2:
        frames = [frames]
    elif isinstance(frames, np.ndarray) and frames.ndim != 3:
        raise InputError(
            f"frames must be a (n, H, W) stack or one (H, W) image, got shape {frames.shape}."
        )
    arrays = [np.asarray(frame) for frame in frames]
    if not arrays:
        raise InputError("frames is empty; Eq. 1 needs at least one depth frame.")
    shapes = {array.shape for array in arrays}
    if len(shapes) != 1:
        raise InputError(f"all frames must share one (H, W) shape, got {sorted(shapes)}.")
    shape = shapes.pop()
    if len(shape) != 2 or 0 in shape:
        raise InputError(f"each frame must be a non-empty (H, W) depth image, got shape {shape}.")
    cleaned = []
    for array in arrays:
        frame = array.astype(np.float32, copy=True)
        frame[~((frame > 0.0) & (frame < np.inf))] = 0.0
        cleaned.append(frame)
    return cleaned


def _in_range(depth: np.ndarray, config: DepthNoiseConfig) -> np.ndarray:
    """Finite and within [min_range_m, max_range_m] (NaN and +-inf fail both comparisons)."""
    with np.errstate(invalid="ignore"):
        return (depth >= config.min_range_m) & (depth <= config.max_range_m)


@functools.lru_cache(maxsize=8)
def _smooth_field_grid(
    shape: tuple[int, int], spacing_px: int
) -> tuple[tuple[int, int], np.ndarray]:
    """Node grid (rows, cols) for a smooth field and the (H, W) factor giving it unit variance
    (read-only; cached per shape and spacing).

    The field is cv2.resize (bilinear) of i.i.d. unit normal nodes spaced about spacing_px apart.
    Bilinear interpolation is separable and linear, so a pixel's variance is the product of the
    squared row and column weights; resizing identity matrices yields exactly those weights.
    """
    height, width = shape
    nodes = (-(-height // spacing_px) + 1, -(-width // spacing_px) + 1)
    row_weights = cv2.resize(np.eye(nodes[0]), (nodes[0], height), interpolation=cv2.INTER_LINEAR)
    col_weights = cv2.resize(np.eye(nodes[1]), (width, nodes[1]), interpolation=cv2.INTER_LINEAR)
    std = np.outer(np.linalg.norm(row_weights, axis=1), np.linalg.norm(col_weights, axis=0))
    unit = (1.0 / std).astype(np.float32)
    unit.flags.writeable = False  # cached: shared by every capture of that shape
    return nodes, unit


def _depth_edges(z: np.ndarray, config: DepthNoiseConfig) -> np.ndarray:
    """Pixels within edge_dilation_px of a 4-neighbour jump > edge_threshold_m (m); holes count."""
    edges = np.zeros(z.shape, dtype=np.uint8)
    jump_x = cv2.absdiff(z[:, 1:], z[:, :-1]) > config.edge_threshold_m  # |np.diff|, in one pass
    jump_y = cv2.absdiff(z[1:], z[:-1]) > config.edge_threshold_m
    edges[:, 1:] |= jump_x
    edges[:, :-1] |= jump_x
    edges[1:, :] |= jump_y
    edges[:-1, :] |= jump_y
    if config.edge_dilation_px > 0:
        size = 2 * config.edge_dilation_px + 1
        edges = cv2.dilate(edges, np.ones((size, size), dtype=np.uint8))
    return edges.astype(bool)


def _valid_median(frame: np.ndarray, kernel: int) -> tuple[np.ndarray, np.ndarray]:
    """Median over each kernel x kernel window of the valid (> 0) pixels, and where one existed.

    A whole-image median (cv2 for kernel 3 or 5, else scipy) is exact where the window is fully
    valid; windows touching invalid pixels are then gathered and sorted one by one.
    """
    valid = (frame > 0.0).astype(np.float32)
    n_valid = cv2.boxFilter(
        valid, -1, (kernel, kernel), normalize=False, borderType=cv2.BORDER_REPLICATE
    )  # exact small integers in float32
    if kernel in _CV2_FLOAT_MEDIAN_KERNELS:
        median = cv2.medianBlur(frame, kernel)
    else:
        median = ndimage.median_filter(frame, size=kernel, mode="nearest")

    partial = np.flatnonzero(n_valid < kernel * kernel - 0.5)  # flat indices, row-major
    if partial.size:
        half = kernel // 2  # borders replicate the edge pixels, as np.pad's "edge" mode
        padded = cv2.copyMakeBorder(frame, half, half, half, half, cv2.BORDER_REPLICATE)
        rows, cols = np.divmod(partial, frame.shape[1])
        windows = np.lib.stride_tricks.sliding_window_view(padded, (kernel, kernel))[rows, cols]
        windows = windows.reshape(partial.size, kernel * kernel)
        windows[windows <= 0.0] = np.inf  # invalid values sort last (frames are clean: 0 = invalid)
        windows.sort(axis=1)
        k = np.rint(n_valid.ravel()[partial]).astype(np.int64)
        row_start = np.arange(0, windows.size, kernel * kernel)
        lower = windows.ravel()[row_start + np.maximum(k - 1, 0) // 2]
        upper = windows.ravel()[row_start + k // 2]
        values = 0.5 * (lower + upper)
        values[k == 0] = 0.0
        np.put(median, partial, values)
    return median, n_valid > 0.5
