"""Target separation, the paper's Algorithm 1: one single-target depth map per mask.

For each mask m_i the depth image D is masked (S_i = m_i · D, line 3); then every pixel of the
frame that is deeper than the mean depth of the target, or zero (outside the mask, or an invalid
reading inside it), takes that mean (lines 5-9). The target stands out of a flat plane at its own
mean depth, as if alone on a table: neighbours, the table and the occluded parts disappear, and a
grasp network sees only the target's upper surface. Depth in metres along the optical axis;
0 = invalid.
"""

from __future__ import annotations

import numpy as np

from ssargsim.errors import InputError


def separate_target(mask: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """The single-target depth map (H, W) float32 of one boolean mask (H, W) on a depth image (m).

    The mean is taken over the mask's valid pixels (depth > 0): the `mean(S_i(j))` of Algorithm 1
    read as the target's mean depth, not the frame's (whose zeros outside the mask would drag it
    towards the camera). InputError if the mask holds no valid depth.
    """
    mask = np.asarray(mask, dtype=bool)
    depth = np.asarray(depth, dtype=np.float32)
    if mask.shape != depth.shape or depth.ndim != 2:
        raise InputError(f"mask {mask.shape} and depth {depth.shape} must be the same (H, W) image")
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    box = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1)) if rows.size else (slice(0), slice(0))
    target = np.where(mask[box], depth[box], 0.0).astype(np.float32)  # line 3, S_i = m_i · D (0 outside the box)
    valid = target > 0.0
    if not valid.any():
        raise InputError("the mask covers no valid depth pixel; drop it or repair the depth image")
    mean = np.float32(target[valid].mean())
    single = np.full(depth.shape, mean, dtype=np.float32)  # lines 5-9: zeros and deeper pixels take the mean
    single[box] = np.where((target > mean) | (target == 0.0), mean, target)
    return single


def separate_targets(masks: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """Algorithm 1 over a set of masks (K, H, W) bool: the single-target depth maps (K, H, W)."""
    masks = np.asarray(masks, dtype=bool)
    if masks.ndim != 3:
        raise InputError(f"masks must be a (K, H, W) stack, got shape {masks.shape}")
    return np.stack([separate_target(m, depth) for m in masks]) if len(masks) else np.zeros((0, *depth.shape), np.float32)
