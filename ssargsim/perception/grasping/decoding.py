"""From a network's four maps to grasps: smoothing, peak search with non-maximum suppression,
angle and width (GG-CNN / GR-ConvNet post-processing)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import torch

from ssargsim.errors import InputError
from ssargsim.perception.grasping.config import DecodeConfig
from ssargsim.perception.grasping.maps import GraspMaps
from ssargsim.perception.structures import GraspRectangles


@dataclass(frozen=True)
class GraspPeaks:
    """k decoded grasps in image pixels (row down, col right), best first; every array is (k,).

    angles are θ = ½ atan2(sin 2θ, cos 2θ) in (-π/2, π/2] rad, from the +col axis towards +row;
    widths are the gripper opening (px); qualities are the smoothed quality map at the peak.
    """

    rows: np.ndarray
    cols: np.ndarray
    angles: np.ndarray
    widths: np.ndarray
    qualities: np.ndarray

    def __len__(self) -> int:
        return len(self.rows)

    def rectangles(self) -> GraspRectangles:
        """The grasps as rectangles (px), jaw size half the opening (GG-CNN's and GR-ConvNet's drawing)."""
        centers = np.stack([self.cols, self.rows], axis=1).astype(float)
        return GraspRectangles(centers, self.angles, self.widths, self.widths / 2)


def decode_grasps(maps: GraspMaps, config: DecodeConfig = DecodeConfig(), mask: np.ndarray | None = None,
                  index: int = 0) -> GraspPeaks:
    """The top `config.max_grasps` grasps of image `index` of `maps` (each (B, 1, H, W)).

    The maps are Gaussian-smoothed (config's sigmas, border replicated); peaks are pixels that
    are the maximum of the smoothed quality within `config.min_distance` px (Chebyshev), at least
    `config.threshold`, taken greedily best first so that no two are closer than min_distance
    (ties on a plateau resolved by raster order). Unlike scikit-image's peak_local_max, peaks at
    the border are kept. `mask` (H, W) bool restricts the peaks to its True pixels (the target's
    segment), weighted towards its centroid with `config.centroid_prior`; an empty result means no
    pixel qualified.
    """
    if not 0 <= index < maps.quality.shape[0]:
        raise InputError(f"decode_grasps: index {index} is outside the batch of {maps.quality.shape[0]}")
    quality, cos, sin, width = (_smooth(_image(m, index), sigma) for m, sigma in zip(
        maps, (config.quality_sigma, config.angle_sigma, config.angle_sigma, config.width_sigma)))
    if mask is not None:
        mask = np.asarray(mask)
        if mask.shape != quality.shape or mask.dtype != np.bool_:
            raise InputError(f"decode_grasps: mask is {mask.dtype} {mask.shape}; expected bool {quality.shape}")
        if config.centroid_prior is not None and mask.any():
            quality = quality * centroid_weight(mask, config.centroid_prior)
    rows, cols = _peaks(quality, config, mask)
    return GraspPeaks(
        rows=rows,
        cols=cols,
        angles=0.5 * np.arctan2(sin[rows, cols], cos[rows, cols]).astype(np.float64),
        widths=np.clip(width[rows, cols], 0.0, None).astype(np.float64) * config.width_scale,
        qualities=quality[rows, cols].astype(np.float64),
    )


def centroid_weight(mask: np.ndarray, sigma: float) -> np.ndarray:
    """exp(-d² / (2 (sigma r)²)) over the mask's image, d the distance (px) from the centroid of
    the (H, W) bool `mask` and r the RMS distance of its pixels from it (at least 1 px)."""
    rows, cols = np.nonzero(mask)
    centre_row, centre_col = rows.mean(), cols.mean()
    radius = max(float(np.sqrt(((rows - centre_row) ** 2 + (cols - centre_col) ** 2).mean())), 1.0)
    grid_rows, grid_cols = np.mgrid[: mask.shape[0], : mask.shape[1]]
    squared = ((grid_rows - centre_row) ** 2 + (grid_cols - centre_col) ** 2) / (sigma * radius) ** 2
    return np.exp(-0.5 * squared).astype(np.float32)


def _image(tensor: torch.Tensor, index: int) -> np.ndarray:
    if tensor.dim() != 4 or tensor.shape[1] != 1:
        raise InputError(f"decode_grasps: expected maps (B, 1, H, W), got {tuple(tensor.shape)}")
    return tensor[index, 0].detach().to("cpu", torch.float32).numpy()


def _smooth(image: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian blur truncated at 4 sigma (as scikit-image's), border replicated."""
    if sigma == 0.0:
        return image
    return cv2.GaussianBlur(image, (0, 0), sigmaX=sigma, sigmaY=sigma, borderType=cv2.BORDER_REPLICATE)


def _peaks(quality: np.ndarray, config: DecodeConfig, mask: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns (int64) of the accepted peaks, best first."""
    candidate = quality if mask is None else np.where(mask, quality, -np.inf).astype(np.float32)
    radius = config.min_distance
    # The maximum over the (2 radius + 1)^2 square: OpenCV's dilation is separable (a 41 x 41
    # max-pool costs 20x more here); outside the image counts as -inf.
    square = np.ones((2 * radius + 1, 2 * radius + 1), np.uint8)
    local_max = cv2.dilate(np.ascontiguousarray(candidate, dtype=np.float32), square,
                           borderType=cv2.BORDER_CONSTANT, borderValue=-np.inf)
    is_peak = (candidate == local_max) & (candidate >= config.threshold) & np.isfinite(candidate)
    rows, cols = np.nonzero(is_peak)
    order = np.argsort(-candidate[rows, cols], kind="stable")
    kept: list[int] = []
    for k in order:
        if len(kept) == config.max_grasps:
            break
        if all(max(abs(rows[k] - rows[j]), abs(cols[k] - cols[j])) > radius for j in kept):
            kept.append(k)
    chosen = np.asarray(kept, dtype=np.int64)
    return rows[chosen].astype(np.int64), cols[chosen].astype(np.int64)
