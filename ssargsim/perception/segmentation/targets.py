"""Ground-truth instances as training targets in network-input pixels: the masks' counterpart of
`inputs.network_image` (the same window, the same resize)."""

from __future__ import annotations

import cv2
import numpy as np
import torch

from ssargsim.errors import InputError
from ssargsim.perception.segmentation.config import DetectorConfig
from ssargsim.perception.segmentation.inputs import Window
from ssargsim.perception.structures import BitMasks


def network_targets(masks: np.ndarray, window: Window, config: DetectorConfig) -> dict[str, torch.Tensor]:
    """Targets of torchvision's Mask R-CNN from frame masks (N, H, W) bool: each mask cropped to
    `window` and resized to its network size (INTER_AREA when shrinking, > half covered), "masks"
    (K, H_n, W_n) uint8, "boxes" (K, 4) float32 xyxy tight around them (network px), "labels" (K,)
    ones; instances left with no pixel in the network input (outside the window, or slivers) are
    dropped."""
    if masks.ndim != 3:
        raise InputError(f"network_targets: expected masks (N, H, W), got {masks.shape}")
    window.check_inside(masks.shape[2], masks.shape[1])
    width, height = window.network_size(config)
    interpolation = cv2.INTER_AREA if width < window.width else cv2.INTER_LINEAR
    crops = masks[:, window.v0 : window.v0 + window.height, window.u0 : window.u0 + window.width]
    resized = np.zeros((len(masks), height, width), bool)
    for out, crop in zip(resized, crops):
        out[:] = cv2.resize(crop.astype(np.uint8) * 255, (width, height), interpolation=interpolation) > 127
    resized = resized[resized.reshape(len(resized), -1).any(axis=1)]
    return {"boxes": torch.tensor(BitMasks(resized).boxes().xyxy, dtype=torch.float32),
            "labels": torch.ones(len(resized), dtype=torch.int64),
            "masks": torch.from_numpy(resized.astype(np.uint8))}
