"""Targets the segmentation network missed: the above-table regions no mask covers.

SS-Net sees the frame at 512 x 288; an object a few centimetres across (the 17 mm dice: about
10 x 10 px there) gets no proposal at all, and the cascade returns nothing while the object
stays on the table. The depth still shows it. When the masks give no grasp, the cascade (with
`CascadeConfig.uncovered`) plans on these regions instead: pixels of the workspace higher than
the table (base frame, table top z = 0), away from every mask, in connected regions large enough
to be an object. A variant of the cascade, not the paper's.
"""

from __future__ import annotations

import cv2
import numpy as np

from ssargsim.errors import InputError
from ssargsim.planning.config import UncoveredConfig
from ssargsim.planning.pointcloud import depth_to_points

STRIDE = 2
"""Pixel stride of the search (the regions come back in frame pixels)."""


def uncovered_targets(depth: np.ndarray, K: np.ndarray, T_base_camera: np.ndarray, masks: np.ndarray,
                      workspace_center: tuple[float, float] | None,
                      workspace_half_extents: tuple[float, float] | None,
                      config: UncoveredConfig = UncoveredConfig()) -> np.ndarray:
    """The uncovered above-table regions (K, H, W) bool, largest first.

    depth: (H, W) m, 0 = invalid; masks: (M, H, W) bool, the segmentation's; the workspace is the
    pile region in the base frame (m), whose z = 0 is the table top.
    """
    if workspace_center is None or workspace_half_extents is None:
        raise InputError("uncovered targets need the workspace (the pile region on the table, base frame, "
                         "table top z = 0): give the frame's workspace_center and workspace_half_extents")
    s = STRIDE
    points = depth_to_points(depth, K, T_base_camera, s)  # Eq. 9, every other pixel
    x, y, z = (np.nan_to_num(points[..., i], nan=-np.inf) for i in range(3))
    (cx, cy), (hx, hy) = workspace_center, workspace_half_extents
    margin = config.workspace_margin
    above = (z > config.min_height) & (np.abs(x - cx) <= hx + margin) & (np.abs(y - cy) <= hy + margin)
    covered = np.asarray(masks, dtype=bool).any(axis=0)[::s, ::s] if len(masks) else np.zeros(above.shape, bool)
    if config.mask_margin_px:
        side = 2 * (config.mask_margin_px // s) + 1
        covered = cv2.dilate(covered.astype(np.uint8), np.ones((side, side), np.uint8)) > 0
    free = cv2.morphologyEx((above & ~covered).astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    count, labels, stats, _ = cv2.connectedComponentsWithStats(free, connectivity=8)
    keep = [k for k in range(1, count) if stats[k, cv2.CC_STAT_AREA] * s * s >= config.min_pixels]
    keep.sort(key=lambda k: -stats[k, cv2.CC_STAT_AREA])
    if not keep:
        return np.zeros((0, *depth.shape), bool)
    h, w = depth.shape
    full = np.repeat(np.repeat(labels, s, axis=0), s, axis=1)[:h, :w]  # back to frame pixels
    return np.stack([(full == k) & (depth > 0) for k in keep])
